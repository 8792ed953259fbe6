"""What one batched training returns, whatever the game: weights per run, curves, step counts."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class TrainedBatch:
    """The outcome of one batched training of ``runs`` runs.

    ``actor`` and ``critic`` lead with the run axis (then the game's learner axes, then rules).
    ``together[r, k]`` is whether run r's training episode k ended in the game's good outcome,
    ``episode_steps[r, k]`` its control steps; a run that plays several games side by side
    numbers all of its episodes in one sequence, so the per-run sums are exact.
    """

    actor: np.ndarray
    critic: np.ndarray
    genes: list[dict[str, float]]
    together: np.ndarray  # (runs, episodes) bool
    episode_steps: np.ndarray  # (runs, episodes) control steps per episode
    env_steps: int  # physics steps summed over the batch
    wall_seconds: float
    substeps: int = 1  # physics steps per control step

    @property
    def env_steps_per_run(self) -> np.ndarray:
        """(runs,) physics steps of each run's training."""
        return self.episode_steps.sum(axis=1) * self.substeps
