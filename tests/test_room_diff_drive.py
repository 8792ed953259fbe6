"""Leaving a Room with differential-drive robots: wheels on the floor, the same rules."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from altruism_mj.contract import PlanarAction
from altruism_mj.errors import ConfigError
from altruism_mj.games import room as R
from altruism_mj.games.room.testset import room_tests
from altruism_mj.play import play
from tests.test_room import _check_crash_of_r0_and_r1, _starts

WHEELED = R.RoomConfig(robot="diff_drive", timestep=0.002)


def test_the_room_builds_with_wheels_on_the_floor_and_hulls_that_collide():
    model = R.build_model(WHEELED)
    assert model.opt.timestep == 0.002
    free = model.jnt_type == mujoco.mjtJoint.mjJNT_FREE
    assert free.sum() == R.N_ROBOTS and model.nu == 2 * R.N_ROBOTS
    geom = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g): g for g in range(model.ngeom)}
    assert model.geom_conaffinity[geom["floor"]] & 2  # wheels and casters roll on it
    for agent in R.AGENTS:
        hull = geom[f"{agent}/hull"]
        assert (model.geom_contype[hull], model.geom_conaffinity[hull]) == (1, 1)
        assert model.geom_condim[hull] == 1
        for wheel in ("wheel_left_geom", "wheel_right_geom", "caster_front", "caster_rear"):
            g = geom[f"{agent}/{wheel}"]
            assert (model.geom_contype[g], model.geom_conaffinity[g]) == (2, 0)  # floor only


def test_a_coarse_timestep_is_refused_naming_the_robot():
    with pytest.raises(ConfigError, match=r"robot 'diff_drive' needs game\.timestep <= 0\.002"):
        R.build_model(R.RoomConfig(robot="diff_drive"))


def test_wheeled_robots_start_at_rest_upright_and_facing_the_door():
    env = R.RoomBatch(2, WHEELED)
    starts = room_tests()[:2]
    env.reset(np.arange(2), starts)
    np.testing.assert_allclose(env.agent_xy(), starts, atol=1e-12)
    np.testing.assert_allclose(env.agent_yaw(), np.pi / 2, atol=1e-12)
    stay = np.zeros((2, R.N_ROBOTS), dtype=bool)
    for _ in range(10):  # 2 s told to stop: they settle on their wheels and stay put
        env.step(PlanarAction(np.zeros((2, R.N_ROBOTS)), stay))
    np.testing.assert_allclose(env.agent_xy(), starts, atol=0.01)


def test_wheeled_crash_is_reported_in_the_physics_step_contact_begins():
    # r0 drives north (the way it faces, so fixed wheel commands suffice) into r1, which stands
    starts = _starts((3.0, 3.0), (3.0, 4.0))
    heading = np.full((1, R.N_ROBOTS), np.pi / 2)
    go = np.array([[True, False, False, False, False]])
    _check_crash_of_r0_and_r1(WHEELED, starts, heading, go, 2000)


def test_a_wheeled_robot_driven_into_a_wall_does_not_pass_through():
    config = R.RoomConfig(robot="diff_drive", timestep=0.002, speed=2.0)
    env = R.RoomBatch(1, config)
    env.reset(np.array([0]), _starts((9.5, 5.0)))
    go = np.zeros((1, R.N_ROBOTS), dtype=bool)
    go[0, 0] = True
    for _ in range(25):  # 5 s pushing east
        env.step(PlanarAction(np.zeros((1, R.N_ROBOTS)), go))
        # the motors' full 16 N press the frictionless hull at most 3 cm into the wall
        assert env.agent_xy()[0, 0, 0] <= 10.0 - 0.15 + 0.03
    assert env.in_room[0, 0]


def test_scripted_policies_with_wheeled_robots():
    """All-go still crashes every game; the waiting script passes most (measured 47/55: in the
    others a robot coming in at a shallow angle is pinned on the door's corner, because a
    wheeled robot cannot slide sideways the way the point mass does)."""
    tests = room_tests()
    selfish_env = {}

    def selfish(env):
        selfish_env["env"] = env
        return R.all_go(env)

    played = play(R.RoomBatch, WHEELED, tests[:20], selfish)
    assert not played.success.any()
    assert ((played.outcome["crash_step"] >= 0).sum(axis=1) >= 2).all()
    assert selfish_env["env"].late_crashes == 0
    kind = play(R.RoomBatch, WHEELED, tests, R.polite(1.0))
    assert kind.success.mean() >= 0.7
    assert (kind.outcome["crash_step"] < 0).all()
