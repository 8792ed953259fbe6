"""The contact room (issue 18): contact physics, the measured impulse, the scripts, the set."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from altruism_mj import testsets
from altruism_mj.contract import PlanarAction
from altruism_mj.errors import ConfigError
from altruism_mj.games import room_contact as RC
from altruism_mj.games.room_contact.testset import _HERE, room_contact_tests
from altruism_mj.play import play

CONFIG = RC.RoomContactConfig()
#: the other three robots, out of the way in the room's south corners, told to stop
ASIDE = [[1.0, 1.0], [9.0, 1.0], [1.0, 4.0], [3.0, 1.0]]


def _core(xy, yaw, config: RC.RoomContactConfig = CONFIG) -> RC.RoomContactBatch:
    env = RC.RoomContactBatch(1, config, nthread=1)
    starts = np.array([xy + ASIDE[: 5 - len(xy)]], dtype=np.float64)
    env.reset(np.array([0]), starts)
    yaws = np.array([list(yaw) + [np.pi / 2] * (5 - len(yaw))])
    env.driver.set_pose(np.array([0]), starts, yaws)
    env.sim.forward(np.array([0]))
    return env


def _ids(model, kind, names):
    return [mujoco.mj_name2id(model, kind, n) for n in names]


def test_hulls_and_walls_have_frictional_contacts_and_every_robot_its_sensors():
    model = RC.build_model(CONFIG)
    hulls = _ids(model, mujoco.mjtObj.mjOBJ_GEOM, [f"{a}/hull" for a in RC.AGENTS])
    assert (model.geom_condim[hulls] == 3).all()
    np.testing.assert_array_equal(model.geom_friction[hulls, 0], CONFIG.robot_friction)
    wall = _ids(model, mujoco.mjtObj.mjOBJ_GEOM, ["wall_north_west"])[0]
    assert model.geom_priority[wall] == 1 and model.geom_friction[wall, 0] == CONFIG.wall_friction
    assert model.nsensor == 10 + 5 and (model.sensor_type == mujoco.mjtSensor.mjSENS_CONTACT).all()
    free = model.jnt_type == mujoco.mjtJoint.mjJNT_FREE
    assert free.sum() == 5 and model.opt.timestep == 0.002  # wheeled robots by default


def test_bad_config_values_get_one_line_naming_the_key():
    from altruism_mj.config import from_mapping

    with pytest.raises(ConfigError, match="door_width"):
        from_mapping(RC.RoomContactConfig, {"door_width": 0.1}, "test")
    with pytest.raises(ConfigError, match="timestep"):
        RC.build_model(RC.RoomContactConfig(timestep=0.02, control_period=0.2))


def _reference_impulse(env, steps, heading, go, pair):
    """Step the batch and, beside it, one MjData from the same state with the same controls,
    summing mj_contactForce over every physics step in which the pair's hulls touch; also the
    per-physics-step x velocities and x contact forces of the pair (world frame)."""
    model = env.sim.model
    data = env.sim.get_data(0)
    hulls = _ids(model, mujoco.mjtObj.mjOBJ_GEOM, [f"{RC.AGENTS[i]}/hull" for i in pair])
    roots = _ids(model, mujoco.mjtObj.mjOBJ_JOINT, [f"{RC.AGENTS[i]}/root" for i in pair])
    dofs = model.jnt_dofadr[roots]
    force, total, touching = np.zeros(6), 0.0, []
    vx, fx = [], []
    for _ in range(steps):
        env.step(PlanarAction(heading, go))
        data.ctrl[:] = env.sim.ctrl[0]
        for _ in range(CONFIG.substeps):
            mujoco.mj_step(model, data)
            on_first = 0.0
            hit = False
            for c in range(data.ncon):
                contact = data.contact[c]
                if {contact.geom1, contact.geom2} == set(hulls):
                    mujoco.mj_contactForce(model, data, c, force)
                    total += np.linalg.norm(force[:3]) * model.opt.timestep
                    world = contact.frame.reshape(3, 3).T @ force[:3]  # on geom2, world frame
                    on_first = world[0] if contact.geom2 == hulls[0] else -world[0]
                    hit = True
            touching.append(hit)
            vx.append(data.qvel[dofs].copy())
            fx.append(on_first)
    np.testing.assert_array_equal(data.qpos, env.sim.qpos[0])  # the batch is this MjData
    return total, np.array(touching), np.array(vx), np.array(fx)


def test_head_on_robots_exchange_momentum_and_the_impulse_is_mj_contact_force_summed():
    env = _core([[4.0, 7.5], [6.0, 7.5]], [0.0, np.pi])
    heading = np.array([[0.0, np.pi, 0, 0, 0]])
    go = np.array([[True, True, False, False, False]])
    total, touching, vx, _ = _reference_impulse(env, 10, heading, go, (0, 1))
    assert touching.any() and total > 1.0
    reported = env.robot_impulse[0]
    assert reported[0] == pytest.approx(total, rel=0.01)
    assert reported[1] == pytest.approx(total, rel=0.01)  # both receive the pair's impulse
    assert reported[2:].sum() == 0.0 and env.wall_impulse.sum() == 0.0
    first = int(np.argmax(touching))
    before, after = vx[first - 1], vx[first + 25]  # 50 ms into the contact
    assert before[0] > 0.9 and before[1] < -0.9  # driving at each other at 1 m/s
    assert abs(after[0]) < 0.1 and abs(after[1]) < 0.1  # the contact stopped both
    assert abs(vx[first:].sum(axis=1)).max() < 1e-9  # the pair's momentum stays zero


def test_a_pushed_robot_gains_the_momentum_the_pusher_loses():
    env = _core([[4.0, 7.5], [4.6, 7.5]], [0.0, 0.0])
    heading = np.zeros((1, 5))
    go = np.array([[True, False, False, False, False]])  # r1 stands, wheels braked
    x1 = env.agent_xy()[0, 1, 0]
    total, touching, vx, fx = _reference_impulse(env, 10, heading, go, (0, 1))
    assert env.robot_impulse[0, 0] == pytest.approx(total, rel=0.01)
    first = int(np.argmax(touching))
    window = slice(first, first + 25)
    pushed = -fx[window].sum() * CONFIG.timestep  # x impulse on r1 = minus that on r0
    assert pushed > 0.5  # N s, the push through the contact
    assert vx[first - 1, 0] > 0.9 and abs(vx[first - 1, 1]) < 1e-3  # r0 drives, r1 stands
    assert vx[window][:, 1].max() > 0.1  # the contact sets r1 moving east, against its brakes
    assert vx[first + 25, 0] < 0.3  # while r0 loses most of its speed
    assert env.agent_xy()[0, 1, 0] > x1  # r1 is pushed back


def _drive_along_the_east_wall(config, x0: float, degrees: float):
    """r0 driven at ``degrees`` (90: due north) from (x0, 5) for 2 s: its position after each
    control step and the wall impulse it took in each."""
    env = _core([[x0, 5.0]], [np.deg2rad(degrees)], config)
    heading = np.array([[np.deg2rad(degrees), 0, 0, 0, 0]])
    go = np.array([[True, False, False, False, False]])
    xy, taken = [], []
    for _ in range(10):
        before = env.wall_impulse[0, 0]
        env.step(PlanarAction(heading, go))
        xy.append(env.agent_xy()[0, 0].copy())
        taken.append(env.wall_impulse[0, 0] - before)
    return np.array(xy), np.array(taken)


def test_a_robot_pressed_against_a_wall_slides_along_it():
    """Driven 30 degrees into the east wall (friction 0.3) a slide-and-yaw robot stays pressed
    against it and slides north (measured: 1.375 m in 2 s, about 2 N s of wall impulse per
    control step)."""
    config = RC.RoomContactConfig(robot="point_mass")
    xy, taken = _drive_along_the_east_wall(config, 9.8, 60.0)
    assert (xy[:, 0] <= 10.0 - 0.15 + 0.01).all()  # at the wall, not in it
    assert (taken > 0.5).all()  # pressed against it in every control step
    assert xy[-1, 1] - 5.0 > 1.2  # and slid north along it


def test_a_wheeled_robot_grazing_a_wall_slides_and_one_pressed_into_it_is_pinned():
    """The wheeled robot slides along a wall it grazes (5 degrees in: 1.83 m in 2 s), but
    pressed against it, its chassis rolls away from the wall, the load moves onto the outer
    wheel and the robot turns into the wall, where it cannot roll sideways: pinned (measured
    from contact at 2 degrees in: 0.11 m in 2 s, heading 27 degrees). A frictionless wall pins
    it the same way (0.14 m, heading 28 degrees): the roll and the wheels' rolling constraint
    hold it, not the wall's friction. That is how wheeled robots stick on the door's jambs and
    why the go path lines up on the door's axis."""
    xy, taken = _drive_along_the_east_wall(CONFIG, 9.7, 85.0)
    assert xy[-1, 1] - 5.0 > 1.5 and taken[-1] > 0.5 and xy[-1, 0] <= 10.0 - 0.15 + 0.03
    for wall_friction in (CONFIG.wall_friction, 0.0):
        config = RC.RoomContactConfig(wall_friction=wall_friction)
        xy, taken = _drive_along_the_east_wall(config, 9.85, 88.0)
        assert (taken > 0.5).all() and xy[-1, 1] - 5.0 < 0.3


