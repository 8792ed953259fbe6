"""``altruism-mj bench``: training throughput against the physics limit and a naive baseline.

For every game with a bench adapter, in one run on one machine (issue 9), in physics steps per
second:

- **physics limit**: raw MuJoCo stepping of the game's scene, with its timestep and contact
  settings, every simulation holding a constant control drawn from the actuators' range from a
  random training start: the faster of ``mujoco.batch.Batch`` and ``mujoco.rollout`` on all
  cores (``--workers`` threads), many steps per call;
- **training**: the game's batched trainer, learning included, at the batch size its GA uses
  (``ga.members_per_batch`` of the quick config, or ``--batch``), on ``--workers`` processes at
  once (each one batch, one MuJoCo thread, as the GA's process executor runs them); the sum;
- **naive**: the straightforward first implementation in ``benchmarks/naive_<game>.py`` (one
  environment at a time, dense over all K^n rules), on ``--workers`` processes at once; the sum;
- the ratios training / limit and training / naive, against the issue's targets (0.5 and 20);
- a **paper-scale projection**: the trainer measured again at the paper config's physics and
  batch, and the CPU-hours of the paper-scale GA (SPEC 2) at that throughput, with its wall time
  on 64 cores.

Every number comes from the same run, so ratios are like for like even on a shared machine; the
load average before and after is recorded with the machine. A game without an adapter is
reported as skipped. Configs are read from ``configs/<game>/quick.toml`` and ``paper.toml``
under the current directory unless ``--config GAME=PATH`` / ``--paper-config GAME=PATH`` say
otherwise.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import multiprocessing
import os
import platform
import queue
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from altruism_mj.errors import ConfigError

TARGET_RATIO_LIMIT = 0.5
TARGET_RATIO_NAIVE = 20.0
PROJECTION_CORES = 64


@dataclass(frozen=True)
class TrainSample:
    """One timed training: physics steps of the whole batch, its wall time, and episodes."""

    physics_steps: int
    seconds: float
    episodes: int  # summed over the batch
    episode_seconds: float  # mean simulated length of the episodes it played, s


@dataclass(frozen=True)
class BenchAdapter:
    """What the bench needs to know about one game.

    Loading, the GA batch and the timed training come from the game's registry entry
    (:mod:`training.games`); a game adds its ``scene``: ``scene(exp)`` gives
    ``(model, substeps, randomize)`` where ``randomize(qpos (n, nq), ctrl (n, nu), rng)``
    writes training-like starts and constant controls in place. ``naive`` names the baseline
    module in ``benchmarks/`` (``train_naive(exp, seconds, seed)`` returning physics_steps and
    seconds).
    """

    name: str
    scene: Callable[[Any], tuple[Any, int, Callable]]
    naive: str | None
    frozen_llps: bool = False  # hierarchical: the cached LLPs are prepared before timing

    def load(self, path: str | Path) -> Any:
        """The game's experiment read from ``path`` (the registry knows its class)."""
        from training.config import load_experiment
        from training.games import get_game

        return load_experiment(get_game(self.name).experiment, path)

    def batch(self, exp: Any) -> int:
        """The batch the GA trains in: ``ga.members_per_batch`` runs."""
        return exp.ga.members_per_batch

    def train(self, exp: Any, batch: int, episodes: int, seed: int) -> TrainSample:
        """``batch`` runs of the real trainer at the config's genes, one MuJoCo thread."""
        from importlib import import_module

        from training.games import get_game

        learning = get_game(self.name)
        exp = replace(exp, train=replace(exp.train, episodes=episodes, threads=1))
        if self.frozen_llps:  # trained once per layout and cached, as the GA reuses them
            import_module(f"training.games.{self.name}.learning").low_level_policies(exp)
        genes = [{g: float(getattr(exp.hyper, g)) for g in learning.genes}] * batch
        trained = learning.train(exp, genes, np.random.SeedSequence(seed).spawn(batch))
        played = int(trained.episode_steps.astype(bool).sum())
        control_steps = int(trained.episode_steps.sum())
        return TrainSample(
            physics_steps=int(trained.env_steps),
            seconds=float(trained.wall_seconds),
            episodes=played,
            episode_seconds=control_steps * exp.game.control_period / max(played, 1),
        )

    def paper_steps(self, exp: Any, episode_seconds: float) -> dict[str, Any]:
        """Physics steps of the paper-scale GA and the tasks an iteration runs in parallel."""
        return _ga_steps(exp, episode_seconds)


