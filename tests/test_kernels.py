"""The compiled kernels against their numpy references, bit for bit, on random inputs.

Each kernel (training.learners.kernels, the games' ``rules`` modules) replaces numpy calls
that stay in the code as the reference (``kernels="numpy"``); here both run on the same random
inputs and must give the same bytes (``tobytes`` also tells 0.0 from -0.0).
"""

from __future__ import annotations

import dataclasses
import pathlib

import numpy as np
import pytest

from altruism_mj.games import room
from altruism_mj.games.hallway import HallwayBatch, HallwayConfig
from altruism_mj.games.room import rules as room_rules
from altruism_mj.games.stag_hunt import StagHuntBatch, StagHuntConfig
from altruism_mj.kernels import cache_dir, check_backend, entry_point, sources_key
from training.learners import kernels
from training.learners.facl import FACL
from training.learners.fuzzy import FuzzyGrid
from training.learners.hierarchical import LowLevelPolicies, SlotFACL

GRIDS = [
    ([(0.0, 1.0)], 3),
    ([(0.0, 15.0), (-1.0, 8.0)], 9),
    ([(0.0, 15.0), (-1.0, 8.0), (-5.0, 5.0), (-1.0, 8.0)], 7),
    ([(-1.0, 1.0)] * 5, [6, 2, 3, 6, 4]),
    ([(-2.0, 3.0)] * 6, 4),
]