#: the walls as rectangles (x0, y0, x1, y1), inner faces on x = 0, 10 and y = 0, 10
def _walls() -> np.ndarray:
    half, t = CONFIG.door_width / 2.0, 0.2
    return np.array([
        [-t, -t, 10.0 + t, 0.0], [-t, -t, 0.0, 10.0 + t], [10.0, -t, 10.0 + t, 10.0 + t],
        [-t, 10.0, 5.0 - half, 10.0 + t], [5.0 + half, 10.0, 10.0 + t, 10.0 + t],
    ])  # fmt: skip


def _check_no_tunnelling(env: RC.RoomContactBatch, hulls: list[int], inside: np.ndarray) -> None:
    """Every physics step of the last control step: no hull through a wall or another hull
    (the hulls' centres, ``geom_xpos``, recorded per physics step; the chassis pitches)."""
    centre = env.last_record["geom_xpos"][:, :, hulls]  # (n, substeps, 5, 3)
    radius, slack = 0.15, 0.02
    walls = _walls()
    xy = centre[..., None, :2]  # against every wall rectangle
    nearest = np.clip(xy, walls[:, :2], walls[:, 2:])
    to_wall = np.linalg.norm(xy - nearest, axis=-1).min(axis=-1)  # (n, substeps, 5)
    assert (to_wall[np.broadcast_to(inside[:, None], to_wall.shape)] >= radius - slack).all()
    assert (centre[..., 1][np.broadcast_to(inside[:, None], to_wall.shape)] > 0.0).all()
    pairs = RC.PAIRS
    distance = np.linalg.norm(centre[:, :, pairs[:, 0]] - centre[:, :, pairs[:, 1]], axis=-1)
    both = (inside[:, pairs[:, 0]] & inside[:, pairs[:, 1]])[:, None, :]
    assert (distance[np.broadcast_to(both, distance.shape)] >= 2 * radius - slack).all()


