"""Training speed with the compiled kernels against the numpy reference, interleaved, in CPU time.

Why CPU time: on a shared machine the wall clock of a process measures the other processes'
load as much as its own work; the CPU seconds a training uses do not (they still feel cache and
hyper-thread contention, so the rounds alternate the backends and the median is reported).

For each game and batch: one process trains the quick config's genes with ``learner.kernels =
"numba"`` and ``"numpy"`` in turn (the learner's kernels and the game core's rules, which follow
the learner's setting), ``--rounds`` times each, every training of the same fixed episodes; per
training, physics steps per CPU second. ``--part rules`` keeps the learner's kernels compiled
in both and alternates only the game core's rules backend. The physics limit is the bench's
(``training.bench.limit.physics_limit``, one thread, the faster of Batch and rollout) timed in
CPU seconds as well, so training / limit is per core.

    python benchmarks/kernels_speed.py --json out.json
    python benchmarks/kernels_speed.py --games hallway --batches 4 16 32
    python benchmarks/kernels_speed.py --games stag_hunt room --part rules
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import time
from collections.abc import Iterator
from dataclasses import replace
from typing import Any
from unittest import mock

import numpy as np

from altruism_mj.games import game_spec
from training.bench.game import bench_game
from training.bench.limit import physics_limit
from training.bench.workers import prepare
from training.config import load_game_experiment
from training.games import get_game


def cpu_rate(game_name: str, exp: Any, batch: int) -> tuple[float, float]:
    """(physics steps per CPU second, per wall second) of one training of ``batch`` runs."""
    game = get_game(game_name)
    genes = {g: float(getattr(exp.hyper, g)) for g in game.genes}
    cpu, wall = time.process_time(), time.perf_counter()
    trained = game.train(exp, [genes] * batch, np.random.SeedSequence(1).spawn(batch))
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    return trained.env_steps / cpu, trained.env_steps / wall


@contextlib.contextmanager
def rules_backend(game_name: str, backend: str | None) -> Iterator[None]:
    """The game core's rules pinned to ``backend`` whatever a trainer sets (None: as set)."""
    if backend is None:
        yield
        return
    pinned = property(lambda self: backend, lambda self, value: None)
    with mock.patch.object(game_spec(game_name).core, "kernels", pinned):
        yield


def measure(
    game_name: str, batch: int, rounds: int, seconds: float, part: str = "all"
) -> dict[str, Any]:
    game = get_game(game_name)
    base = load_game_experiment(game, "quick", ["train.threads=1"])
    backends = ("numba", "numpy")
    if part == "rules":  # the learner compiled in both; only the core's rules alternate
        exps = {k: replace(base, learner=replace(base.learner, kernels="numba")) for k in backends}
    else:
        exps = {k: replace(base, learner=replace(base.learner, kernels=k)) for k in backends}
    pin = {k: k if part == "rules" else None for k in backends}
    for backend, exp in exps.items():
        with rules_backend(game_name, pin[backend]):
            prepare(game, exp)  # LLPs, and each backend's first call, outside the timing
    # episodes for about ``seconds`` of CPU per training, from a short numpy trial
    trial = replace(exps["numpy"], train=replace(exps["numpy"].train, episodes=8))
    cpu = time.process_time()
    with rules_backend(game_name, pin["numpy"]):
        cpu_rate(game_name, trial, batch)
    episodes = max(1, round(8 * seconds / max(time.process_time() - cpu, 1e-3)))
    rates: dict[str, list[float]] = {"numba": [], "numpy": []}
    walls: dict[str, list[float]] = {"numba": [], "numpy": []}
    for _ in range(rounds):
        for backend, exp in exps.items():
            timed = replace(exp, train=replace(exp.train, episodes=episodes))
            with rules_backend(game_name, pin[backend]):
                cpu, wall = cpu_rate(game_name, timed, batch)
            rates[backend].append(cpu)
            walls[backend].append(wall)
    with mock.patch("training.bench.timing.time.perf_counter", time.process_time):
        limit = physics_limit(bench_game(game_name).scene(base.game), seconds, 1)["steps_per_s"]
    median = {k: statistics.median(v) for k, v in rates.items()}
    return {
        "batch": batch,
        "part": part,
        "episodes": episodes,
        "cpu_steps_per_s": rates,
        "wall_steps_per_s": walls,
        "median_cpu_steps_per_s": median,
        "speedup": median["numba"] / median["numpy"],
        "limit_cpu_steps_per_s": limit,
        "ratio_limit": {k: v / limit for k, v in median.items()},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--games", nargs="+", default=["hallway", "stag_hunt", "room"])
    parser.add_argument("--batches", type=int, nargs="+", default=[4])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=3.0, help="CPU seconds per training")
    parser.add_argument(
        "--part",
        choices=("all", "rules"),
        default="all",
        help="all: learner kernels and game rules alternate together; rules: only the rules",
    )
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    report: dict[str, Any] = {"load_average_before": os.getloadavg(), "rows": []}
    print(
        "| game | batch | numpy | numba | numba / numpy | limit | numpy / limit | numba / limit |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name in args.games:
        for batch in args.batches:
            r = {"game": name, **measure(name, batch, args.rounds, args.seconds, args.part)}
            report["rows"].append(r)
            m, lim = r["median_cpu_steps_per_s"], r["limit_cpu_steps_per_s"]
            print(
                f"| {name} | {batch} | {m['numpy'] / 1e3:.0f} k | {m['numba'] / 1e3:.0f} k | "
                f"{r['speedup']:.2f} | {lim / 1e3:.0f} k | {r['ratio_limit']['numpy']:.2f} | "
                f"{r['ratio_limit']['numba']:.2f} |",
                flush=True,
            )
    report["load_average_after"] = os.getloadavg()
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=1)


if __name__ == "__main__":
    main()
