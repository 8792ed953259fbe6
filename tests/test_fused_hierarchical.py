"""The compiled control step of the hierarchical trainer against the numpy reference, bit for bit.

With ``learner.kernels = "numba"`` the stag hunt and the room train through the core's
``advance`` (:class:`~altruism_mj.compiled_step.CompiledGameStep`: the planar driver's commands
in two kernels around numpy's trigonometry, the physics, the rules kernels, no ``GameStep``
built), the HLP's decisions and episode ends in one kernel each (``kernels.decide``,
``kernels.finish``) and the trainer's episode bookkeeping in one (``episodes.end_games``);
with ``"numpy"`` through
``step`` and the numpy HLP. Both must give the same bytes. The stag hunt's training fuses the
whole control step (:mod:`training.games.stag_hunt.control`): the same bytes again.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from altruism_mj import planar_commands
from altruism_mj.compiled_step import CompiledGameStep
from altruism_mj.contract import PlanarAction
from altruism_mj.games.room import rules as room_rules
from altruism_mj.games.room.core import RoomBatch, RoomConfig, door_heading
from altruism_mj.games.stag_hunt import StagHuntBatch, StagHuntConfig
from altruism_mj.games.stag_hunt import rules as stag_rules
from tests.test_kernels import GRIDS, inputs, same
from training.games.room import control as room_control
from training.games.room.control import RoomControl
from training.games.room.learning import RoomExperiment
from training.games.room.learning import task as room_task
from training.games.stag_hunt import control as stag_control
from training.games.stag_hunt.control import StagHuntControl
from training.games.stag_hunt.learning import StagHuntExperiment
from training.games.stag_hunt.learning import task as stag_task
from training.learners.episodes import deciding_slots
from training.learners.episodes import end_games as end_games_kernel
from training.learners.facl import TrainingDiverged
from training.learners.fuzzy import FuzzyGrid
from training.learners.hierarchical import HighLevelPolicy, SlotFACL
from training.learners.hierarchical_trainer import end_games, train_hierarchical


@pytest.mark.parametrize("core", [StagHuntBatch, RoomBatch])
def test_the_compiled_commands_are_the_drivers_apply(core):
    """``drive``'s two kernels and numpy's trigonometry write the state rows ``apply`` writes:
    headings far outside [-pi, pi], exactly pi, -0.0, robots that stop and go."""
    config = StagHuntConfig() if core is StagHuntBatch else RoomConfig()
    rng = np.random.default_rng(0)
    n = 7
    applied, commanded = core(n, config), core(n, config)
    starts = applied.sample_starts(rng, n)
    for env in (applied, commanded):
        env.reset(np.arange(n), starts)
    for k in range(30):
        heading = rng.uniform(-7.0, 7.0, (n, core.n_agents))
        heading[0, 0], heading[1, 1] = np.pi, -0.0
        moving = rng.random(heading.shape) < 0.7
        applied.driver.apply(heading, config.speed * moving)
        speeds = commanded.driver.command(heading, moving, config.speed)
        assert same(speeds, config.speed * moving)
        assert same(applied.sim.state, commanded.sim.state), k
        applied.sim.step()
        commanded.sim.step()


def test_the_commands_first_kernel_forms_numpys_complex_turn_bit_for_bit():
    """``command_inputs`` writes ``1j * (heading - yaw)`` as numpy's complex multiplication
    forms it, part by part and sign of zero included, so numpy's ``exp`` of it is the same."""
    rng = np.random.default_rng(7)
    special = [0.0, -0.0, np.inf, -np.inf, np.nan, np.pi, -np.pi, 1e300, -1e-300]
    heading = np.concatenate([rng.uniform(-10.0, 10.0, 10**5), special]).reshape(-1, 1)
    state, yaw_column = np.zeros((len(heading), 1)), np.zeros(1, dtype=np.int64)
    rotation, speeds = np.empty(heading.shape, np.complex128), np.empty(heading.shape)
    moving = np.ones(heading.shape, dtype=bool)
    planar_commands.command_inputs(state, yaw_column, heading, moving, 1.0, rotation, speeds)
    with np.errstate(invalid="ignore"):
        want = 1j * (heading - 0.0)
        assert want.tobytes() == rotation.tobytes()
        assert np.exp(want).tobytes() == np.exp(rotation).tobytes()


