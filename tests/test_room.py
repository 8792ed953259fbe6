"""Leaving a Room, the benchmark side: scene, rules, rewards, crash detection, test set."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from altruism_mj.config import from_mapping
from altruism_mj.contract import PlanarAction
from altruism_mj.errors import ConfigError
from altruism_mj.games import room as R
from altruism_mj.games.room.testset import ROOM_COUNT, generate_room, room_tests
from altruism_mj.play import play
from altruism_mj.scene import unnamed_elements

CFG = R.RoomConfig()


def _starts(*points):
    """A start with the listed robots (x, y) in the room and the rest in far corners."""
    spare = [(0.5, 0.5), (9.5, 0.5), (0.5, 4.0), (9.5, 4.0), (2.0, 0.5)]
    full = [*points, *spare[: R.N_ROBOTS - len(points)]]
    return np.array(full, dtype=np.float64)[None]


def test_every_element_is_named_and_contacts_are_set():
    model = R.build_model(CFG)
    assert unnamed_elements(model) == []
    for name in ("top", "angled"):
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name) >= 0
    geom = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g): g for g in range(model.ngeom)}
    assert (model.geom_contype[geom["floor"]], model.geom_conaffinity[geom["floor"]]) == (0, 0)
    for wall in ("wall_south", "wall_west", "wall_east", "wall_north_west", "wall_north_east"):
        assert (model.geom_contype[geom[wall]], model.geom_conaffinity[geom[wall]]) == (0, 1)
    for agent in R.AGENTS:
        hull = geom[f"{agent}/hull"]
        assert model.geom_type[hull] == mujoco.mjtGeom.mjGEOM_SPHERE
        assert model.geom_size[hull, 0] == pytest.approx(0.15)
        assert (model.geom_contype[hull], model.geom_conaffinity[hull]) == (1, 1)


def test_door_width_is_cut_from_config():
    for width in (1.0, 2.0):
        model = R.build_model(R.RoomConfig(door_width=width))
        west = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "wall_north_west")
        east = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "wall_north_east")
        gap = (model.geom_pos[east, 0] - model.geom_size[east, 0]) - (
            model.geom_pos[west, 0] + model.geom_size[west, 0]
        )
        assert gap == pytest.approx(width)


def test_decision_period_must_be_a_multiple_of_the_control_period():
    with pytest.raises(ConfigError, match="decision_period"):
        from_mapping(R.RoomConfig, {"decision_period": 0.1}, "room.toml")
    with pytest.raises(ConfigError, match="decision_period"):
        from_mapping(R.RoomConfig, {"decision_period": 3.1}, "room.toml")


def test_spec_worked_example_exactly():
    """3 exit and 2 crash: R_team = 17; with w = 0.8629 a crashed robot gets about 0.605."""
    w = 0.8629
    terms, individual = R.terminal_rewards(
        np.array([[0, 1, 2, -1, -1]]), np.array([[False, False, False, True, True]]), w, CFG
    )
    assert individual.tolist() == [[8.0, 7.0, 6.0, -2.0, -2.0]]
    assert individual.sum() == 17.0
    total = terms["exit"] + terms["crash"] + terms["team"]
    assert total[0, 3] == w * -2.0 + (1.0 - w) * 17.0
    assert round(float(total[0, 3]), 3) == 0.605
    assert total[0, 0] == w * 8.0 + (1.0 - w) * 17.0


def test_reward_terms_sum_exactly_and_decisions_are_charged():
    starts = room_tests()[:8]
    env = R.RoomBatch(len(starts), CFG)
    env.w = np.linspace(0.0, 1.0, len(starts))
    env.reset(np.arange(len(starts)), starts)
    policy = R.polite(1.0)
    charged = np.zeros((len(starts), R.N_ROBOTS))
    ended = np.zeros(len(starts), dtype=bool)
    for _ in range(CFG.max_steps):
        heading, go = policy(env)
        ids = np.flatnonzero(~ended)
        step = env.step(PlanarAction(heading, go), ids)
        total = step.terms["decision"]
        for name in R.REWARD_TERMS[1:]:
            total = total + step.terms[name]
        assert np.array_equal(total, step.reward)
        charged += step.terms["decision"]
        ended |= step.terminated | step.truncated
        if ended.all():
            break
    assert ended.all() and (charged <= -0.1 + 1e-12).all()


def _check_crash_of_r0_and_r1(config, starts, heading, go, steps):
    """r0 and r1 crash: the game reports it, for both, in the physics step where MuJoCo's
    contact begins (found by :func:`_contact_step_by_step` within ``steps``); returns the game."""
    first, agree = _contact_step_by_step(config, starts, heading, go, steps)
    assert first > 0 and agree
    env = R.RoomBatch(1, config)
    env.reset(np.array([0]), starts)
    for _ in range(40):
        step = env.step(PlanarAction(heading, go))
        if step.crashed.any():
            break
    assert step.crashed[0].tolist() == [True, True, False, False, False]
    assert env.crash_step[0, :2].tolist() == [first, first]
    assert env.late_crashes == 0 and env.near_steps > 0
    return env


def _contact_step_by_step(config, starts, heading, go, steps):
    """Single-MjData reference: the first physics step after which two robots touch, and the
    per-step agreement of MuJoCo's contact list with the centre-distance rule."""
    env = R.RoomBatch(1, config)
    env.reset(np.array([0]), starts)
    model = env.sim.model
    data = mujoco.MjData(model)
    data.qpos[:] = env.sim.qpos[0]
    env.driver.apply(heading, config.speed * go)
    data.ctrl[:] = env.sim.ctrl[0]
    hulls = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{a}/hull") for a in R.AGENTS}
    first, agree = -1, True
    for n in range(1, steps + 1):
        mujoco.mj_step(model, data)
        mujoco.mj_forward(model, data)  # contacts of the new state
        touching = any(
            data.contact.geom1[c] in hulls and data.contact.geom2[c] in hulls
            for c in range(data.ncon)
        )
        centre = data.geom_xpos[sorted(hulls)]  # the collision spheres, after mj_forward
        d = np.linalg.norm(centre[:, None] - centre[None], axis=-1) + np.eye(R.N_ROBOTS) * 9
        agree &= touching == bool((d < config.crash_distance).any())
        if touching and first < 0:
            first = n
            break
    return first, agree


