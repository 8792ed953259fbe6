"""Figures of a repeatability study: the fitness histogram on the k / N_tests grid."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def plot_histogram(scores: Sequence[float], n_tests: int, path: Path, title: str = "") -> str:
    """Histogram of fitness with one bin per achievable score k / n_tests."""
    counts = np.bincount(np.rint(np.asarray(scores) * n_tests).astype(int), minlength=n_tests + 1)
    grid = np.arange(n_tests + 1) / n_tests
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=120)
    ax.bar(grid, counts, width=0.9 / n_tests, color="#1f77b4", edgecolor="black", linewidth=0.3)
    ax.set_xlabel(f"fitness (fraction of {n_tests} test games passed)")
    ax.set_ylabel("runs")
    ax.set_xlim(-0.5 / n_tests, 1 + 0.5 / n_tests)
    ax.set_title(title or f"{len(scores)} runs")
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return str(path)
