"""The paired bench: training / limit from windows adjacent in time, on the same processes.

Why: the bench's ``ratio_limit`` divides a training's mean rate over its whole run by the best
window of the limit, measured before it in another process. On a shared host whose speed swings
by tens of percent over seconds (this project's 2-core VMs: in one paired run of 2026-12-24,
the hallway's six limit windows of 2.5 s read 498 k to 805 k steps/s), that ratio moves by up
to 0.4 between adjacent runs and says more about the host than about the trainer.

Here each worker process alternates the limit's ``Batch`` on its one thread
(:func:`~training.bench.limit.process_limit`) with a training of its own, ``rounds`` times, and
measures the limit once more at the end; the workers step together. Each round's ratio is that
training's rate (summed over the workers) over the mean of the two limit windows around it
(summed likewise), each a mean over its window, and the bench reports their median. The limit
here is the one-thread ``Batch`` of each worker process, as the trainings run (one MuJoCo
thread each), not the main limit's best of ``Batch`` and ``rollout`` on threads of one process.
"""

from __future__ import annotations

import statistics
from typing import Any

from training.bench.workers import pickled_entry, run_parallel
from training.games import GameLearning


def paired_ratios(
    learning: GameLearning,
    exp: Any,
    batch: int,
    episodes: int,
    limit_seconds: float,
    rounds: int,
    workers: int,
) -> dict[str, Any]:
    """``rounds`` trainings of ``episodes`` episodes per run (``batch`` runs, one MuJoCo thread)
    on each of ``workers`` processes, each bracketed by limit windows of ``limit_seconds``.

    Returns the per-window sums over the workers (``limit_steps_per_s``: rounds + 1 windows;
    ``train_steps_per_s``: rounds trainings), each round's ratio and their median."""
    entry = pickled_entry(learning)
    jobs = [
        {"kind": "paired", "game": learning.name, "entry": entry, "exp": exp, "batch": batch,
         "episodes": episodes, "limit_seconds": limit_seconds, "rounds": rounds,
         "seed": w, "workers": workers}
        for w in range(workers)
    ]  # fmt: skip
    out = run_parallel(jobs)
    limits = [sum(o["limit"][k] for o in out) for k in range(rounds + 1)]
    trainings = [sum(o["train"][k] for o in out) for k in range(rounds)]
    ratios = [t / ((limits[k] + limits[k + 1]) / 2) for k, t in enumerate(trainings)]
    return {
        "rounds": rounds,
        "episodes_per_run": episodes,
        "limit_seconds": limit_seconds,
        "limit_steps_per_s": limits,
        "train_steps_per_s": trainings,
        "ratios": ratios,
        "median": statistics.median(ratios),
    }