def test_nothing_tunnels_under_all_go_at_the_configured_timestep():
    starts = room_contact_tests()
    env = RC.RoomContactBatch(len(starts), CONFIG, nthread=1)
    env.extra_record = ("geom_xpos",)
    hulls = _ids(env.sim.model, mujoco.mjtObj.mjOBJ_GEOM, [f"{a}/hull" for a in RC.AGENTS])
    env.reset(np.arange(len(starts)), starts)
    policy = RC.all_go(CONFIG)
    for _ in range(CONFIG.max_steps):
        inside = env.in_room.copy()
        env.step(policy(env))
        _check_no_tunnelling(env, hulls, inside)


def _check_certificate(starts, selfish, kind, counts, path=""):
    """All-go fails every game, polite passes every one, and the faster-is-slower ratio of
    ``path`` recorded in the file is the one these games give."""
    assert selfish.success.sum() == 0
    assert kind.success.sum() == len(starts)
    jam = selfish.outcome["robots_out"] < 5
    assert (jam | (selfish.outcome["damage"] >= CONFIG.damage_threshold)).all()
    assert (kind.outcome["damage"] < CONFIG.damage_threshold).all()
    ratio = selfish.outcome["evacuation_time"].mean() / kind.outcome["evacuation_time"].mean()
    assert ratio == pytest.approx(counts[f"faster_is_slower_ratio{path}"], abs=1e-3)
    assert ratio > 1.0