@pytest.mark.parametrize("core", [StagHuntBatch, RoomBatch])
def test_the_compiled_positions_parking_and_stops_are_the_drivers(core):
    """``positions`` reads what ``xy`` reads (every row and some rows); ``park`` and
    ``stop_outside`` write the state rows ``move_to`` with ``halt`` and ``stop`` write."""
    config = StagHuntConfig() if core is StagHuntBatch else RoomConfig()
    rng = np.random.default_rng(1)
    n, agents = 9, core.n_agents
    numpy_rows, compiled_rows = core(n, config), core(n, config)
    starts = numpy_rows.sample_starts(rng, n)
    for env in (numpy_rows, compiled_rows):
        env.reset(np.arange(n), starts)
    for k in range(12):
        heading = rng.uniform(-4.0, 4.0, (n, agents))
        moving = rng.random((n, agents)) < 0.8
        for env in (numpy_rows, compiled_rows):
            env.driver.command(heading, moving, config.speed)
            env.sim.step()
        driver = compiled_rows.driver
        ids = np.flatnonzero(rng.random(n) < 0.5)
        assert same(driver.positions(), numpy_rows.driver.xy())
        assert same(driver.positions(ids), numpy_rows.driver.xy(ids))
        env_k = np.flatnonzero(rng.random(n) < 0.4)
        agent_k = rng.integers(0, agents, len(env_k))
        spots = rng.uniform(-1.0, 12.0, (agents, 2))
        numpy_rows.driver.move_to(env_k, agent_k, spots[agent_k])
        numpy_rows.driver.halt(env_k, agent_k)
        driver.park(env_k, agent_k, spots)
        keep = rng.random((n, agents)) < 0.7
        e, a = (~keep).nonzero()
        numpy_rows.driver.stop(e, a)
        driver.stop_outside(keep)
        assert same(numpy_rows.sim.state, compiled_rows.sim.state), k


def _play_both(core, config, action, n: int, steps: int, seed: int):
    """``step`` on one batch and ``advance`` on another, the same actions, masks and resets;
    asserts after every step that the outcomes and the state rows are the same bytes."""
    rng = np.random.default_rng(seed)
    stepped, advanced = core(n, config), core(n, config)
    assert isinstance(advanced, CompiledGameStep)
    starts = stepped.sample_starts(rng, 4 * steps)
    used = n
    for env in (stepped, advanced):
        env.w = np.linspace(0.0, 1.0, n)
        env.reset(np.arange(n), starts[:n])
    ended_games = 0
    live = np.ones(n, dtype=bool)
    for k in range(steps):
        act = action(stepped, rng)
        ids = np.arange(n) if k % 3 == 0 else np.flatnonzero(live)
        ids_or_all = None if len(ids) == n else ids
        step = stepped.step(act, ids_or_all)
        ended = advanced.advance(act, ids_or_all)
        for name in ("reward", "terminated", "truncated", "success"):
            assert same(getattr(step, name), getattr(advanced.last_step, name)), (k, name)
        assert same(stepped.sim.state, advanced.sim.state), k
        # the positions a compiled step keeps are the ones the state rows hold
        assert same(advanced.positions_now(), stepped.agent_xy()), k
        done = np.flatnonzero(step.terminated | step.truncated)
        assert ended == len(done)
        ended_games += len(done)
        if len(done):
            for env in (stepped, advanced):
                env.reset(done, starts[used : used + len(done)])
            used += len(done)
            assert same(advanced.positions_now(), stepped.agent_xy()), k
        live = rng.random(n) < 0.85
    return ended_games, advanced


def _stag_action(env: StagHuntBatch, rng: np.random.Generator) -> np.ndarray:
    goals = env.config.goals()
    aim = goals[rng.integers(0, 2, (env.n_envs, 3))] - env.agent_xy()
    return np.arctan2(aim[..., 1], aim[..., 0]) + rng.normal(0.0, 0.3, (env.n_envs, 3))


def _room_action(env: RoomBatch, rng: np.random.Generator) -> PlanarAction:
    heading = door_heading(env.agent_xy()) + rng.normal(0.0, 0.3, (env.n_envs, 5))
    return PlanarAction(heading, rng.random((env.n_envs, 5)) < 0.8)


@pytest.mark.parametrize("n", [1, 9])
def test_stag_hunt_advance_is_step(n):
    ended, _ = _play_both(StagHuntBatch, StagHuntConfig(), _stag_action, n, 300, seed=n)
    assert ended > n  # games ended and restarted (commitments and time limits)


