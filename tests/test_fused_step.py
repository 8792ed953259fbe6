"""The compiled control step of the flat trainer against the numpy reference, bit for bit.

With ``learner.kernels = "numba"`` a flat game whose core offers
:class:`~altruism_mj.compiled_step.CompiledControl` trains through two compiled calls per
control step (the core's ``advance``, the learner's ``learn_act``); with ``"numpy"`` through the
reference loop of numpy calls. Both must give the same bytes.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from altruism_mj.compiled_step import CompiledControl
from altruism_mj.games.hallway import HallwayBatch, HallwayConfig
from tests.test_kernels import GRIDS, inputs, same
from training.games.hallway.learning import HallwayExperiment
from training.games.hallway.learning import task as hallway_task
from training.learners.facl import FACL, TrainingDiverged
from training.learners.flat_trainer import train_flat
from training.learners.fuzzy import FuzzyGrid


def _pair(grid: FuzzyGrid, n: int, rng: np.random.Generator, clip: bool) -> tuple[FACL, FACL]:
    gamma, sigma = rng.random(n), rng.random(n)
    pair = []
    for backend in ("numba", "numpy"):
        f = FACL(grid, n, gamma=gamma, sigma=sigma, alpha=0.1, beta=0.05,
                 output_limits=(-3.0, 3.0), clip_exploration=clip, kernels=backend)  # fmt: skip
        f._tables[:] = np.random.default_rng(1).normal(0, 2, f._tables.shape)
        pair.append(f)
    return pair[0], pair[1]


@pytest.mark.parametrize("clip", [True, False])
@pytest.mark.parametrize(("ranges", "mfs"), GRIDS[1:4])
def test_learn_act_is_fire_learn_and_act_of_the_numpy_facl(ranges, mfs, clip):
    """Chained over 80 steps: games ending (terminated) two learners at a time, learners that
    finished their own part, masked learners, and re-acting some rows as after a reset."""
    grid = FuzzyGrid(ranges, mfs)
    rng = np.random.default_rng(5)
    n, agents = 12, 2
    compiled, reference = _pair(grid, n, rng, clip)
    x = inputs(grid, rng, n)
    noise = rng.standard_normal(n) * 3
    flat, strength, _ = reference.fire_value(x)
    taken, value, exploration, _ = compiled.act_explore(flat, strength, noise)
    flat, strength = flat.copy(), strength.copy()
    ref_flat, ref_strength = flat.copy(), strength.copy()
    delta = np.empty(n)
    for step in range(80):
        x_next, reward = inputs(grid, rng, n), rng.standard_normal(n)
        terminated = rng.random(n // agents) < 0.2
        finished = None if step % 2 else rng.random(n) < 0.3
        learning = None if step % 3 else rng.random(n) < 0.5
        noise_next = rng.standard_normal(n) * 3
        # the reference: the numpy trainer's calls
        r_taken, r_value, r_explore, weights = reference.act_explore(ref_flat, ref_strength, noise)
        r_flat, r_strength, r_next = reference.fire_value(x_next)
        terminal = np.repeat(terminated, agents)
        if finished is not None:
            terminal = terminal | finished
        r_next = np.where(terminal, 0.0, r_next)
        r_delta = reference.learn(ref_flat, ref_strength, r_value, weights, reward, r_next,
                                  r_explore, learning)  # fmt: skip
        assert same(taken, r_taken) and same(value, r_value) and same(exploration, r_explore)
        fine = compiled.learn_act(x_next, flat, strength, value, exploration, reward, terminated,
                                  noise_next, taken, delta, finished, learning)  # fmt: skip
        assert fine
        assert same(delta, r_delta)
        assert same(flat, r_flat) and same(strength, r_strength)
        assert same(compiled._tables, reference._tables)
        if step % 5 == 4:  # some rows restart: fire new inputs and act on them again
            rows = np.flatnonzero(rng.random(n) < 0.4)
            fresh = inputs(grid, rng, len(rows))
            index, s = grid.fire(fresh)
            flat[rows], strength[rows] = index + rows[:, None] * grid.n_rules, s
            r_flat[rows], r_strength[rows] = flat[rows], strength[rows]
            again = compiled.act_explore(flat[rows], strength[rows], noise_next[rows], rows)
            taken[rows], value[rows], exploration[rows] = again[:3]
        ref_flat, ref_strength, noise = r_flat, r_strength, noise_next


def test_learn_act_reports_a_non_finite_td_error():
    grid = FuzzyGrid([(0.0, 1.0)] * 2, 3)
    compiled, _ = _pair(grid, 2, np.random.default_rng(0), True)
    x = np.full((2, 2), 0.5)
    flat, strength, _ = compiled.fire_value(x)
    taken, value, exploration, _ = compiled.act_explore(flat, strength, np.zeros(2))
    reward = np.array([0.0, np.nan])
    fine = compiled.learn_act(x, flat, strength, value, exploration, reward, np.zeros(1, bool),
                              np.zeros(2), taken, np.empty(2))  # fmt: skip
    assert not fine


@pytest.mark.parametrize("n", [1, 4, 33])
def test_hallway_advance_is_step_and_observations(n):
    """Random forces from starts near the line: crossings, time limits, resets, masked steps."""
    cfg = HallwayConfig(max_episode_seconds=3.0)
    compiled, reference = HallwayBatch(n, cfg), HallwayBatch(n, cfg)
    reference.kernels = "numpy"
    assert isinstance(compiled, CompiledControl)
    rng = np.random.default_rng(n)
    w, starts = rng.random(n), rng.uniform(11.0, 14.9, (n, 2))
    for env in (compiled, reference):
        env.w = w.copy()
        env.reset(np.arange(n), starts)
    ended_total = 0
    for step in range(120):
        force = rng.uniform(-3.0, 3.0, (n, 2))
        ids = None if step % 4 else np.flatnonzero(rng.random(n) < 0.6)
        ended = compiled.advance(force.reshape(-1).copy(), ids)
        out = reference.step(force, ids)
        got = compiled.control
        assert same(got.reward, out.reward)
        assert same(got.terminated, out.terminated) and same(got.truncated, out.truncated)
        assert same(got.success, out.success)
        assert same(got.observations, reference.observations())
        assert same(compiled.sim.state, reference.sim.state)
        assert same(compiled.steps, reference.steps)
        done = np.flatnonzero(out.terminated | out.truncated)
        assert ended == len(done)
        ended_total += ended
        again = rng.uniform(11.0, 14.9, (len(done), 2))
        for env in (compiled, reference):  # and the restarted races' observations in control
            env.reset(done, again)
            assert same(env.control.observations[done], env.observations()[done])
        assert same(compiled.control.observations, compiled.observations())
    assert ended_total > 0


def _train(backend: str, finished=None, runs: int = 3, episodes: int = 40):
    exp = HallwayExperiment()
    exp = dataclasses.replace(
        exp,
        learner=dataclasses.replace(exp.learner, kernels=backend, mfs=5),
        train=dataclasses.replace(exp.train, episodes=episodes),
        game=dataclasses.replace(exp.game, timestep=0.05, control_period=0.2),
    )
    task = dataclasses.replace(hallway_task(exp), finished=finished)
    genes = [
        {"gamma_sharon": 0.99, "gamma_diana": 0.9, "w": 0.5, "sigma": 0.5},
        {"gamma_sharon": 0.5, "gamma_diana": 0.999, "w": 0.1, "sigma": 1.5},
        {"gamma_sharon": 0.95, "gamma_diana": 0.95, "w": 0.9, "sigma": 0.2},
    ][:runs]
    seeds = np.random.SeedSequence(7).spawn(runs)
    return train_flat(task, genes, seeds)


def _own_finish(env: HallwayBatch) -> np.ndarray:
    return env.positions() >= 13.0


@pytest.mark.parametrize("finished", [None, _own_finish], ids=["game-end", "own-finish"])
def test_the_compiled_training_is_the_numpy_training(finished):
    """Whole trainings of three runs that end at different times: the same weights, outcomes
    and step counts, byte for byte."""
    compiled, reference = _train("numba", finished), _train("numpy", finished)
    for name in ("actor", "critic", "success", "episode_steps"):
        assert same(getattr(compiled, name), getattr(reference, name)), name
    assert compiled.env_steps == reference.env_steps
    steps = reference.episode_steps
    assert (steps < steps.max()).any()  # races that someone finished, not only time limits
    assert len(set(steps.sum(axis=1))) == len(steps)  # the runs end apart: masked steps ran


def test_the_fused_control_step_is_the_cores_and_the_learners_seams(monkeypatch):
    """The hallway's fused step (training/games/hallway/control.py) against the same training
    through ``HallwayBatch.advance`` and ``FACL.learn_act`` (no ``fused``), runs ending apart
    (masked steps): the same bytes, the fused step having played every control step."""
    from training.games.hallway import control

    played = []
    step = control.HallwayControl.step

    def counted(self, noise_row, ids):
        played.append(ids is None)
        return step(self, noise_row, ids)

    monkeypatch.setattr(control.HallwayControl, "step", counted)
    fused = _train("numba")
    monkeypatch.setattr(
        "training.games.hallway.learning.fused_step", None
    )  # the seams: task() then offers no fused step
    seams = _train("numba")
    for name in ("actor", "critic", "success", "episode_steps"):
        assert same(getattr(fused, name), getattr(seams, name)), name
    assert fused.env_steps == seams.env_steps
    assert len(played) == fused.episode_steps.sum(axis=1).max()  # every control step
    assert not all(played)  # and some of them masked


def test_the_fused_steps_warm_up_has_the_trainings_argument_types():
    """``compile_all`` (the bench's compile-time probe) calls the fused step's kernels with
    the argument types a training passes: a training after it compiles no new signature."""
    from training.games.hallway import control

    control.compile_all()
    kernels = (control.after_physics, control.restart_games)
    warmed = [len(k.signatures) for k in kernels]
    assert min(warmed) >= 1
    _train("numba")
    assert [len(k.signatures) for k in kernels] == warmed


def test_a_diverging_compiled_training_names_the_run():
    exp = HallwayExperiment()
    exp = dataclasses.replace(exp, train=dataclasses.replace(exp.train, episodes=3))
    genes = [{"gamma_sharon": 0.9, "gamma_diana": 0.9, "w": float("nan"), "sigma": 0.5}]
    with pytest.raises(TrainingDiverged, match=r"run 0 .*non-finite TD error at control step 0"):
        train_flat(hallway_task(exp), genes, np.random.SeedSequence(0).spawn(1))


def _mujoco_reset(env: HallwayBatch, ids: np.ndarray, starts: np.ndarray) -> None:
    """The reset through MuJoCo (mj_resetData, the writes, mj_forward) that the state-row
    write of ``SliderLockstep.reset`` replaces."""
    env.sim.reset(ids)
    env.sim.qpos[np.ix_(ids, env.x_address)] = starts
    env.sim.qvel[ids] = 0.0
    env.sim.ctrl[ids] = 0.0
    env.sim.forward(ids)
    env.steps[ids] = 0


@pytest.mark.parametrize("timestep", [0.05, 0.001])
def test_the_state_row_reset_is_mujocos_reset(timestep):
    """Races reset either way play the same physics afterwards, byte for byte, state rows
    (time, qpos, qvel, warm start, controls) included."""
    n, cfg = 6, HallwayConfig(timestep=timestep, control_period=0.2, max_episode_seconds=2.0)
    rows_reset, mujoco_reset = HallwayBatch(n, cfg), HallwayBatch(n, cfg)
    rng = np.random.default_rng(2)
    starts = rng.uniform(0.0, 12.0, (n, 2))
    rows_reset.reset(np.arange(n), starts)
    _mujoco_reset(mujoco_reset, np.arange(n), starts)
    resets = 0
    for _ in range(60):
        force = rng.uniform(-3.0, 3.0, (n, 2))
        a, b = rows_reset.step(force), mujoco_reset.step(force)
        assert same(rows_reset.sim.state, mujoco_reset.sim.state)
        assert same(a.reward, b.reward)
        done = np.flatnonzero(rng.random(n) < 0.2)
        again = rng.uniform(0.0, 12.0, (len(done), 2))
        rows_reset.reset(done, again)
        _mujoco_reset(mujoco_reset, done, again)
        assert same(rows_reset.sim.state, mujoco_reset.sim.state)
        resets += len(done)
    assert resets > 0


def test_the_planar_driver_reads_poses_in_one_gather():
    """xy() and velocity() gather the slides' state columns: the numbers of the qpos reads."""
    from altruism_mj.games.stag_hunt import StagHuntBatch, StagHuntConfig

    env = StagHuntBatch(7, StagHuntConfig())
    rng = np.random.default_rng(0)
    env.sim.qpos[:] = rng.normal(0, 3, env.sim.qpos.shape)
    env.sim.qvel[:] = rng.normal(0, 3, env.sim.qvel.shape)
    d = env.driver
    ids = np.array([0, 3, 6])
    for rows in (None, ids):
        qpos = env.sim.qpos if rows is None else env.sim.qpos[rows]
        qvel = env.sim.qvel if rows is None else env.sim.qvel[rows]
        xy = np.stack([qpos[:, d._x], qpos[:, d._y]], axis=-1) + d.origin
        v = np.stack([qvel[:, d._vxd], qvel[:, d._vyd]], axis=-1)
        assert same(d.xy(rows), xy) and same(d.velocity(rows), v)


def _planar_cases():
    from altruism_mj.games.room import RoomBatch, RoomConfig
    from altruism_mj.games.room import random_action as room_action
    from altruism_mj.games.room_contact import RoomContactBatch, RoomContactConfig
    from altruism_mj.games.stag_hunt import StagHuntBatch, StagHuntConfig
    from altruism_mj.games.stag_hunt import random_action as stag_action

    return {
        "stag_hunt": (StagHuntBatch, StagHuntConfig(), stag_action),
        "room": (RoomBatch, RoomConfig(), room_action),
        "room_diff_drive": (
            RoomBatch,
            RoomConfig(robot="diff_drive", timestep=0.002),
            room_action,
        ),
        "room_contact": (RoomContactBatch, RoomContactConfig(), room_action),
    }


@pytest.mark.parametrize("case", ["stag_hunt", "room", "room_diff_drive", "room_contact"])
def test_the_planar_games_state_row_reset_is_mujocos_reset(case):
    """Each core's reset through ``Lockstep.clear`` (state rows) against the same reset with
    MuJoCo's reset before it and mj_forward after it, as the cores did: the same physics and
    rules afterwards, byte for byte."""
    core, config, random_action = _planar_cases()[case]
    n = 4
    rows_reset, mujoco_reset = core(n, config), core(n, config)

    def reset_through_mujoco(ids, starts):
        mujoco_reset.sim.reset(ids)  # mj_resetData: the rows are then already clear()'s
        type(mujoco_reset).reset(mujoco_reset, ids, starts)
        mujoco_reset.sim.forward(ids)

    mujoco_reset.reset = reset_through_mujoco
    rng = np.random.default_rng(4)
    everyone = np.arange(n)
    starts = rows_reset.sample_starts(rng, n)
    for env in (rows_reset, mujoco_reset):
        env.reset(everyone, starts)
    assert same(rows_reset.sim.state, mujoco_reset.sim.state)
    for step in range(12):
        action = random_action(rng, rows_reset)
        a, b = rows_reset.step(action), mujoco_reset.step(action)
        assert same(rows_reset.sim.state, mujoco_reset.sim.state), step
        assert same(a.reward, b.reward) and same(a.terminated, b.terminated)
        if step % 4 == 1:
            ids = np.flatnonzero(rng.random(n) < 0.5)
            again = rows_reset.sample_starts(rng, len(ids))
            for env in (rows_reset, mujoco_reset):
                env.reset(ids, again)
            assert same(rows_reset.sim.state, mujoco_reset.sim.state)