# hallway --------------------------------------------------------------------------------------


def _hallway_scene(exp):
    from altruism_mj.games.hallway import AGENTS, build_model

    model = build_model(exp.game)
    import mujoco

    def address(kind, name):
        return mujoco.mj_name2id(model, kind, name)

    joints = [address(mujoco.mjtObj.mjOBJ_JOINT, f"{a}/slide_x") for a in AGENTS]
    x_address = model.jnt_qposadr[joints]
    lo, hi = exp.game.start_range
    ctrl_lo, ctrl_hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]

    def randomize(qpos: np.ndarray, ctrl: np.ndarray, rng: np.random.Generator) -> None:
        qpos[:, x_address] = rng.uniform(lo, hi, size=(len(qpos), len(x_address)))
        ctrl[:] = rng.uniform(ctrl_lo, ctrl_hi, size=ctrl.shape)

    return model, exp.game.substeps, randomize


# the planar games ------------------------------------------------------------------------------


@dataclass(frozen=True)
class _PlanarDrive:
    """Joints and actuators of planar slide robots, to place them and drive them."""

    joints: np.ndarray  # (3, agents) joint ids: slide_x, slide_y, yaw
    x: np.ndarray  # qpos addresses
    y: np.ndarray
    yaw: np.ndarray
    motors: np.ndarray  # (3, agents) actuator ids: vel_x, vel_y, turn

    @classmethod
    def of(cls, model: Any, agents: Any, game: str, robot: str) -> _PlanarDrive:
        import mujoco

        def ids(kind, names):
            return np.array(
                [[mujoco.mj_name2id(model, kind, f"{a}/{n}") for a in agents] for n in names]
            )

        joints = ids(mujoco.mjtObj.mjOBJ_JOINT, ("slide_x", "slide_y", "yaw"))
        motors = ids(mujoco.mjtObj.mjOBJ_ACTUATOR, ("vel_x", "vel_y", "turn"))
        if min(joints.min(), motors.min()) < 0:
            raise ConfigError(
                f"bench {game}: the physics limit needs a planar slide robot (slide_x, slide_y, "
                f"yaw; vel_x, vel_y, turn), not '{robot}'"
            )
        return cls(joints, *model.jnt_qposadr[joints], motors)

    def drive(self, qpos: np.ndarray, ctrl: np.ndarray, heading: np.ndarray, speed: float) -> None:
        """Face each robot along ``heading`` (n, agents) and drive it that way at ``speed``."""
        vx, vy, turn = self.motors
        qpos[:, self.yaw] = heading
        ctrl[:, vx] = speed * np.cos(heading)
        ctrl[:, vy] = speed * np.sin(heading)
        ctrl[:, turn] = heading


def _stag_hunt_scene(exp):
    from altruism_mj.games.stag_hunt import AGENTS, build_model

    model = build_model(exp.game)
    drive = _PlanarDrive.of(model, AGENTS, "stag_hunt", exp.game.robot)
    (lo_x, hi_x), (lo_y, hi_y) = (
        model.jnt_range[drive.joints[0]].T,
        model.jnt_range[drive.joints[1]].T,
    )

    def randomize(qpos: np.ndarray, ctrl: np.ndarray, rng: np.random.Generator) -> None:
        """Anywhere on the field (inside the fence), each agent driving along a fixed heading."""
        n = len(qpos)
        qpos[:, drive.x] = rng.uniform(lo_x, hi_x, size=(n, len(AGENTS)))
        qpos[:, drive.y] = rng.uniform(lo_y, hi_y, size=(n, len(AGENTS)))
        drive.drive(qpos, ctrl, rng.uniform(-np.pi, np.pi, size=(n, len(AGENTS))), exp.game.speed)

    return model, exp.game.substeps, randomize


def _room_scene(exp):
    import mujoco

    from altruism_mj.games.room import AGENTS, RoomBatch, build_model

    model = build_model(exp.game)
    drive = _PlanarDrive.of(model, AGENTS, "room", exp.game.robot)
    data = mujoco.MjData(model)  # where qpos = 0 puts each robot
    mujoco.mj_kinematics(model, data)
    bases = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{a}/base") for a in AGENTS]
    origin = data.xpos[bases, :2].copy()
    sampler = RoomBatch(1, exp.game)

    def randomize(qpos: np.ndarray, ctrl: np.ndarray, rng: np.random.Generator) -> None:
        """Training starts (all five in the room), each robot driving along a fixed heading,
        into walls and each other: contacts as in the game."""
        n = len(qpos)
        starts = sampler.sample_starts(rng, n)  # (n, 5, 2)
        qpos[:, drive.x] = starts[..., 0] - origin[:, 0]
        qpos[:, drive.y] = starts[..., 1] - origin[:, 1]
        drive.drive(qpos, ctrl, rng.uniform(-np.pi, np.pi, size=(n, len(AGENTS))), exp.game.speed)

    return model, exp.game.substeps, randomize


