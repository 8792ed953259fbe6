"""Fuzzy actor-critic learning (SPEC 1), batched over learners.

Each learner l owns an actor row ``w[l]`` and a critic row ``z[l]`` over the rule grid, and its
own gamma and sigma. All operations touch only the 2^n rules that fired, through flat indices
``l * n_rules + rule``; within one call every (learner, rule) pair is distinct, so a plain
fancy-indexed ``+=`` is exact (no ``np.add.at`` needed).
"""

from __future__ import annotations

import numpy as np

from training.fuzzy import FuzzyGrid


class TrainingDiverged(ArithmeticError):
    """NaN or Inf reached a TD error: the training is stopped, never scored."""


def check_finite(values: np.ndarray, step: int, describe, what: str) -> None:
    """Raise :class:`TrainingDiverged` naming the learners whose ``values`` are not finite.

    Checking the action (before MuJoCo sees it: MuJoCo would reset the simulation and hide the
    fault) and the TD error catches a NaN or Inf in states, rewards and both weight tables,
    since each of them flows into one of the two within the step.
    """
    bad = ~np.isfinite(values)
    if bad.any():
        learners = np.flatnonzero(bad)
        raise TrainingDiverged(f"{describe(learners)}: non-finite {what} at control step {step}")


class FACL:
    """n_learners independent fuzzy actor-critics sharing one rule grid."""

    def __init__(
        self,
        grid: FuzzyGrid,
        n_learners: int,
        *,
        gamma: np.ndarray,
        sigma: np.ndarray,
        alpha: float,
        beta: float,
        output_limits: tuple[float, float],
    ):
        self.grid = grid
        self.n_learners = n_learners
        self.gamma = np.broadcast_to(np.asarray(gamma, dtype=np.float64), (n_learners,)).copy()
        self.sigma = np.broadcast_to(np.asarray(sigma, dtype=np.float64), (n_learners,)).copy()
        self.alpha = float(alpha)
        self.beta = float(beta)
        self.output_limits = output_limits
        self.actor = np.zeros((n_learners, grid.n_rules))
        self.critic = np.zeros((n_learners, grid.n_rules))
        self._row_offset = (np.arange(n_learners) * grid.n_rules)[:, None]

    def flat_index(self, index: np.ndarray) -> np.ndarray:
        """(n_learners, 2^n) rule indices -> indices into the flattened weight tables."""
        return index + self._row_offset

    def actor_output(self, flat: np.ndarray, strength: np.ndarray) -> np.ndarray:
        """Greedy output u = sum_l phi_l w_l, clipped to the output limits. (n_learners,)"""
        u = (self.actor.ravel()[flat] * strength).sum(axis=1)
        return np.clip(u, *self.output_limits)

    def value(self, flat: np.ndarray, strength: np.ndarray) -> np.ndarray:
        """Critic V(s) = sum_l phi_l z_l. (n_learners,)"""
        return (self.critic.ravel()[flat] * strength).sum(axis=1)

    def explore(self, u: np.ndarray, standard_normal: np.ndarray) -> np.ndarray:
        """Action taken in training: u' = u + N(0, sigma), clipped to what the actuator accepts."""
        return np.clip(u + self.sigma * standard_normal, *self.output_limits)

    def update(
        self,
        flat: np.ndarray,
        strength: np.ndarray,
        reward: np.ndarray,
        value_next: np.ndarray,
        exploration: np.ndarray,
        learning: np.ndarray | None = None,
    ) -> np.ndarray:
        """One TD step for every learner; returns delta.

        ``value_next`` must already be 0 for terminal transitions. ``exploration`` is u' - u.
        ``learning`` masks learners whose transition is not real this step (delta forced to 0).
        """
        delta = reward + self.gamma * value_next - self.value(flat, strength)
        if learning is not None:
            delta = np.where(learning, delta, 0.0)
        critic, actor = self.critic.ravel(), self.actor.ravel()
        critic[flat] += (self.alpha * delta)[:, None] * strength
        actor[flat] += (self.beta * delta * exploration)[:, None] * strength
        return delta
