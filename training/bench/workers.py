"""The timing workers: the real trainer and the naive baseline on many processes at once.

Each measurement runs in a fresh ``spawn`` process (no inherited MuJoCo threads), one batch and
one MuJoCo thread each, as the GA's process executor runs them; a barrier starts them together
and the rates are summed. A job carries the game's learning entry pickled when it can be, so a
game registered at run time (outside the package) is measured without the worker having to
find it; otherwise the worker looks the game up by name (built-ins, entry points).
"""

from __future__ import annotations

import multiprocessing
import pickle
import queue
from dataclasses import asdict, dataclass, replace
from importlib import import_module
from typing import Any

import numpy as np

from altruism_mj.bench_scene import BenchScene
from altruism_mj.errors import ConfigError
from training.games import GameLearning, get_game


@dataclass(frozen=True)
class TrainSample:
    """One timed training: physics steps of the whole batch, its wall time, and episodes."""

    physics_steps: int
    seconds: float
    episodes: int  # summed over the batch
    episode_seconds: float  # mean simulated length of the episodes it played, s


#: (game, kernel backend) pairs this process has already run a warm-up training of
_WARMED: set[tuple[str, Any]] = set()


def prepare(learning: GameLearning, exp: Any) -> None:
    """Train (or load) what the trainer caches once per layout, as the GA reuses it: the
    hierarchical games' low-level policies (``low_level_policies(exp)`` next to the trainer);
    then, once per process, a training of two runs of three episodes, so that the kernels'
    first calls (loading or compiling them; the bench reports it apart) are not timed as
    training: two runs, so that a run finishing before the other masks it, and three
    episodes, so that a flat game restarts (a hierarchical one plays them one game a run at a
    time: its restarts have kernels of their own). A GA worker pays it once per tune, not
    once per batch."""
    llps = getattr(import_module(learning.train.__module__), "low_level_policies", None)
    if llps is not None:
        llps(exp)
    key = (learning.name, getattr(getattr(exp, "learner", None), "kernels", None))
    if key not in _WARMED:
        _WARMED.add(key)
        warm = replace(exp, train=replace(exp.train, episodes=3, threads=1))
        if hasattr(exp.learner, "games_per_run"):  # one game a run: its games restart too
            warm = replace(warm, learner=replace(exp.learner, games_per_run=1))
        genes = {g: float(getattr(exp.hyper, g)) for g in learning.genes}
        learning.train(warm, [genes] * 2, np.random.SeedSequence(0).spawn(2))


def train_sample(
    learning: GameLearning, exp: Any, batch: int, episodes: int, seed: int
) -> TrainSample:
    """``batch`` runs of the real trainer at the config's genes, one MuJoCo thread."""
    exp = replace(exp, train=replace(exp.train, episodes=episodes, threads=1))
    prepare(learning, exp)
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


class GameUnreachable(RuntimeError):
    """A worker process can find the game neither pickled nor by name."""


def unsendable(exp: Any) -> str | None:
    """Why the experiment cannot be sent to a worker process (None when it can)."""
    try:
        pickle.dumps(exp)
    except Exception as exc:  # pickle raises PicklingError, AttributeError or TypeError
        return f"{type(exc).__name__}: {exc}"
    return None


def pickled_entry(learning: GameLearning) -> bytes | None:
    """The learning entry for the workers, or None when it does not pickle (a closure)."""
    try:
        return pickle.dumps(learning)
    except Exception:  # the worker finds it by name instead
        return None


def _learning(name: str, entry: bytes | None) -> GameLearning:
    """The game's learning entry in a worker: the parent's own when it pickled, else by name."""
    why = "its learning entry does not pickle"
    if entry is not None:
        try:
            return pickle.loads(entry)
        except Exception as exc:  # pickled by reference to what this process cannot import
            why = f"its pickled learning entry does not load ({type(exc).__name__}: {exc})"
    try:
        return get_game(name)
    except ConfigError:
        raise GameUnreachable(
            f"a worker process cannot find game '{name}': {why} and it is not registered "
            f"there (register it through an entry point)"
        ) from None


def _worker(job: dict[str, Any], barrier: Any, results: Any) -> None:
    """One measurement in a fresh process: wait for the others, then run; put a dict."""
    try:
        exp = job["exp"]
        if job["kind"] == "batch_period":
            from training.bench.limit import batch_per_control_period

            scene = _scene(job)
            barrier.wait()
            rate = batch_per_control_period(scene, job["n_envs"], job["seconds"], job["seed"])
            results.put({"steps_per_s": rate})
        elif job["kind"] == "paired":
            learning = _learning(job["game"], job["entry"])
            results.put(_paired_rounds(learning, job, barrier))
        elif job["kind"] == "naive":
            module = import_module(job["naive"])
            barrier.wait()
            out = module.train_naive(exp, job["seconds"], job["seed"])
            results.put({"physics_steps": out["physics_steps"], "seconds": out["seconds"]})
        else:
            learning = _learning(job["game"], job["entry"])
            prepare(learning, replace(exp, train=replace(exp.train, threads=1)))
            barrier.wait()
            sample = train_sample(learning, exp, job["batch"], job["episodes"], job["seed"])
            results.put(asdict(sample))
    except GameUnreachable as exc:  # the parent reports the game's training as missing
        barrier.abort()
        results.put({"error": str(exc), "unreachable": True})
    except BaseException as exc:  # reported by the parent, which then fails the bench
        barrier.abort()
        results.put({"error": f"{type(exc).__name__}: {exc}"})