@pytest.mark.parametrize("n", [1, 8])
def test_room_advance_is_step(n):
    ended, advanced = _play_both(RoomBatch, RoomConfig(), _room_action, n, 1500, seed=n)
    assert ended > n
    assert advanced.near_steps > 0  # rooms stepped substep by substep (robots close) ran too


def _hlp_pair(grid: FuzzyGrid, slots: int, learners: int, order, rng, clip: bool):
    learner = rng.integers(0, learners, slots)
    gamma, sigma = rng.random(learners), rng.random(learners)
    pair = []
    for backend in ("numba", "numpy"):
        facl = SlotFACL(
            grid,
            learners,
            gamma=gamma,
            sigma=sigma,
            alpha=0.3,
            beta=0.15,
            output_limits=(-1.0, 1.0),
            clip_exploration=clip,
            kernels=backend,
        )
        weights = np.random.default_rng(1).normal(0.0, 1.0, (2, learners, grid.n_rules))
        facl.core.actor[:], facl.core.critic[:] = weights
        pair.append(HighLevelPolicy(facl, learner, order))
    return pair


@pytest.mark.parametrize("clip", [True, False])
@pytest.mark.parametrize("sequential", [False, True], ids=["synchronous", "sequential"])
@pytest.mark.parametrize(("ranges", "mfs"), [GRIDS[1], GRIDS[3], GRIDS[4]])
def test_the_compiled_decide_is_the_numpy_hlp(ranges, mfs, sequential, clip):
    """60 decision rounds of slots sharing learners, with rewards collected between them and
    episodes finished: every table and every piece of bookkeeping the same bytes."""
    grid = FuzzyGrid(ranges, mfs)
    rng = np.random.default_rng(3)
    slots, learners = 15, 4
    order = np.tile(np.arange(5), 3) if sequential else None
    compiled, reference = _hlp_pair(grid, slots, learners, order, rng, clip)
    for _ in range(60):
        obs = inputs(grid, rng, slots)
        deciding = rng.random(slots) < 0.6
        noise = rng.standard_normal(slots)
        outputs = [hlp.decide(obs, deciding, noise).copy() for hlp in (compiled, reference)]
        assert same(*outputs)
        reward = rng.standard_normal(slots)
        ending = rng.random(slots) < 0.15
        for hlp in (compiled, reference):
            hlp.collect(reward)
            hlp.finish(ending)
    fields = ("flat", "strength", "exploration", "pending", "collected", "output", "decisions")
    for name in fields:
        assert same(getattr(compiled, name), getattr(reference, name)), name
    for table in ("actor", "critic"):
        assert same(getattr(compiled.facl, table), getattr(reference.facl, table)), table


@pytest.mark.parametrize("what", ["TD error", "HLP output"])
def test_the_compiled_decide_names_what_diverged(what):
    grid = FuzzyGrid(*GRIDS[1])
    rng = np.random.default_rng(4)
    for hlp in _hlp_pair(grid, 6, 2, None, rng, clip=True):
        obs = inputs(grid, rng, 6)
        hlp.decide(obs, np.ones(6, dtype=bool), np.zeros(6))
        if what == "TD error":
            hlp.collect(np.array([0.0, np.nan, 0.0, 0.0, np.inf, 0.0]))
            noise = np.zeros(6)
        else:
            noise = np.array([0.0, 0.0, np.nan, 0.0, 0.0, 0.0])
        with pytest.raises(TrainingDiverged, match=f"non-finite {what} at control step 1"):
            hlp.decide(obs, np.ones(6, dtype=bool), noise)


@pytest.mark.parametrize("sequential", [False, True], ids=["synchronous", "sequential"])
def test_the_compiled_finish_names_a_diverged_td_error_and_writes_nothing_after(sequential):
    """A non-finite reward at an episode's end: both backends raise the same error, and the
    compiled one leaves the open decisions open, as the numpy path does when it raises."""
    grid = FuzzyGrid(*GRIDS[1])
    rng = np.random.default_rng(5)
    order = np.tile(np.arange(3), 2) if sequential else None
    pair = _hlp_pair(grid, 6, 2, order, rng, clip=True)
    obs, everyone = inputs(grid, rng, 6), np.ones(6, dtype=bool)
    for hlp in pair:
        hlp.decide(obs, everyone, np.zeros(6))
        hlp.collect(np.array([0.0, 0.0, np.nan, 0.0, 0.0, 0.0]))
        with pytest.raises(TrainingDiverged, match="non-finite TD error at control step 1"):
            hlp.finish(everyone)
    compiled, reference = pair
    for name in ("pending", "collected"):
        assert same(getattr(compiled, name), getattr(reference, name)), name
    assert compiled.pending[2]
    for table in ("actor", "critic"):
        assert same(getattr(compiled.facl, table), getattr(reference.facl, table)), table


