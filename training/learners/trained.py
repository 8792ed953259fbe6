"""What one batched training returns, whatever the game: weights per run, curves, step counts.

Also the two helpers every game's learning module shares: the GA genes as per-run arrays, and
the fitness of a greedy test rollout.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np


@dataclass
class TrainedBatch:
    """The outcome of one batched training of ``runs`` runs.

    ``actor`` and ``critic`` lead with the run axis (then the game's learner axes, then rules).
    ``success[r, k]`` is whether run r's training episode k ended in the game's good outcome,
    ``episode_steps[r, k]`` its control steps; a run that plays several games side by side
    numbers all of its episodes in one sequence, so the per-run sums are exact.
    """

    actor: np.ndarray
    critic: np.ndarray
    genes: list[dict[str, float]]
    success: np.ndarray  # (runs, episodes) bool
    episode_steps: np.ndarray  # (runs, episodes) control steps per episode
    env_steps: int  # physics steps summed over the batch
    wall_seconds: float
    substeps: int = 1  # physics steps per control step

    @property
    def env_steps_per_run(self) -> np.ndarray:
        """(runs,) physics steps of each run's training."""
        return self.episode_steps.sum(axis=1) * self.substeps


def genes_arrays(genes: Sequence[dict[str, float]], names: Sequence[str]) -> dict[str, np.ndarray]:
    """Gene ``name`` -> (runs,) array over the members ``genes``: what a batched trainer reads."""
    return {g: np.array([float(m[g]) for m in genes]) for g in names}


class Rollout(Protocol):
    """What fitness needs of a game's test rollout: ``passed`` (runs, n_tests) bool."""

    passed: np.ndarray


def fitness(rollout: Rollout) -> np.ndarray:
    """(runs,) fraction of the test games each run passed: the GA's and the reports' score."""
    return rollout.passed.mean(axis=1)
