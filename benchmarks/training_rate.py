"""Physics steps per CPU second of one batch training at a game's quick config, one process.

Why: to compare two commits on a shared machine, run this alternately with each commit's tree
on ``PYTHONPATH`` (``PYTHONPATH=../old python benchmarks/training_rate.py hallway 4 1500``);
CPU seconds feel other processes' load less than the wall clock does, and a pair of adjacent
runs is the measurement (the host's speed drifts between rounds). The kernels' first call and
the LLPs are loaded before the timing, as the bench's workers do.

    python benchmarks/training_rate.py GAME BATCH EPISODES
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from training.bench.game import bench_game, read_experiment
from training.bench.workers import prepare
from training.games import GameLearning, get_game


def quick_batch(
    description: str, options: Callable[[argparse.ArgumentParser], object] | None = None
) -> tuple[argparse.Namespace, Any, GameLearning, list]:
    """GAME BATCH EPISODES from the command line (and what ``options`` adds to the parser):
    the quick config with that many episodes on one MuJoCo thread, the game's learning entry
    (prepared and warmed up, as the bench's workers do) and the batch's genes. Shared with
    ``physics_share.py`` and ``calls_per_step.py``."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("game")
    parser.add_argument("batch", type=int, help="runs in the batch")
    parser.add_argument("episodes", type=int, help="episodes per run")
    if options is not None:
        options(parser)
    args = parser.parse_args()
    exp, _ = read_experiment(bench_game(args.game), "quick")
    exp = replace(exp, train=replace(exp.train, episodes=args.episodes, threads=1))
    learning = get_game(args.game)
    prepare(learning, exp)
    genes = [{g: float(getattr(exp.hyper, g)) for g in learning.genes}] * args.batch
    return args, exp, learning, genes


def main() -> None:
    args, exp, learning, genes = quick_batch(__doc__.splitlines()[0])
    started = time.process_time()
    trained = learning.train(exp, genes, np.random.SeedSequence(1).spawn(args.batch))
    cpu = time.process_time() - started
    print(
        f"{args.game} batch {args.batch}: {trained.env_steps / cpu / 1e3:.1f} k steps/CPU-s "
        f"({cpu:.1f} s, wall {trained.wall_seconds:.1f})"
    )


if __name__ == "__main__":
    main()