def _scene(job: dict[str, Any]) -> BenchScene:
    """The bench scene of the job's game at its experiment's game config, found in this
    worker process by the game's name."""
    from training.bench.game import find_bench_scene

    bench_scene = find_bench_scene(job["game"])
    if bench_scene is None:
        raise GameUnreachable(f"a worker process cannot find game '{job['game']}'")
    return bench_scene(job["exp"].game)


def _paired_rounds(learning: GameLearning, job: dict[str, Any], barrier: Any) -> dict[str, Any]:
    """A paired worker's measurements: the limit's ``Batch`` on this process's one thread
    (:func:`~training.bench.limit.process_limit`), then a training, ``rounds`` times, then the
    limit once more, every worker at each step together (the barrier), so that each training is
    bracketed by two limit windows taken on the same cores just before and just after it."""
    from training.bench.limit import process_limit

    exp, rounds, window = job["exp"], job["rounds"], job["limit_seconds"]
    scene = _scene(job)
    prepare(learning, replace(exp, train=replace(exp.train, threads=1)))
    limits: list[float] = []
    trainings: list[float] = []
    for r in range(rounds + 1):
        barrier.wait()
        limits.append(process_limit(scene, window, job["seed"]))
        if r == rounds:
            break
        barrier.wait()
        seed = job["seed"] + r * job["workers"]  # a new training each round, none shared
        sample = train_sample(learning, exp, job["batch"], job["episodes"], seed)
        trainings.append(sample.physics_steps / sample.seconds)
    return {"limit": limits, "train": trainings}


def run_parallel(jobs: list[dict[str, Any]]) -> list[dict[str, Any]]:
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
    unreachable = [o["error"] for o in out if o.get("unreachable")]
    if unreachable:
        raise GameUnreachable(unreachable[0])
    errors = [o["error"] for o in out if "error" in o]
    if errors:
        raise RuntimeError(f"bench worker failed: {errors[0]}")
    return out


def calibrate(learning: GameLearning, exp: Any, batch: int, seconds: float) -> int:
    """Episodes per run that make one training last about ``seconds`` on this machine.

    The sample that decides is played twice and the second timing used: the first training
    long enough to restart games or mask finished runs is also the first to call those
    kernels, and on a cold kernel cache their compilation (about a second) would otherwise
    be timed as training. Then the timed trainings were a few dozen episodes long, their
    episodes the long early ones, and the paper projection, which scales by the mean episode
    length, read three times too high (the hallway at batch 4: 1164 against 375 CPU-hours).
    """
    episodes, spent, enough = 1, 0.0, min(1.0, seconds / 4)
    while True:
        sample = train_sample(learning, exp, batch, episodes, 1000)
        spent += sample.seconds
        if sample.seconds >= enough or spent >= seconds:
            sample = train_sample(learning, exp, batch, episodes, 1000)  # now warm
            spent += sample.seconds
            if sample.seconds >= enough or spent >= seconds:
                return max(1, round(episodes * seconds / max(sample.seconds, 1e-6)))
        episodes *= 4


def training_throughput(
    learning: GameLearning, exp: Any, batch: int, seconds: float, workers: int
) -> dict[str, Any]:
    """Steady-state training throughput of ``workers`` processes, one batch each, summed."""
    episodes = calibrate(learning, exp, batch, seconds)
    entry = pickled_entry(learning)
    jobs = [
        {"kind": "train", "game": learning.name, "entry": entry, "exp": exp, "batch": batch,
         "episodes": episodes, "seed": w}
        for w in range(workers)
    ]  # fmt: skip
    samples = run_parallel(jobs)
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


def batch_period_throughput(
    game: str, exp: Any, n_envs: int, seconds: float, workers: int
) -> dict[str, Any]:
    """:func:`~training.bench.limit.batch_per_control_period` on ``workers`` processes at once
    (as the trainings run), summed."""
    jobs = [
        {"kind": "batch_period", "game": game, "exp": exp, "n_envs": n_envs,
         "seconds": seconds, "seed": w}
        for w in range(workers)
    ]  # fmt: skip
    rates = [s["steps_per_s"] for s in run_parallel(jobs)]
    return {"steps_per_s": sum(rates), "per_worker": rates}


def naive_throughput(naive: str, exp: Any, seconds: float, workers: int) -> dict[str, Any]:
    """The naive baseline (module ``naive``) on ``workers`` processes at once, summed."""
    jobs = [
        {"kind": "naive", "naive": naive, "exp": exp, "seconds": seconds, "seed": w}
        for w in range(workers)
    ]
    samples = run_parallel(jobs)
    rates = [s["physics_steps"] / s["seconds"] for s in samples]
    return {"steps_per_s": sum(rates), "per_worker": rates}