@pytest.mark.parametrize("per_run", [1, 3, 8])
def test_the_compiled_episode_bookkeeping_is_the_numpy_one(per_run):
    """Random games ending, step after step, until every run has played all its episodes:
    the same outcomes booked, the same games restarted with the same runs' episodes, and the
    same games stopped, whichever runs' games end together."""
    rng = np.random.default_rng(per_run)
    runs, episodes = 3, 11
    n_envs = runs * per_run
    run_of_env = np.repeat(np.arange(runs), per_run)

    def fresh():
        return {
            "episode_of_env": np.tile(np.arange(per_run), runs),
            "next_start": np.full(runs, per_run),
            "success": np.zeros((runs, episodes), dtype=bool),
            "episode_steps": np.zeros((runs, episodes), dtype=np.int64),
            "live": np.ones(n_envs, dtype=bool),
        }

    compiled, reference = fresh(), fresh()
    buffers = tuple(np.empty(n_envs, dtype=np.int64) for _ in range(3))
    rounds = stops = 0
    while reference["live"].any():
        rounds += 1
        terminated = rng.random(n_envs) < 0.3
        truncated = ~terminated & (rng.random(n_envs) < 0.2)
        terminated &= reference["live"]
        truncated &= reference["live"]
        game_success, steps = rng.random(n_envs) < 0.5, rng.integers(1, 99, n_envs)
        ended, n_restart, stopped = end_games_kernel(
            terminated, truncated, game_success, steps, episodes, run_of_env,
            *compiled.values(), *buffers,
        )  # fmt: skip
        want = end_games(
            terminated | truncated, game_success, steps, episodes, run_of_env, *reference.values()
        )
        got = (ended, *(b[:n_restart] for b in buffers), stopped)
        assert got[0] == want[0] and got[-1] == want[-1]
        for a, b in zip(got[1:-1], want[1:-1], strict=True):
            assert same(a, b)
        for name in reference:
            assert same(compiled[name], reference[name]), name
        stops += stopped
    assert reference["episode_steps"].all()  # every episode of every run was booked
    assert stops >= 1 and rounds > episodes // per_run


@pytest.mark.parametrize("decision_steps", [1, 3])
def test_the_compiled_deciding_slots_are_the_numpy_loops(decision_steps):
    """Who decides: the agents free to, in live games at a decision, raveled slot by slot,
    and how many, as the numpy loop's ``(live & due)[:, None] & free``."""
    rng = np.random.default_rng(decision_steps)
    n_envs, agents = 11, 3
    deciding = np.ones(n_envs * agents, dtype=bool)  # every slot overwritten
    counts = []
    for _ in range(40):
        steps = rng.integers(0, 9, n_envs)
        live = rng.random(n_envs) < 0.8
        free = rng.random((n_envs, agents)) < 0.6
        count = deciding_slots(steps, decision_steps, live, free, deciding)
        want = ((live & (steps % decision_steps == 0))[:, None] & free).ravel()
        assert same(deciding, want)
        assert count == np.count_nonzero(want)
        counts.append(count)
    assert 0 < max(counts) < n_envs * agents  # some decide, never all


def _trained(task, kernels: str, episodes: int):
    exp = task.exp
    exp = dataclasses.replace(
        exp,
        learner=dataclasses.replace(exp.learner, kernels=kernels, games_per_run=3),
        train=dataclasses.replace(exp.train, episodes=episodes),
    )
    genes = [{**dict.fromkeys(task.gamma_genes, 0.9), "w": w, "sigma": 0.5} for w in (0.0, 0.7)]
    return train_hierarchical(
        dataclasses.replace(task, exp=exp), genes, np.random.SeedSequence(2).spawn(2)
    )