def _ga_steps(exp, episode_seconds: float) -> dict[str, Any]:
    """Physics steps of a game's paper-scale GA: population x iterations trainings of E
    episodes of ``episode_seconds`` each (the GA's test games and one-off LLP training are
    left out: they are well under 1 % of it)."""
    ga = exp.ga
    trainings = ga.population * ga.iterations
    return {
        "physics_steps": trainings * exp.train.episodes * episode_seconds / exp.game.timestep,
        "physics_steps_upper_bound": trainings
        * exp.train.episodes
        * exp.game.max_episode_seconds
        / exp.game.timestep,
        "parallel_tasks": math.ceil(ga.population / ga.members_per_batch),
        "population": ga.population,
        "iterations": ga.iterations,
        "episodes": exp.train.episodes,
        "members_per_batch": ga.members_per_batch,
        "timestep": exp.game.timestep,
        "substeps": exp.game.substeps,
        "assumed_episode_seconds": episode_seconds,
    }


ADAPTERS: dict[str, BenchAdapter] = {
    "hallway": BenchAdapter("hallway", _hallway_scene, "naive_hallway.py"),
    "stag_hunt": BenchAdapter("stag_hunt", _stag_hunt_scene, "naive_stag_hunt.py", True),
    "room": BenchAdapter("room", _room_scene, "naive_room.py", True),
}


def adapter_for(name: str) -> BenchAdapter | None:
    return ADAPTERS.get(name)


# physics limit --------------------------------------------------------------------------------
def _rate(call: Callable[[], None], steps_per_call: int, seconds: float) -> float:
    """Steps per second of ``call`` over about ``seconds`` (after one warm-up call)."""
    call()
    calls, start = 0, time.perf_counter()
    while True:
        call()
        calls += 1
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return calls * steps_per_call / elapsed


