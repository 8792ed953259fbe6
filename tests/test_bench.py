"""The bench command as a smoke test (tiny duration, no timing assertions), and the naive
baseline checked against the package: same rules, same learning maths, dense instead of sparse."""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from importlib import import_module

import numpy as np
import pytest

from altruism_mj.contract import PlanarAction
from tests.conftest import ROOT, run_cli

FIELDS = (
    "limit_steps_per_s",
    "train_steps_per_s",
    "naive_steps_per_s",
    "ratio_limit",
    "ratio_naive",
    "batch",
    "paper_ga_cpu_hours",
    "paper_ga_wall_hours_64_cores",
    "targets_met",
    "batch_per_control_period",
    "ratio_batch_per_control_period",
)


def test_bench_runs_and_writes_every_field(tmp_path):
    out = tmp_path / "bench.json"
    result = run_cli(
        "bench", "--games", "hallway", "room", "--seconds", "0.1", "--workers", "1",
        "--json", str(out),
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    report = json.loads(out.read_text())
    assert {"cpu", "cores", "mujoco", "numpy", "python"} <= set(report["machine"])
    assert set(report["games"]) == {"hallway", "room"} and not report["skipped"]
    for game, row in report["games"].items():
        for key in FIELDS:
            assert key in row, (game, key)
        numbers = (*FIELDS[:5], "paper_ga_cpu_hours", "paper_ga_wall_hours_64_cores", *FIELDS[-2:])
        for key in numbers:
            assert np.isfinite(row[key]) and row[key] > 0, (game, key)
        assert row["batch"] == 4  # the quick GA's members_per_batch
        assert row["limit_method"] in ("batch", "rollout")
        assert row["missing"] == {}  # scene, naive baseline and both configs all found
        assert game in result.stdout
    assert report["games"]["room"]["substeps"] == 10  # the room's physics: 0.02 s, 0.2 s
    assert "train/limit" in result.stdout and "Batch@period" in result.stdout
    compiled = report["compile"]  # the kernels' first call, cold and warm cache
    assert compiled["cold"]["seconds"] > 0 and compiled["warm"]["seconds"] > 0
    assert "kernels' first call" in result.stdout


def test_every_builtin_game_declares_its_bench_parts():
    from training.bench import bench_game

    for name in ("hallway", "stag_hunt", "room"):
        game = bench_game(name)
        assert game.scene is not None and game.naive == f"training.bench.naive.{name}"


def test_the_planar_bench_scene_drives_through_the_robot_driver():
    """The stag hunt's limit robots: on the field, each commanded at full speed along its
    heading, facing it (the point-mass driver's velocity servos and yaw target)."""
    import mujoco

    from altruism_mj.games.stag_hunt import AGENTS, StagHuntConfig
    from altruism_mj.games.stag_hunt.bench_scene import bench_scene

    config = StagHuntConfig()
    scene = bench_scene(config)
    model = scene.model
    qpos, ctrl = np.tile(model.qpos0, (50, 1)), np.zeros((50, model.nu))
    scene.randomize(qpos, ctrl, np.random.default_rng(0))

    def column(kind, name):
        return [mujoco.mj_name2id(model, kind, f"{a}/{name}") for a in AGENTS]

    vx = ctrl[:, column(mujoco.mjtObj.mjOBJ_ACTUATOR, "vel_x")]
    vy = ctrl[:, column(mujoco.mjtObj.mjOBJ_ACTUATOR, "vel_y")]
    turn = ctrl[:, column(mujoco.mjtObj.mjOBJ_ACTUATOR, "turn")]
    yaw = qpos[:, model.jnt_qposadr[column(mujoco.mjtObj.mjOBJ_JOINT, "yaw")]]
    np.testing.assert_allclose(np.hypot(vx, vy), config.speed)
    np.testing.assert_allclose(np.arctan2(vy, vx), turn, atol=1e-12)
    np.testing.assert_allclose(turn, yaw)
    for axis in ("slide_x", "slide_y"):
        joints = column(mujoco.mjtObj.mjOBJ_JOINT, axis)
        lo, hi = model.jnt_range[joints].T
        x = qpos[:, model.jnt_qposadr[joints]]
        assert ((x >= lo - 1e-9) & (x <= hi + 1e-9)).all()  # inside the fence


COPY = "hallway_copy"


@pytest.fixture
def outside_game():
    """A renamed copy of the hallway's learning entry, registered as an outside package does
    (examples/heavy_hallway): no bench scene, no naive baseline, no configs."""
    from training import games

    games.register(replace(games.get_game("hallway"), name=COPY))
    yield COPY
    games._REGISTRY.pop(COPY, None)


def test_a_game_registered_from_outside_is_benched(outside_game):
    from training import bench

    report = bench.run_bench([outside_game], None, 0.1, 1, say=lambda s: None, compile_time=False)
    row = report["games"][outside_game]
    assert np.isfinite(row["train_steps_per_s"]) and row["train_steps_per_s"] > 0
    assert row["batch"] == 4  # the experiment's default ga.members_per_batch
    for key in ("limit_steps_per_s", "naive_steps_per_s", "ratio_limit", "ratio_naive",
                "paper_ga_cpu_hours", "paper_ga_wall_hours_64_cores"):  # fmt: skip
        assert row[key] is None, key
    assert row["targets_met"] == {
        "ratio_limit": None, "ratio_naive": None, "ratio_limit_paired": None
    }  # fmt: skip
    assert set(row["missing"]) == {"config", "limit", "naive", "paper"}
    table = bench.format_table(report)
    row_line = next(t for t in table.splitlines() if t.startswith(f"{outside_game} "))
    rest = row_line[len(outside_game) :]  # the fixed-width columns after the name
    limit, training, naive = rest[15:25].strip(), rest[26:36].strip(), rest[37:47].strip()
    assert (limit, naive) == ("-", "-") and training not in ("", "-")
    assert "no bench scene" in table and "no naive baseline" in table


def test_an_experiment_that_cannot_reach_a_worker_is_reported_not_skipped(outside_game):
    """An experiment of a local class cannot be pickled to the timing processes: the training
    column is blank and the table says why."""
    from training import bench, games
    from training.games.hallway.learning import HallwayExperiment

    @dataclass(frozen=True)
    class LocalExperiment(HallwayExperiment):
        pass

    games.register(replace(games.get_game(COPY), experiment=LocalExperiment))
    report = bench.run_bench([outside_game], None, 0.1, 1, say=lambda s: None, compile_time=False)
    row = report["games"][outside_game]
    assert row["train_steps_per_s"] is None and row["paper_ga_cpu_hours"] is None
    assert "does not pickle" in row["missing"]["training"]
    assert "does not pickle" in bench.format_table(report)


def test_a_game_a_worker_cannot_find_is_reported_not_skipped(outside_game):
    """A learning entry that does not pickle (its trainer a closure) is looked up by name in
    the worker; registered only in this process, it is not found there: reported, no crash."""
    from training import bench, games

    hallway = games.get_game("hallway")

    def train(*args, **kwargs):
        return hallway.train(*args, **kwargs)

    games.register(replace(games.get_game(COPY), train=train))
    report = bench.run_bench([outside_game], None, 0.1, 1, say=lambda s: None, compile_time=False)
    row = report["games"][outside_game]
    assert row["train_steps_per_s"] is None
    assert f"cannot find game '{COPY}'" in row["missing"]["training"]


def test_the_paired_bench_brackets_each_training_with_limit_windows(outside_game):
    """``paired`` rounds: rounds + 1 limit windows and rounds trainings on the same worker
    processes, each round's ratio its training over the mean of the windows around it, and
    the median reported; a game without a bench scene says why it has none."""
    from training import bench

    report = bench.run_bench(
        ["hallway", outside_game], None, 0.2, 1, say=lambda s: None, compile_time=False,
        paired=2,
    )  # fmt: skip
    row = report["games"]["hallway"]
    pairs = row["paired"]
    assert pairs["rounds"] == 2 and report["settings"]["paired"] == 2
    limits, trainings = pairs["limit_steps_per_s"], pairs["train_steps_per_s"]
    assert len(limits) == 3 and len(trainings) == 2
    assert all(np.isfinite(x) and x > 0 for x in (*limits, *trainings))
    expected = [t / ((limits[k] + limits[k + 1]) / 2) for k, t in enumerate(trainings)]
    assert pairs["ratios"] == pytest.approx(expected, rel=1e-12)
    assert row["ratio_limit_paired"] == pytest.approx(np.median(expected), rel=1e-12)
    assert row["targets_met"]["ratio_limit_paired"] == (row["ratio_limit_paired"] >= 0.5)
    assert pairs["episodes_per_run"] == max(1, round(row["train_episodes_per_run"] / 2))
    table = bench.format_table(report)
    assert "hallway: paired, 2 rounds: training / limit" in table
    outside = report["games"][outside_game]
    assert outside["paired"] is None and "no bench scene" in outside["missing"]["paired"]


def test_bench_refuses_bad_arguments():
    result = run_cli("bench", "--games", "hallway", "--seconds", "0")
    assert result.returncode == 2 and "--seconds" in result.stderr
    result = run_cli("bench", "--games", "hallway", "--paired", "-1")
    assert result.returncode == 2 and "--paired" in result.stderr
    result = run_cli("bench", "--games", "nosuchgame", "--seconds", "1")
    assert result.returncode == 2 and "nosuchgame" in result.stderr


# the naive baseline is honest: the same game and learning, only dense and one env at a time ---
@pytest.fixture(scope="module")
def naive():
    return import_module("training.bench.naive.hallway")


@pytest.fixture(scope="module")
def quick():
    from training.config import load_experiment
    from training.games.hallway.learning import HallwayExperiment

    return load_experiment(HallwayExperiment, ROOT / "configs" / "hallway" / "quick.toml")


def test_naive_firing_is_the_dense_spec_formula(naive, quick):
    from training.games.hallway.learning import make_grid
    from training.learners.fuzzy import dense_firing

    grid = make_grid(quick.learner)
    fuzzy = naive.DenseFuzzy(quick.learner.ranges(), quick.learner.mfs)
    x = np.random.default_rng(0).uniform(-3, 17, size=(50, 4))
    dense = np.stack([fuzzy.firing(row) for row in x])
    np.testing.assert_allclose(dense, dense_firing(grid, x), atol=1e-12)


def test_naive_game_matches_the_batched_game(naive, quick):
    from altruism_mj.games.hallway import HallwayBatch

    rng = np.random.default_rng(1)
    starts = np.array([[9.0, 10.5]])
    batch, single = HallwayBatch(1, quick.game), naive.Hallway(quick.game)
    batch.w[:] = 0.3
    batch.reset(np.array([0]), starts)
    single.reset(starts[0])
    for _ in range(quick.game.max_steps):
        force = rng.uniform(0.5, 3.0, size=(1, 2))
        step = batch.step(force)
        rewards, terminated, truncated = single.step(list(force[0]), 0.3)
        np.testing.assert_allclose(rewards, step.reward[0], rtol=1e-12, atol=1e-12)
        assert terminated == step.terminated[0] and truncated == step.truncated[0]
        for own, packaged in zip(single.observe(), batch.observations()[0], strict=True):
            np.testing.assert_allclose(own, packaged, atol=1e-12)
        if terminated or truncated:
            break
    assert terminated  # the pair reached the line: the terminal rewards were compared too


def test_naive_learning_step_matches_the_sparse_facl(naive, quick):
    from training.games.hallway.learning import make_grid
    from training.learners.facl import FACL

    grid, lrn = make_grid(quick.learner), quick.learner
    sparse = FACL(grid, 1, gamma=0.9, sigma=0.5, alpha=lrn.alpha, beta=lrn.beta,
                  output_limits=(-3.0, 3.0))  # fmt: skip
    dense = naive.DenseFACL(grid.n_rules, 0.9, 0.5, lrn.alpha, lrn.beta, 3.0, None)
    fuzzy = naive.DenseFuzzy(lrn.ranges(), lrn.mfs)
    rng = np.random.default_rng(2)
    for _ in range(50):
        s, s_next = rng.uniform(0, 8, size=(2, 4))
        reward, noise = rng.normal(), rng.normal()
        index, strength = grid.fire(s[None])
        flat = sparse.flat_index(index)
        u = sparse.actor_output(flat, strength)
        taken = sparse.explore(u, np.array([noise]))
        index_next, strength_next = grid.fire(s_next[None])
        value_next = sparse.value(sparse.flat_index(index_next), strength_next)
        sparse.update(flat, strength, np.array([reward]), value_next, taken - u)
        phi, phi_next = fuzzy.firing(s), fuzzy.firing(s_next)
        u_dense = float(np.clip(phi @ dense.w, -3, 3))
        np.testing.assert_allclose(u_dense, u[0], atol=1e-12)
        dense.learn(phi, u_dense, float(taken[0]), reward, phi_next, terminal=False)
    np.testing.assert_allclose(dense.w, sparse.actor[0], atol=1e-10)
    np.testing.assert_allclose(dense.z, sparse.critic[0], atol=1e-10)


# the stag hunt's naive baseline: the same game -----------------------------------------------
def test_naive_stag_hunt_game_matches_the_batched_game():
    from altruism_mj.games.stag_hunt import StagHuntBatch, StagHuntConfig

    naive = import_module("training.bench.naive.stag_hunt")
    config = StagHuntConfig()
    starts = np.array([[[40.0, 12.0], [44.0, 8.0], [25.0, 40.0]]])
    goals = config.goals()
    batch, single = StagHuntBatch(1, config), naive.StagHunt(config)
    batch.w[:] = 0.25
    batch.reset(np.array([0]), starts)
    single.reset(starts[0])
    target = goals[[0, 0, 1]]  # two head for the stag, one for the berries
    for _ in range(config.max_steps):
        xy = batch.agent_xy()[0]
        heading = np.arctan2(*(target - xy).T[::-1])
        step = batch.step(heading[None])
        terminated, truncated = single.step(list(heading))
        np.testing.assert_allclose(np.stack(single.xy()), batch.agent_xy()[0], atol=1e-9)
        assert single.committed == list(batch.committed[0])
        assert (terminated, truncated) == (step.terminated[0], step.truncated[0])
        if terminated or truncated:
            break
    assert terminated and single.committed == [1, 1, 2]
    np.testing.assert_allclose(single.terminal_rewards(0.25), step.reward[0], atol=1e-12)


# the room's naive baseline: the same game, and the same shared-HLP learning ------------------
@pytest.fixture(scope="module")
def naive_room():
    return import_module("training.bench.naive.room")


def _to_door(xy):
    """Heading to the door's centre (5, 10), straight north in the last metre."""
    target_y = np.maximum(10.0, xy[..., 1] + 1.0)
    return np.arctan2(target_y - xy[..., 1], 5.0 - xy[..., 0])


@pytest.mark.parametrize("rule", ["all_go", "polite"])
def test_naive_room_game_matches_the_batched_game(naive_room, rule):
    from altruism_mj.games.room import RoomBatch, RoomConfig
    from altruism_mj.games.room.testset import room_tests

    config = RoomConfig()
    starts = room_tests()[:1]
    batch, single = RoomBatch(1, config), naive_room.Room(config)
    batch.w[:] = 0.3
    batch.reset(np.array([0]), starts)
    single.reset(starts[0])
    for _ in range(config.max_steps):
        xy = batch.agent_xy()
        assert single.in_room == list(batch.in_room[0])
        inside = batch.in_room[0]
        np.testing.assert_allclose(np.array(single.xy())[inside], xy[0, inside], atol=1e-9)
        # parked robots are out of the game; the package parks them at the end of a control
        # period when no two robots can touch, the naive one after the physics step of the exit
        np.testing.assert_allclose(np.array(single.xy())[~inside], xy[0, ~inside], atol=1e-4)
        for i in np.flatnonzero(inside):  # what the robots in the room decide on
            own = single.observe(i, single.xy())
            np.testing.assert_allclose(own, batch.observations()[0, i], atol=1e-9)
        heading = _to_door(xy)
        if rule == "all_go":
            go = np.ones((1, 5), dtype=bool)
        else:  # go only if no robot in the room ahead (larger y) is within 1 m
            delta = xy[:, None] - xy[:, :, None]
            near = (delta[..., 1] > 0) & (np.hypot(delta[..., 0], delta[..., 1]) < 1.0)
            go = ~(near & batch.in_room[:, None, :]).any(axis=2)
        step = batch.step(PlanarAction(heading, go))
        rewards, terminated, truncated = single.step(list(heading[0]), list(go[0]), 0.3)
        np.testing.assert_allclose(rewards, step.reward[0], rtol=1e-12, atol=1e-12)
        assert (terminated, truncated) == (step.terminated[0], step.truncated[0])
        assert single.crash_step == list(batch.crash_step[0])
        assert single.exit_rank == list(batch.exit_rank[0])
        if terminated or truncated:
            break
    assert terminated  # everyone left the room: terminal rewards were compared too
    crashed = sum(c >= 0 for c in single.crash_step)
    assert crashed == (2 if rule == "all_go" else 0)  # crashes and exits were both compared
    assert sorted(r for r in single.exit_rank if r >= 0) == list(range(5 - crashed))


def test_naive_room_hlp_update_matches_the_slot_facl(naive_room):
    """Three robots closing decisions at one instant into the shared HLP: the dense updates,
    all computed from the same weights, equal SlotFACL's summed sparse ones."""
    from training.games.room.learning import RoomExperiment, make_grid
    from training.learners.hierarchical import SlotFACL

    exp = RoomExperiment()
    grid, lrn = make_grid(exp), exp.learner
    sparse = SlotFACL(grid, 1, gamma=np.array([0.9]), sigma=np.array([0.5]), alpha=lrn.alpha,
                      beta=lrn.beta, output_limits=(-1.0, 1.0))  # fmt: skip
    dense = naive_room.SharedHLP(grid.n_rules, 0.9, 0.5, lrn.alpha, lrn.beta, 1.0, None)
    r = lrn.distance_range
    fuzzy = naive_room.DenseFuzzy([(-r, r)] * 4 + [(0.0, lrn.door_range)], lrn.mfs)
    rng = np.random.default_rng(3)
    learner = np.zeros(3, dtype=np.int64)
    for _ in range(20):
        s = np.column_stack([rng.uniform(-6, 6, size=(3, 4)), rng.uniform(0, 12, size=3)])
        s_next = s + rng.normal(0, 1, size=s.shape)
        reward, exploration = rng.normal(size=3), rng.normal(size=3)
        flat, strength = sparse.fire(s, learner)
        flat_next, strength_next = sparse.fire(s_next, learner)
        value_next = sparse.value(flat_next, strength_next)
        sparse.update(flat, strength, reward, value_next, exploration, learner)
        phis, phis_next = [fuzzy.firing(x) for x in s], [fuzzy.firing(x) for x in s_next]
        for i in range(3):
            dense.open[i], dense.collected[i] = (phis[i], exploration[i]), reward[i]
        dense._learn([(i, phis_next[i] @ dense.z) for i in range(3)])
    np.testing.assert_allclose(dense.w, sparse.actor[0], atol=1e-10)
    np.testing.assert_allclose(dense.z, sparse.critic[0], atol=1e-10)


def test_calibration_times_a_warm_training_not_a_kernels_first_call(monkeypatch):
    """The first training long enough to restart games calls kernels the warm-up did not, so
    its time can be mostly compilation: calibrating on it sized the timed trainings to a few
    dozen early (long) episodes. The deciding sample is played again and that timing used."""
    from training.bench import workers

    played: list[int] = []

    def sample(learning, exp, batch, episodes, seed):
        played.append(episodes)
        first = played.count(episodes) == 1 and episodes == 16
        seconds = 1.5 if first else 0.01 * episodes  # a 1.4 s compile in the first of 16
        return workers.TrainSample(100 * episodes, seconds, episodes * batch, 10.0)

    monkeypatch.setattr(workers, "train_sample", sample)
    # 16 episodes took 1.5 s cold and 0.16 s warm: go on to 256 (2.56 s, twice); 1000 fill 10 s
    assert workers.calibrate(None, None, batch=4, seconds=10.0) == 1000
    assert played == [1, 4, 16, 16, 64, 256, 256]