def same(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal shape, dtype and bytes."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def inputs(grid: FuzzyGrid, rng: np.random.Generator, rows: int) -> np.ndarray:
    """Random inputs, a fifth of them outside the grid's range, some exactly on a centre."""
    span = grid.hi - grid.lo
    x = rng.uniform(grid.lo - 0.2 * span, grid.hi + 0.2 * span, (rows, grid.n_inputs))
    on_centre = rng.random(x.shape) < 0.1
    centres = grid.lo + span * rng.integers(0, grid.counts, x.shape) / (grid.counts - 1)
    return np.where(on_centre, centres, x)


def test_the_cache_lives_outside_the_repository():
    import numba

    assert check_backend("numba") == "numba"
    with pytest.raises(ValueError, match="kernels must be one of"):
        check_backend("cuda")
    folder = cache_dir()
    assert numba.config.CACHE_DIR
    assert "altruism_mj" not in str(folder) and "training" not in folder.parts
    assert folder.name == sources_key() and str(folder) == numba.config.CACHE_DIR


def test_the_cache_folder_follows_every_kernel_modules_source(tmp_path):
    """A kernel that calls another module's kernel keeps numba's machine code of the callee
    (numba checks the caller's file only), so the folder is named by every kernel module's
    text: an edit to one of them names a new folder, an edit elsewhere does not."""
    for name in ("altruism_mj/planar_commands.py", "training/learners/kernels.py"):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(pathlib.Path(name).read_text())
    (tmp_path / "training/plain.py").write_text("x = 1\n")
    key = sources_key.__wrapped__(tmp_path)
    (tmp_path / "training/plain.py").write_text("x = 2\n")
    assert sources_key.__wrapped__(tmp_path) == key
    with (tmp_path / "altruism_mj/planar_commands.py").open("a") as source:
        source.write("# an edit\n")
    assert sources_key.__wrapped__(tmp_path) != key
    assert len(key) == 12 and sources_key() != key  # the real tree holds more kernel modules


def test_an_entry_point_is_the_kernel_for_its_argument_types():
    """The machine code called without numba's dispatch: the same result and writes as the
    kernel's own call, and the signature the kernel's call would use (no second one)."""
    grid = FuzzyGrid([(0.0, 1.0)] * 3, 4)
    x = np.random.default_rng(0).random((5, 3))
    out = [(np.empty((5, grid.n_fired), dtype=np.int64), np.empty((5, grid.n_fired)))
           for _ in range(2)]  # fmt: skip
    args = (x, *grid.kernel_args, np.arange(5), grid.n_rules)
    kernels.fire(*args, *out[0])
    signatures = list(kernels.fire.signatures)
    direct = entry_point(kernels.fire, *args, *out[1])
    direct(*args, *out[1])
    assert kernels.fire.signatures == signatures
    assert same(out[0][0], out[1][0]) and same(out[0][1], out[1][1])


@pytest.mark.parametrize("n", [1, 3, 7, 8, 9, 16, 31, 64, 127, 128, 256, 512, 1024, 2048])
def test_weighted_sums_are_numpys(n):
    """The products summed where they are formed, without an array of them, and numpy's
    halving of a long sum block by block: ``np.add.reduce`` of the products, bit for bit."""
    rng = np.random.default_rng(n)
    table = rng.standard_normal(5000) * np.exp(rng.standard_normal(5000) * 6)
    flat = rng.integers(0, 5000, (3, n))
    strength = rng.random((3, n))
    out = np.empty(3)
    kernels.read(table, flat, strength, 0.0, 0.0, False, out)
    assert same(out, np.add.reduce(table[flat] * strength, axis=1))


@pytest.mark.parametrize("n", [129, 250, 1000, 2047, 4096])
def test_a_long_sum_of_other_than_a_power_of_two_is_refused(n):
    """Past 128 rules only a grid's 2^n corners are summed (numpy halves those evenly); any
    other width is a one-line error rather than a sum in another order."""
    flat, strength = np.zeros((1, n), dtype=np.int64), np.ones((1, n))
    with pytest.raises(ValueError, match="power of two"):
        kernels.read(np.ones(1), flat, strength, 0.0, 0.0, False, np.empty(1))


def test_a_grid_firing_more_than_the_kernels_add_is_refused():
    grid = FuzzyGrid([(0.0, 1.0)] * 12, 2)  # 4096 fired rules
    with pytest.raises(ValueError, match=r"at most 2048 fired rules.*use kernels=.numpy."):
        FACL(grid, 1, gamma=0.9, sigma=0.1, alpha=0.1, beta=0.1, output_limits=(-1, 1),
             kernels="numba")  # fmt: skip
    FACL(grid, 1, gamma=0.9, sigma=0.1, alpha=0.1, beta=0.1, output_limits=(-1, 1))


@pytest.mark.parametrize(("ranges", "mfs"), GRIDS)
def test_fire_is_the_numpy_firing(ranges, mfs):
    grid = FuzzyGrid(ranges, mfs)
    rng = np.random.default_rng(grid.n_inputs)
    x = inputs(grid, rng, 500)
    rows = rng.integers(0, 9, 500)
    index = np.empty((500, grid.n_fired), dtype=np.int64)
    strength = np.empty((500, grid.n_fired))
    kernels.fire(x, *grid.kernel_args, rows, grid.n_rules, index, strength)
    ref_index, ref_strength = grid.fire(x, grid.corner_offsets(rows[:, None] * grid.n_rules))
    assert same(index, ref_index) and same(strength, ref_strength)


def test_fire_refuses_rows_narrower_than_the_corners():
    grid = FuzzyGrid([(0.0, 1.0), (0.0, 1.0)], 3)
    x, rows = np.full((1, 2), 0.5), np.zeros(1, dtype=np.int64)
    index, strength = np.empty((1, 3), dtype=np.int64), np.empty((1, 3))
    with pytest.raises(ValueError, match="2\\^n corners"):
        kernels.fire(x, *grid.kernel_args, rows, 0, index, strength)


def test_a_nan_input_fires_rule_zero_with_nan_strengths():
    grid = FuzzyGrid([(0.0, 1.0), (0.0, 1.0)], 3)
    index = np.empty((1, 4), dtype=np.int64)
    strength = np.empty((1, 4))
    x = np.array([[np.nan, 0.5]])
    kernels.fire(x, *grid.kernel_args, np.zeros(1, dtype=np.int64), 0, index, strength)
    assert (index >= 0).all() and (index < grid.n_rules).all() and np.isnan(strength).all()


def _pair(kind: type, grid: FuzzyGrid, n: int, rng: np.random.Generator, **kw) -> list:
    """Two learners of ``kind`` (FACL or SlotFACL) with the same random tables and genes, one
    per backend."""
    gamma, sigma = rng.random(n), rng.random(n)
    pair = []
    for backend in ("numba", "numpy"):
        f = kind(grid, n, gamma=gamma, sigma=sigma, alpha=0.1, beta=0.05, kernels=backend, **kw)
        facl = f if isinstance(f, FACL) else f.core
        facl._tables[:] = np.random.default_rng(1).normal(0, 2, facl._tables.shape)
        pair.append(f)
    return pair


@pytest.mark.parametrize("clip_exploration", [True, False])
@pytest.mark.parametrize(("ranges", "mfs"), GRIDS[1:4])
def test_facl_control_step_is_the_numpy_one(ranges, mfs, clip_exploration):
    """fire_value, act_explore and learn, chained over many steps, masks and all."""
    grid = FuzzyGrid(ranges, mfs)
    rng = np.random.default_rng(3)
    n = 12
    compiled, reference = _pair(
        FACL, grid, n, rng, output_limits=(-3.0, 3.0), clip_exploration=clip_exploration
    )
    x = inputs(grid, rng, n)
    for step in range(60):
        noise = rng.standard_normal(n) * 3
        reward = rng.standard_normal(n)
        learning = None if step % 3 else rng.random(n) < 0.5
        x_next = inputs(grid, rng, n)
        results = []
        for f in (compiled, reference):
            flat, strength, _ = f.fire_value(x)
            taken, value, explored, weights = f.act_explore(flat, strength, noise)
            _, _, value_next = f.fire_value(x_next)
            delta = f.learn(flat, strength, value, weights, reward, value_next, explored, learning)
            results.append((flat, strength, taken, value, explored, value_next, delta))
        for a, b in zip(*results, strict=True):
            assert same(a, b)
        x = x_next
    assert same(compiled._tables, reference._tables)


def test_facl_with_a_replaced_table_takes_the_numpy_path():
    grid = FuzzyGrid([(0.0, 1.0)] * 2, 3)
    f = FACL(
        grid, 2, gamma=0.9, sigma=0.1, alpha=0.1, beta=0.1, output_limits=(-1, 1), kernels="numba"
    )
    f.actor = np.ones((2, grid.n_rules))
    flat, strength, _ = f.fire_value(np.full((2, 2), 0.3))
    taken, *_ = f.act_explore(flat, strength, np.zeros(2))
    assert np.allclose(taken, 1.0)  # the replaced actor's output (the kernel reads the old)


@pytest.mark.parametrize("clip", [True, False])
@pytest.mark.parametrize(("ranges", "mfs"), [GRIDS[1], GRIDS[3], GRIDS[4]])
def test_slot_facl_is_the_numpy_one_with_shared_learners(ranges, mfs, clip):
    """Many slots per learner: the summed updates (np.add.at) must add in the same order."""
    grid = FuzzyGrid(ranges, mfs)
    rng = np.random.default_rng(4)
    slots, learners = 40, 3
    compiled, reference = _pair(
        SlotFACL, grid, learners, rng, output_limits=(-1.0, 1.0), clip_exploration=clip
    )
    for _ in range(30):
        learner = rng.integers(0, learners, slots)
        x, x_next = inputs(grid, rng, slots), inputs(grid, rng, slots)
        noise, reward = rng.standard_normal(slots), rng.standard_normal(slots)
        results = []
        for f in (compiled, reference):
            flat, strength = f.fire(x, learner)
            u = f.output(flat, strength)
            taken, explored = f.explore_both(u, learner, noise)
            flat_next, strength_next = f.fire(x_next, learner)
            value_next = f.value(flat_next, strength_next)
            delta = f.update(flat, strength, reward, value_next, explored, learner)
            results.append((flat, strength, u, taken, explored, value_next, delta))
        for a, b in zip(*results, strict=True):
            assert same(a, b)
    assert same(compiled.core._tables, reference.core._tables)


def test_llp_heading_is_the_numpy_one():
    grid = FuzzyGrid([(-5.0, 5.0), (-4.0, 4.0)], 9)
    rng = np.random.default_rng(5)
    llps = LowLevelPolicies(
        grid, rng.normal(0, 2, (4, grid.n_rules)), rng.uniform(-3, 3, 4), ("a", "b", "c", "d")
    )
    which = rng.integers(0, 4, (16, 3))
    xy = rng.uniform(-6, 6, (16, 3, 2))
    compiled = dataclasses.replace(llps, kernels="numba").heading(which, xy)
    assert same(compiled, llps.heading(which, xy))


def _hallway_pair(n: int) -> tuple[HallwayBatch, HallwayBatch]:
    cfg = HallwayConfig(max_episode_seconds=3.0)
    pair = (HallwayBatch(n, cfg), HallwayBatch(n, cfg))
    pair[0].kernels, pair[1].kernels = "numba", "numpy"
    return pair


@pytest.mark.parametrize("n", [1, 4, 33])
def test_hallway_rules_are_the_numpy_ones(n):
    """Random forces from starts near the line: crossings together and alone, time limits,
    resets and steps of only some environments."""
    rng = np.random.default_rng(n)
    envs = _hallway_pair(n)
    w = rng.random(n)
    starts = rng.uniform(11.0, 14.9, (n, 2))
    for env in envs:
        env.w = w.copy()
        env.reset(np.arange(n), starts)
    fields = ("reward", "terminated", "truncated", "success", "individual")
    crossed = 0
    for step in range(120):
        force = rng.uniform(-3.0, 3.0, (n, 2))
        ids = None if step % 4 else np.flatnonzero(rng.random(n) < 0.6)
        out = [env.step(force, ids) for env in envs]
        for name in fields:
            assert same(getattr(out[0], name), getattr(out[1], name)), name
        for name in out[1].terms:
            assert same(out[0].terms[name], out[1].terms[name]), name
        for name in out[1].individual_terms:
            assert same(out[0].individual_terms[name], out[1].individual_terms[name]), name
        assert same(envs[0].steps, envs[1].steps)
        done = np.flatnonzero(out[1].terminated | out[1].truncated)
        crossed += int(out[1].terminated.sum())
        again = rng.uniform(11.0, 14.9, (len(done), 2))
        for env in envs:
            env.reset(done, again)
    assert crossed > 0  # the crossing branch was exercised


class _ScriptedStagHunt(StagHuntBatch):
    """A stag hunt whose positions before and after a step are given, not simulated: the rules
    then see chosen segments (near the goals, across both, standing still)."""

    segments: list[np.ndarray]

    def agent_xy(self, ids: np.ndarray | None = None) -> np.ndarray:
        return self.segments.pop(0)

    def move(self, heading: np.ndarray, moving: np.ndarray, ids: np.ndarray | None = None) -> None:
        pass


def _compare_steps(a, b) -> None:
    """Every array of two GameSteps, bytes and all (extra fields included)."""
    for name in ("reward", "terminated", "truncated", "success", "individual"):
        assert same(getattr(a, name), getattr(b, name)), name
    for got, want in ((a.terms, b.terms), (a.individual_terms, b.individual_terms)):
        assert list(got) == list(want)
        for name in want:
            assert same(got[name], want[name]), name


@pytest.mark.parametrize("n", [1, 4, 33])
def test_stag_hunt_rules_are_the_numpy_ones(n):
    """Random segments, many ending within reach of a goal (some of both), random earlier
    commitments, time limits and steps of only some games."""
    rng = np.random.default_rng(n)
    cfg = StagHuntConfig(max_episode_seconds=3.0)
    envs = [_ScriptedStagHunt(n, cfg) for _ in range(2)]
    envs[0].kernels, envs[1].kernels = "numba", "numpy"
    goals = cfg.goals()
    w = rng.random(n)
    committed, ended = 0, np.zeros(3, dtype=np.int64)
    for step in range(80):
        x0 = rng.uniform(0.0, cfg.field_size, (n, 3, 2))
        near = rng.random((n, 3)) < 0.5
        x0[near] = goals[rng.integers(0, 2, near.sum())] + rng.uniform(-2.5, 2.5, (near.sum(), 2))
        x1 = x0 + rng.uniform(-2.0, 2.0, (n, 3, 2)) * (rng.random((n, 3, 1)) < 0.9)
        if step % 7 == 0:  # one segment through both discs
            x0[0, 0], x1[0, 0] = goals[0], goals[1]
        state = (rng.integers(0, 3, (n, 3)) * (rng.random((n, 3)) < 0.4), rng.integers(0, 8, n))
        ids = None if step % 3 else np.flatnonzero(rng.random(n) < 0.6)
        heading = rng.uniform(-np.pi, np.pi, (n, 3))
        out = []
        for env in envs:
            env.w, env.committed, env.steps = w, state[0].copy(), state[1].copy()
            env.arrival_step = np.full((n, 3), -1)
            env.segments = [x0.copy(), x1.copy()]
            out.append(env.step(heading, ids))
        _compare_steps(*out)
        assert same(out[0].arrived, out[1].arrived)
        for name in ("committed", "arrival_step", "steps"):
            assert same(getattr(envs[0], name), getattr(envs[1], name)), name
        committed += int(out[1].arrived.sum())
        ended += [int(getattr(out[1], k).sum()) for k in ("terminated", "truncated", "success")]
    assert committed > 0 and (ended > 0).all()  # every branch was exercised


def _room_pair(n: int, **config) -> list[room.RoomBatch]:
    cfg = room.RoomConfig(**config)
    pair = [room.RoomBatch(n, cfg), room.RoomBatch(n, cfg)]
    pair[0].kernels, pair[1].kernels = "numba", "numpy"
    return pair


@pytest.mark.parametrize(
    ("n", "config"),
    [
        (1, {}),
        (4, {}),
        (13, {"max_episode_seconds": 6.0}),
        (2, {"robot": "diff_drive"}),
        (6, {"exact": True}),  # every room near: each period judged physics step by step
    ],
)
def test_room_rules_are_the_numpy_ones(n, config):
    """Both backends play the same random games from crowded starts near the door: the touch
    bound, crashes and exits after single and whole-period physics steps, exit ranks, rewards,
    time limits, resets, steps of only some rooms and the observations, compared every step."""
    if config.get("robot") == "diff_drive":
        config = {**config, "timestep": 0.002, "max_episode_seconds": 2.0}
    config = dict(config)  # the parameter's own dict stays as it is
    exact = config.pop("exact", False)
    rng = np.random.default_rng(n)
    envs = _room_pair(n, **config)
    for env in envs:
        env.exact = exact
    w = rng.random(n)

    def starts(k: int) -> np.ndarray:
        return room.spread_starts(rng, k, np.array([3.0, 7.5]), np.array([7.0, 9.7]), 0.32)

    first = starts(n)
    for env in envs:
        env.w = w.copy()
        env.reset(np.arange(n), first)
    state = ("steps", "in_room", "exit_rank", "exit_time", "crash_step", "command_speed")
    seen = np.zeros(3, dtype=np.int64)
    for step in range(40 if "robot" in config else 60):
        xy = envs[1].agent_xy()
        heading = room.door_heading(xy) + rng.normal(0.0, 0.6, xy.shape[:2])
        go = rng.random(xy.shape[:2]) < 0.8
        ids = None if step % 3 else np.flatnonzero(rng.random(n) < 0.6)
        out = [env.step(room.PlanarAction(heading, go), ids) for env in envs]
        _compare_steps(*out)
        for name in ("exited", "crashed", "deciding"):
            assert same(getattr(out[0], name), getattr(out[1], name)), name
        for name in state:
            assert same(getattr(envs[0], name), getattr(envs[1], name)), name
        assert same(envs[0].sim.state, envs[1].sim.state)
        assert same(envs[0].observations(), envs[1].observations())
        assert envs[0].near_steps == envs[1].near_steps
        assert envs[0].late_crashes == envs[1].late_crashes
        seen += [int(out[1].crashed.sum()), int(out[1].exited.sum()), int(out[1].truncated.sum())]
        done = np.flatnonzero(out[1].terminated | out[1].truncated)
        again = starts(len(done))
        for env in envs:
            env.reset(done, again)
    assert seen[0] and (seen[1] or "robot" in config)  # crashes and exits were judged
    assert seen[2] or n < 13  # and time limits


def test_room_observations_and_exit_ranks_are_the_numpy_ones():
    """Ties: robots on a grid (equal distances, sorted stably) and equal exit times (ranked by
    index), with robots out of the game."""
    rng = np.random.default_rng(7)
    xy = rng.integers(0, 4, (200, room.N_ROBOTS, 2)) * 1.5 + rng.uniform(-0.5, 0.5, (200, 1, 2))
    in_room = rng.random((200, room.N_ROBOTS)) < 0.7
    out = np.empty((200, room.N_ROBOTS, 5))
    room_rules.signed_distances(xy, in_room, 10.0, out)
    assert same(out, room.signed_distances(xy, in_room, 10.0))
    before = np.where(rng.random((200, 5)) < 0.3, rng.integers(0, 3, (200, 5)), -1)
    marked = np.where((before < 0) & (rng.random((200, 5)) < 0.5), room.N_ROBOTS, before)
    times = rng.integers(0, 3, (200, 5)) * 0.25
    want, want_new = room.rank_exits(marked, before, times)
    got, got_new = marked.copy(), np.empty((200, 5), dtype=bool)
    room_rules.rank_exits(got, times, got_new)
    assert same(got, want) and same(got_new, want_new)