@pytest.mark.parametrize("game", ["stag_hunt", "room"])
def test_the_compiled_hierarchical_training_is_the_numpy_training(game):
    """Whole trainings of two runs, compiled against numpy: the same weights and outcomes
    (LLPs trained briefly and not cached: any LLP will do for the comparison)."""
    make, exp_type, episodes = {
        "stag_hunt": (stag_task, StagHuntExperiment, 40),
        "room": (room_task, RoomExperiment, 8),
    }[game]
    exp = exp_type()
    llp = dataclasses.replace(exp.learner.llp, episodes=40, cache="")
    exp = dataclasses.replace(exp, learner=dataclasses.replace(exp.learner, llp=llp))
    task = make(exp)
    compiled, reference = _trained(task, "numba", episodes), _trained(task, "numpy", episodes)
    for name in ("actor", "critic", "success", "episode_steps"):
        assert same(getattr(compiled, name), getattr(reference, name)), name
    assert compiled.env_steps == reference.env_steps
    steps = reference.episode_steps
    assert len(set(steps.sum(axis=1))) == len(steps)  # the runs end apart: masked steps ran


@pytest.mark.parametrize("game", ["stag_hunt", "room"])
def test_the_fused_control_step_is_the_parts(game, monkeypatch):
    """A game's fused control step against the same training through the parts (the task
    without ``fused``, every part compiled): the same bytes, the fused step having played
    every control step and the parts none."""
    make, exp_type, core, control, episodes = {
        "stag_hunt": (stag_task, StagHuntExperiment, StagHuntBatch, StagHuntControl, 40),
        "room": (room_task, RoomExperiment, RoomBatch, RoomControl, 8),
    }[game]
    exp = exp_type()
    llp = dataclasses.replace(exp.learner.llp, episodes=40, cache="")
    exp = dataclasses.replace(exp, learner=dataclasses.replace(exp.learner, llp=llp))
    task = make(exp)
    played: dict[str, int] = {"fused": 0, "parts": 0}

    def counted(method, path):
        def call(*args):
            played[path] += 1
            return method(*args)

        return call

    monkeypatch.setattr(control, "step", counted(control.step, "fused"))
    monkeypatch.setattr(core, "advance", counted(core.advance, "parts"))
    batches = []  # the trainings' cores, for their counters

    def made(*args, **options):
        batches.append(core(*args, **options))
        return batches[-1]

    task = dataclasses.replace(task, core=made)
    fused = _trained(task, "numba", episodes)
    assert played["fused"] > 0 and played["parts"] == 0
    parts = _trained(dataclasses.replace(task, fused=None), "numba", episodes)
    assert played["parts"] == played["fused"]  # the same control steps, each path its own
    for name in ("actor", "critic", "success", "episode_steps"):
        assert same(getattr(fused, name), getattr(parts, name)), name
    assert fused.env_steps == parts.env_steps
    if game == "room":  # rooms stepped a physics step at a time (robots close) ran too
        assert batches[0].near_steps == batches[1].near_steps > 0
        assert batches[0].late_crashes == batches[1].late_crashes


@pytest.mark.parametrize("game", ["stag_hunt", "room"])
def test_the_fused_steps_warm_up_has_the_trainings_argument_types(game):
    """``compile_all`` (the bench's compile-time probe) calls the fused step's kernels with
    the argument types a training passes: a training after it compiles no new signature."""
    module, rules, make, exp_type, episodes = {
        "stag_hunt": (stag_control, stag_rules, stag_task, StagHuntExperiment, 40),
        "room": (room_control, room_rules, room_task, RoomExperiment, 8),
    }[game]
    module.compile_all()
    names = ("before_physics", "commands", "judge_far", "judge_near", "after_physics")
    kernels = [getattr(module, name) for name in names if hasattr(module, name)]
    kernels.append(rules.reset_rows)
    warmed = [len(k.signatures) for k in kernels]
    assert min(warmed) >= 1
    exp = exp_type()
    llp = dataclasses.replace(exp.learner.llp, episodes=40, cache="")
    exp = dataclasses.replace(exp, learner=dataclasses.replace(exp.learner, llp=llp))
    _trained(make(exp), "numba", episodes)
    assert [len(k.signatures) for k in kernels] == warmed