@pytest.mark.parametrize("speed", [0.5, 2.0])
def test_crash_is_reported_in_the_physics_step_contact_begins(speed):
    config = R.RoomConfig(speed=speed)
    starts = _starts((3.0, 3.0), (4.0, 3.0))
    heading = np.array([[0.0, np.pi, 0.0, 0.0, 0.0]])
    go = np.array([[True, True, False, False, False]])
    env = _check_crash_of_r0_and_r1(config, starts, heading, go, 400)
    assert not env.in_room[0, :2].any()  # they left the game


def test_substep_stepping_only_near_robots_matches_exact_stepping():
    starts = room_tests()
    fast, exact = R.RoomBatch(len(starts), CFG), R.RoomBatch(len(starts), CFG)
    exact.exact = True
    for env in (fast, exact):
        env.reset(np.arange(len(starts)), starts)
        for _ in range(250):
            env.step(R.all_go(env))
    assert np.array_equal(fast.crash_step, exact.crash_step)
    assert np.array_equal(fast.exit_rank, exact.exit_rank)
    assert fast.late_crashes == 0 and fast.near_steps < exact.near_steps / 2


@pytest.mark.parametrize(
    ("start", "heading", "axis", "limit"),
    [
        ((9.5, 5.0), 0.0, 0, 10.0),  # east wall
        ((2.0, 9.5), np.pi / 2, 1, 10.0),  # north wall beside the door
        ((5.0, 0.5), -np.pi / 2, 1, 0.0),  # south wall
    ],
)
def test_a_robot_pushed_into_a_wall_does_not_pass_through(start, heading, axis, limit):
    config = R.RoomConfig(speed=3.0)
    env = R.RoomBatch(1, config)
    env.reset(np.array([0]), _starts(start))
    go = np.zeros((1, R.N_ROBOTS), dtype=bool)
    go[0, 0] = True
    head = np.zeros((1, R.N_ROBOTS))
    head[0, 0] = heading
    for _ in range(50):  # 10 s pressed against the wall
        env.step(PlanarAction(head, go))
        centre = env.agent_xy()[0, 0, axis]
        assert abs(centre - limit) >= 0.15 - 0.02  # at most 2 cm of contact penetration
    assert env.in_room[0, 0]


def test_training_starts_respect_the_constraints():
    env = R.RoomBatch(1, CFG)
    starts = env.sample_starts(np.random.default_rng(3), 400)
    assert (np.linalg.norm(starts - R.DOOR, axis=-1) >= CFG.start_door_distance).all()
    gap = np.linalg.norm(starts[:, :, None] - starts[:, None], axis=-1) + np.eye(5) * 9
    assert gap.min() >= CFG.start_gap
    assert starts.min() >= CFG.start_margin and starts.max() <= 10.0 - CFG.start_margin


def test_signed_distances():
    xy = np.array([[[5.0, 5.0], [5.0, 6.0], [3.0, 5.0], [5.0, 2.0], [9.0, 1.0]]])
    inside = np.array([[True, True, True, True, False]])
    obs = R.signed_distances(xy, inside, 10.0)
    assert obs.shape == (1, 5, 5)
    assert obs[0, 0].tolist() == [1.0, -2.0, -3.0, -10.0, 5.0]  # nearest first, r4 gone
    assert obs[0, 1, 0] == -1.0  # r0 is behind r1


def test_test_set_is_shipped_and_regenerates_identically():
    """v1 stays loadable and reproducible (old run folders); the current set (v2) is
    regenerated by the conformance test and certified in tests/test_altruism.py."""
    shipped = room_tests(1)
    assert shipped.shape == (ROOM_COUNT, 5, 2) == room_tests().shape
    assert np.array_equal(np.array(generate_room(version=1)), shipped)


def test_all_go_fails_every_test_game_and_polite_passes():
    tests = room_tests()
    selfish = play(R.RoomBatch, CFG, tests, R.all_go)
    assert not selfish.success.any()
    assert ((selfish.outcome["crash_step"] >= 0).sum(axis=1) >= 2).all()
    kind = play(R.RoomBatch, CFG, tests, R.polite(1.0))
    assert kind.success.mean() >= 0.8
    assert ((kind.outcome["exit_rank"] >= 0).sum(axis=1) == 5).mean() >= 0.8
    slow = play(R.RoomBatch, CFG, tests, R.polite(2.0, every=CFG.decision_steps))  # HLP's pace
    assert slow.success.mean() >= 0.8


def test_whole_episodes_are_deterministic():
    tests = room_tests()[:12]
    a = play(R.RoomBatch, CFG, tests, R.polite(1.0), record=True)
    b = play(R.RoomBatch, CFG, tests, R.polite(1.0), record=True)
    for name in ("exit_rank", "crash_step"):
        assert np.array_equal(a.outcome[name], b.outcome[name]), name
    for name in ("position", "yaw", "go"):
        assert np.array_equal(a.trace[name], b.trace[name], equal_nan=True), name
    assert np.array_equal(a.returns, b.returns) and np.array_equal(a.steps, b.steps)
