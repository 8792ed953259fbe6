"""What the naive baselines share: dense fuzzy firing, and the ``python -m`` entry point.

Dense on purpose: every one of the K^n rules is evaluated each step, as a first implementation
would; the package's :class:`training.learners.fuzzy.FuzzyGrid` fires only the 2^n that can.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from typing import Any

import numpy as np

from training.config import load_experiment


class DenseFuzzy:
    """Triangular partitions over each input; firing of every rule as one dense vector."""

    def __init__(self, ranges, mfs):
        self.lo = np.array([r[0] for r in ranges], dtype=float)
        self.hi = np.array([r[1] for r in ranges], dtype=float)
        self.centres = [np.linspace(lo, hi, mfs) for lo, hi in ranges]
        self.widths = [c[1] - c[0] for c in self.centres]
        self.n_rules = mfs ** len(ranges)

    def firing(self, x):
        x = np.clip(x, self.lo, self.hi)
        phi = np.ones(1)
        for xi, c, width in zip(x, self.centres, self.widths, strict=True):
            mu = np.maximum(0.0, 1.0 - np.abs(xi - c) / width)
            phi = np.outer(phi, mu).ravel()  # rule index in C order, as the package's grid
        return phi / phi.sum()


def run_main(
    description: str,
    experiment: type,
    default_config: str,
    train_naive: Callable[[Any, float, int], dict],
) -> None:
    """``python -m training.bench.naive.<game> [--config] [--seconds] [--seed]``: one JSON line."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--config", default=default_config)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    exp: Any = load_experiment(experiment, args.config)
    result = train_naive(exp, args.seconds, args.seed)
    result["steps_per_s"] = result["physics_steps"] / result["seconds"]
    print(json.dumps(result))