def test_the_compiled_stag_hunt_restart_is_its_reset():
    """``rules.reset_rows`` (the fused step's restart) writes what ``reset`` writes."""
    n, rng = 6, np.random.default_rng(4)
    config = StagHuntConfig()
    reset, compiled = StagHuntBatch(n, config), StagHuntBatch(n, config)
    starts = reset.sample_starts(rng, 2 * 5).reshape(2, 5, 3, 2)
    played = (  # a state, steps and commitments to undo, the same in both
        rng.standard_normal(reset.sim.state.shape),
        rng.integers(0, 50, n),
        rng.integers(0, 3, (n, 3)),
        rng.integers(-1, 50, (n, 3)),
    )
    for env in (reset, compiled):
        env.sim.state[:], env.steps[:], env.committed[:], env.arrival_step[:] = played
    rows = compiled.compiled_rows()
    assert rows is not None
    games, runs, episodes = np.array([0, 3, 4]), np.array([1, 0, 1]), np.array([4, 2, 0])
    reset.reset(games, starts[runs, episodes])
    stag_rules.reset_rows(rows.state, rows.reset_row, rows.xy_columns, rows.origin, games,
                          starts, runs, episodes, rows.steps, rows.committed,
                          rows.arrival_step)  # fmt: skip
    assert same(reset.sim.state, compiled.sim.state)
    for name in ("steps", "committed", "arrival_step"):
        assert same(getattr(reset, name), getattr(compiled, name)), name
    assert same(reset.agent_xy(), compiled.agent_xy())


def test_the_compiled_room_restart_is_its_reset():
    """``rules.reset_rows`` (the room's fused restart) writes what ``reset`` writes."""
    n, rng = 5, np.random.default_rng(5)
    config = RoomConfig()
    reset, compiled = RoomBatch(n, config), RoomBatch(n, config)
    starts = reset.sample_starts(rng, 2 * 4).reshape(2, 4, 5, 2)
    played = (  # a state and a game's bookkeeping to undo, the same in both
        rng.standard_normal(reset.sim.state.shape),
        rng.integers(0, 50, n),
        rng.random((n, 5)) < 0.5,
        rng.integers(-1, 5, (n, 5)),
        rng.random((n, 5)),
        rng.random((n, 5)),
        rng.integers(-1, 500, (n, 5)),
    )
    for env in (reset, compiled):
        (env.sim.state[:], env.steps[:], env.in_room[:], env.exit_rank[:], env.exit_time[:],
         env.command_speed[:], env.crash_step[:]) = played  # fmt: skip
    rows = compiled.compiled_rows()
    assert rows is not None
    games, runs, episodes = np.array([1, 2, 4]), np.array([1, 1, 0]), np.array([3, 0, 2])
    reset.reset(games, starts[runs, episodes])
    room_rules.reset_rows(rows.state, rows.reset_row, rows.xy_columns, rows.yaw_columns,
                          rows.ctrl_columns, rows.origin, games, starts, runs, episodes,
                          rows.steps, rows.in_room, rows.exit_rank, rows.exit_time,
                          rows.command_speed, rows.crash_step)  # fmt: skip
    assert same(reset.sim.state, compiled.sim.state)
    for name in ("steps", "in_room", "exit_rank", "exit_time", "command_speed", "crash_step"):
        assert same(getattr(reset, name), getattr(compiled, name)), name


@pytest.mark.parametrize("game", ["stag_hunt", "room"])
def test_a_diverging_fused_training_names_the_run(game):
    """A non-finite reward (w = NaN) reaches the HLPs' TD steps inside the fused step's
    kernels; the error is the one the numpy path raises, naming the run."""
    make, exp_type = {"stag_hunt": (stag_task, StagHuntExperiment),
                      "room": (room_task, RoomExperiment)}[game]  # fmt: skip
    exp = exp_type()
    llp = dataclasses.replace(exp.learner.llp, episodes=40, cache="")
    exp = dataclasses.replace(
        exp,
        learner=dataclasses.replace(exp.learner, llp=llp, games_per_run=2),
        train=dataclasses.replace(exp.train, episodes=4),
    )
    task = make(exp)
    genes = [{**dict.fromkeys(task.gamma_genes, 0.9), "w": w, "sigma": 0.5}
             for w in (0.5, float("nan"))]  # fmt: skip
    with pytest.raises(TrainingDiverged, match=r"run 1 \(genes .*non-finite TD error"):
        train_hierarchical(task, genes, np.random.SeedSequence(0).spawn(2))