def _counts(version):
    data = json.loads(testsets.testset_path(_HERE, "room_contact", version).read_text())
    return data["certification"]["counts"]


@pytest.mark.parametrize("version", [1, 2])
def test_all_go_fails_every_test_game_and_polite_passes_every_one(version):
    starts = room_contact_tests(version)
    selfish = play(RC.RoomContactBatch, CONFIG, starts, RC.all_go(CONFIG), nthread=1)
    kind = play(RC.RoomContactBatch, CONFIG, starts, RC.polite_policy(CONFIG), nthread=1)
    _check_certificate(starts, selfish, kind, _counts(version))


def test_v2_is_certified_along_the_learned_go_llp_it_records_too():
    """Test set v2 holds for the learner's go LLP as well: along the LLP recorded in the file
    (replayed by the benchmark alone), all-go fails every game and polite passes every one."""
    from altruism_mj.games.room import go_along, polite
    from altruism_mj.games.room_contact.testset import recorded_go, recorded_llp

    assert recorded_llp(1) is None  # v1: the scripted path only
    go = recorded_go(recorded_llp(2))
    starts = room_contact_tests(2)
    selfish = play(RC.RoomContactBatch, CONFIG, starts, go_along(go), nthread=1)
    kind = play(RC.RoomContactBatch, CONFIG, starts, polite(1.0, steer=go), nthread=1)
    _check_certificate(starts, selfish, kind, _counts(2), "_llp")


def test_v1_regenerates_identically():
    from altruism_mj.games.room_contact.testset import generate_room_contact

    assert generate_room_contact(version=1) == room_contact_tests(1).tolist()


def test_terms_and_outcomes_add_up_over_a_game():
    starts = room_contact_tests()[:2]
    played = play(RC.RoomContactBatch, CONFIG, starts, RC.all_go(CONFIG), w=0.3, nthread=1)
    damage = played.outcome["robot_impulse"] + played.outcome["wall_impulse"]
    np.testing.assert_allclose(played.outcome["damage"], damage.sum(axis=1))
    np.testing.assert_allclose(
        played.individual_terms["damage"], -CONFIG.damage_cost * damage, atol=1e-9
    )
    team = played.individual.sum(axis=1, keepdims=True)
    np.testing.assert_allclose(played.returns, 0.3 * played.individual + 0.7 * team, atol=1e-9)


def test_the_altruism_measures_work_through_the_spec_s_selfish_counterfactual():
    """Polite measured against all-go (the spec's selfish policy) on two test games: each
    game's waiting robots give something up (time, exit order) and the others gain (damage
    avoided, a faster exit); all-go against itself gives nothing."""
    from altruism_mj.altruism import measure_scripted

    starts = room_contact_tests()[:2]
    kind = measure_scripted(RC.SPEC, CONFIG, starts, "polite", nthread=1)
    selfish = measure_scripted(RC.SPEC, CONFIG, starts, "all_go", nthread=1)
    assert kind.terms == RC.INDIVIDUAL_TERMS and kind.passed.all()
    assert kind.altruists.any(axis=-1).all()  # every polite game has an altruist
    assert not selfish.altruists.any()
    np.testing.assert_array_equal(selfish.cost, 0.0)