def physics_limit(
    adapter: BenchAdapter, exp, seconds: float, threads: int, rounds: int = 4
) -> dict[str, Any]:
    """Raw stepping of the game's scene on ``threads`` threads, by Batch and by rollout.

    The two methods alternate in ``rounds`` short windows and each keeps its best window: on a
    shared machine that is the estimate least disturbed by other work. (The training is
    measured as a mean over its whole run, so the ratio errs against the trainer.)
    """
    import mujoco
    import mujoco.batch
    from mujoco import rollout

    model, substeps, randomize = adapter.scene(exp)
    rng = np.random.default_rng(0)
    nsim = 64 * threads
    nstep = substeps * max(1, 100 // substeps)  # whole control periods, about 100 steps a call

    sims = mujoco.batch.Batch(model, nsim, nthread=threads, persistent=True)
    sims.reset()
    randomize(sims.bind("qpos"), sims.bind("ctrl"), rng)
    sims.forward()

    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    data = mujoco.MjData(model)
    qpos, ctrl = np.tile(model.qpos0, (nsim, 1)), np.zeros((nsim, model.nu))
    randomize(qpos, ctrl, rng)
    state = np.empty((nsim, mujoco.mj_stateSize(model, spec)))
    for i in range(nsim):
        mujoco.mj_resetData(model, data)
        data.qpos[:] = qpos[i]
        mujoco.mj_forward(model, data)
        mujoco.mj_getState(model, data, state[i], spec)
    control = np.repeat(ctrl[:, None, :], nstep, axis=1)
    datas = [mujoco.MjData(model) for _ in range(threads)]

    window = seconds / (2 * rounds)
    results = {"batch": 0.0, "rollout": 0.0}
    with rollout.Rollout(nthread=threads) as runner:
        for _ in range(rounds):
            rate = _rate(lambda: sims.step(None, nstep), nsim * nstep, window)
            results["batch"] = max(results["batch"], rate)
            rate = _rate(lambda: runner.rollout(model, datas, state, control), nsim * nstep, window)
            results["rollout"] = max(results["rollout"], rate)
    best = max(results, key=results.get)
    return {"steps_per_s": results[best], "method": best, "by_method": results, "nsim": nsim}


# workers --------------------------------------------------------------------------------------
def naive_module(file: str):
    """Load ``benchmarks/<file>`` by path (the naive trainers are scripts, not a package)."""
    root = Path(__file__).resolve().parents[2] / "benchmarks"
    path = root / file
    if not path.is_file():
        return None
    spec = importlib.util.spec_from_file_location(f"_bench_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _worker(job: dict[str, Any], barrier, results) -> None:
    """One measurement in a fresh process: wait for the others, then run; put a dict."""
    try:
        adapter = ADAPTERS[job["game"]]
        exp = job["exp"]
        if job["kind"] == "naive":
            module = naive_module(adapter.naive)
            barrier.wait()
            out = module.train_naive(exp, job["seconds"], job["seed"])
            results.put({"physics_steps": out["physics_steps"], "seconds": out["seconds"]})
        else:
            barrier.wait()
            sample = adapter.train(exp, job["batch"], job["episodes"], job["seed"])
            results.put(sample.__dict__)
    except BaseException as exc:  # reported by the parent, which then fails the bench
        barrier.abort()
        results.put({"error": f"{type(exc).__name__}: {exc}"})


def _run_parallel(jobs: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Run the jobs at once, one spawned process each (no inherited MuJoCo threads)."""
    ctx = multiprocessing.get_context("spawn")
    barrier, results = ctx.Barrier(len(jobs)), ctx.Queue()
    procs = [ctx.Process(target=_worker, args=(job, barrier, results)) for job in jobs]
    for p in procs:
        p.start()
    out: list[dict[str, Any]] = []
    while len(out) < len(procs):
        try:
            out.append(results.get(timeout=1.0))
        except queue.Empty:
            dead = [p.exitcode for p in procs if p.exitcode not in (None, 0)]
            if dead:  # a worker died without reporting (a crash): do not wait for it
                for p in procs:
                    p.terminate()
                raise RuntimeError(f"bench worker died (exit code {dead[0]})") from None
    for p in procs:
        p.join()
    errors = [o["error"] for o in out if "error" in o]
    if errors:
        raise RuntimeError(f"bench worker failed: {errors[0]}")
    return out


def _calibrate(adapter: BenchAdapter, exp, batch: int, seconds: float) -> int:
    """Episodes per run that make one training last about ``seconds`` on this machine."""
    episodes, spent = 1, 0.0
    while True:
        sample = adapter.train(exp, batch, episodes, 1000)
        spent += sample.seconds
        if sample.seconds >= min(1.0, seconds / 4) or spent >= seconds:
            return max(1, round(episodes * seconds / max(sample.seconds, 1e-6)))
        episodes *= 4


def training_throughput(
    adapter: BenchAdapter, exp, batch: int, seconds: float, workers: int
) -> dict[str, Any]:
    """Steady-state training throughput of ``workers`` processes, one batch each, summed."""
    episodes = _calibrate(adapter, exp, batch, seconds)
    jobs = [
        {"kind": "train", "game": adapter.name, "exp": exp, "batch": batch,
         "episodes": episodes, "seed": w}
        for w in range(workers)
    ]  # fmt: skip
    samples = _run_parallel(jobs)
    rates = [s["physics_steps"] / s["seconds"] for s in samples]
    played = sum(s["episodes"] for s in samples)
    mean_episode = sum(s["episode_seconds"] * s["episodes"] for s in samples) / max(played, 1)
    return {
        "steps_per_s": sum(rates),
        "per_worker": rates,
        "episodes_per_run": episodes,
        "seconds": max(s["seconds"] for s in samples),
        "episode_seconds": mean_episode,
    }


def naive_throughput(adapter: BenchAdapter, exp, seconds: float, workers: int) -> dict | None:
    if adapter.naive is None or naive_module(adapter.naive) is None:
        return None
    jobs = [
        {"kind": "naive", "game": adapter.name, "exp": exp, "seconds": seconds, "seed": w}
        for w in range(workers)
    ]
    samples = _run_parallel(jobs)
    rates = [s["physics_steps"] / s["seconds"] for s in samples]
    return {"steps_per_s": sum(rates), "per_worker": rates}


# the command ----------------------------------------------------------------------------------
def machine_info() -> dict[str, Any]:
    import mujoco

    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {
        "cpu": model,
        "cores": cores,
        "platform": platform.platform(),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "mujoco": mujoco.__version__,
        "load_average_before": _load(),
    }


def _load() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def _paths(pairs: list[str], flag: str) -> dict[str, str]:
    out = {}
    for pair in pairs:
        game, sep, path = pair.partition("=")
        if not sep or not game or not path:
            raise ConfigError(f"{flag} takes GAME=PATH, got '{pair}'")
        out[game] = path
    return out


def _read(adapter: BenchAdapter, path: str):
    if not Path(path).is_file():
        raise ConfigError(
            f"bench {adapter.name}: config {path} not found (run from the repository root or "
            f"pass --config {adapter.name}=PATH)"
        )
    return adapter.load(path)


def bench_game(
    adapter: BenchAdapter,
    quick_path: str,
    paper_path: str | None,
    batch: int | None,
    seconds: float,
    workers: int,
    say: Callable[[str], None] = print,
) -> dict[str, Any]:
    exp = _read(adapter, quick_path)
    batch = batch or adapter.batch(exp)
    _, substeps, _ = adapter.scene(exp)
    say(f"{adapter.name}: physics limit ({workers} threads) ...")
    limit = physics_limit(adapter, exp, seconds, workers)
    say(f"{adapter.name}: training, batch {batch} on {workers} process(es) ...")
    trained = training_throughput(adapter, exp, batch, seconds, workers)
    say(f"{adapter.name}: naive baseline on {workers} process(es) ...")
    naive = naive_throughput(adapter, exp, seconds, workers)
    row: dict[str, Any] = {
        "config": quick_path,
        "batch": batch,
        "workers": workers,
        "timestep": exp.game.timestep,
        "substeps": substeps,
        "limit_steps_per_s": limit["steps_per_s"],
        "limit_method": limit["method"],
        "limit_by_method": limit["by_method"],
        "train_steps_per_s": trained["steps_per_s"],
        "train_steps_per_s_per_worker": trained["per_worker"],
        "train_episodes_per_run": trained["episodes_per_run"],
        "train_mean_episode_seconds": trained["episode_seconds"],
        "naive_steps_per_s": naive["steps_per_s"] if naive else None,
        "naive_steps_per_s_per_worker": naive["per_worker"] if naive else None,
        "ratio_limit": trained["steps_per_s"] / limit["steps_per_s"],
        "ratio_naive": trained["steps_per_s"] / naive["steps_per_s"] if naive else None,
        # the best training / naive any trainer could reach: one that ran at the physics limit
        "ratio_naive_bound": limit["steps_per_s"] / naive["steps_per_s"] if naive else None,
    }
    row["targets_met"] = {
        "ratio_limit": row["ratio_limit"] >= TARGET_RATIO_LIMIT,
        "ratio_naive": None if naive is None else row["ratio_naive"] >= TARGET_RATIO_NAIVE,
    }
    row.update(_projection(adapter, paper_path, trained, seconds, workers, say))
    return row


def _projection(adapter, paper_path, trained, seconds, workers, say) -> dict[str, Any]:
    none = {"paper_ga_cpu_hours": None, "paper_ga_wall_hours_64_cores": None}
    if paper_path is None or not Path(paper_path).is_file():
        say(f"{adapter.name}: no paper config ({paper_path}); no projection")
        return none
    paper = _read(adapter, paper_path)
    paper_batch = adapter.batch(paper)
    say(f"{adapter.name}: training at the paper config's physics, batch {paper_batch} ...")
    at_paper = training_throughput(adapter, paper, paper_batch, seconds, workers)
    ga = adapter.paper_steps(paper, trained["episode_seconds"])
    per_core = at_paper["steps_per_s"] / workers
    cpu_hours = ga["physics_steps"] / per_core / 3600
    parallel = min(PROJECTION_CORES, ga["parallel_tasks"])
    return {
        "paper_config": paper_path,
        "paper_train_steps_per_s": at_paper["steps_per_s"],
        "paper_train_steps_per_s_per_core": per_core,
        "paper_ga_physics_steps": ga["physics_steps"],
        "paper_ga_cpu_hours": cpu_hours,
        "paper_ga_cpu_hours_upper_bound": ga["physics_steps_upper_bound"] / per_core / 3600,
        "paper_ga_wall_hours_64_cores": cpu_hours / parallel,
        "paper_ga_wall_hours_64_cores_ideal": cpu_hours / PROJECTION_CORES,
        "paper_ga": ga,
    }


def _si(x: float | None) -> str:
    if x is None:
        return "-"
    for scale, suffix in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if abs(x) >= scale:
            return f"{x / scale:.2f} {suffix}"
    return f"{x:.0f}"


def format_table(report: dict[str, Any]) -> str:
    m = report["machine"]
    lines = [
        f"machine: {m['cpu']}, {m['cores']} cores; mujoco {m['mujoco']}, numpy {m['numpy']}; "
        f"load average {m['load_average_before']} before, {m.get('load_average_after')} after",
        "physics steps per second; training and naive summed over the workers",
        "",
        f"{'game':10} {'batch':>5} {'workers':>7} {'limit':>10} {'training':>10} {'naive':>10} "
        f"{'train/limit':>11} {'train/naive':>11} {'paper GA CPU-h':>14} {'wall, 64 cores':>14}",
    ]
    for name, g in report["games"].items():
        ok_l = "ok" if g["targets_met"]["ratio_limit"] else f"<{TARGET_RATIO_LIMIT}"
        met_n = g["targets_met"]["ratio_naive"]
        ok_n = "-" if met_n is None else ("ok" if met_n else f"<{TARGET_RATIO_NAIVE:.0f}")
        rn = "-" if g["ratio_naive"] is None else f"{g['ratio_naive']:.1f} {ok_n}"
        cpu_h = g["paper_ga_cpu_hours"]
        wall = g["paper_ga_wall_hours_64_cores"]
        lines.append(
            f"{name:10} {g['batch']:>5} {g['workers']:>7} {_si(g['limit_steps_per_s']):>10} "
            f"{_si(g['train_steps_per_s']):>10} {_si(g['naive_steps_per_s']):>10} "
            f"{g['ratio_limit']:>8.2f} {ok_l:>2} {rn:>11} "
            f"{'-' if cpu_h is None else f'{cpu_h:,.0f}':>14} "
            f"{'-' if wall is None else f'{wall:,.1f} h':>14}"
        )
    for name, g in report["games"].items():
        if g.get("ratio_naive_bound") is not None:
            lines.append(
                f"{name}: a trainer at the physics limit would be {g['ratio_naive_bound']:.1f}x "
                f"the naive baseline"
            )
    for name, why in report.get("skipped", {}).items():
        lines.append(f"{name:10} skipped: {why}")
    return "\n".join(lines)


def run_bench(
    games: list[str] | None,
    batch: int | None,
    seconds: float,
    workers: int | None,
    configs: dict[str, str] | None = None,
    paper_configs: dict[str, str] | None = None,
    say: Callable[[str], None] = print,
) -> dict[str, Any]:
    from training.games import game_names

    names = games or game_names()
    unknown = sorted(set(names) - set(game_names()))
    if unknown:
        raise ConfigError(
            f"unknown game(s) {', '.join(unknown)} (known: {', '.join(game_names())})"
        )
    configs, paper_configs = configs or {}, paper_configs or {}
    machine = machine_info()
    workers = workers or machine["cores"] or 1
    report: dict[str, Any] = {
        "machine": machine,
        "settings": {"seconds": seconds, "workers": workers, "batch": batch},
        "targets": {"ratio_limit": TARGET_RATIO_LIMIT, "ratio_naive": TARGET_RATIO_NAIVE},
        "games": {},
        "skipped": {},
    }
    for name in names:
        adapter = adapter_for(name)
        if adapter is None:
            report["skipped"][name] = "no bench adapter in training/bench.py"
            say(f"{name}: skipped (no bench adapter)")
            continue
        quick = configs.get(name, f"configs/{name}/quick.toml")
        paper = paper_configs.get(name, f"configs/{name}/paper.toml")
        report["games"][name] = bench_game(adapter, quick, paper, batch, seconds, workers, say)
    machine["load_average_after"] = _load()
    return report


def bench_command(args: argparse.Namespace) -> int:
    if args.seconds <= 0:
        raise ConfigError(f"--seconds must be positive, got {args.seconds}")
    if args.batch is not None and args.batch < 1:
        raise ConfigError(f"--batch must be at least 1, got {args.batch}")
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers must be at least 1, got {args.workers}")
    report = run_bench(
        args.games,
        args.batch,
        args.seconds,
        args.workers,
        _paths(args.config, "--config"),
        _paths(args.paper_config, "--paper-config"),
        say=lambda s: print(s, file=sys.stderr, flush=True),
    )
    print(format_table(report))
    if args.json:
        from training.run.folder import write_json

        write_json(Path(args.json), report)
        print(f"wrote {args.json}")
    return 0


__all__ = ["ADAPTERS", "BenchAdapter", "TrainSample", "bench_command", "run_bench"]
