"""Fuzzy actor-critic learning (SPEC 1), batched over learners.

Each learner l owns an actor row ``w[l]`` and a critic row ``z[l]`` over the rule grid, and its
own gamma and sigma. All operations touch only the 2^n rules that fired, through flat indices
``l * n_rules + rule``; within one call every (learner, rule) pair is distinct, so a plain
fancy-indexed add is exact (no ``np.add.at`` needed).

Speed: a training calls these once per control step, on small arrays, so the cost is the
number of numpy calls. The actor and critic are the two halves of one ``(2, n_learners,
n_rules)`` table, so :meth:`FACL.act` reads both at the rules that fired in one gather and
:meth:`FACL.learn` writes both back in one scatter. :meth:`FACL.update` is the plain form.

With ``kernels="numba"`` the fused calls a trainer makes every control step
(:meth:`FACL.fire_value`, :meth:`FACL.act_explore`, :meth:`FACL.learn`) are one compiled kernel
each (:mod:`training.learners.kernels`), bit-identical to the numpy calls they replace.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from altruism_mj.kernels import check_backend
from training.learners.fuzzy import FuzzyGrid


class TrainingDiverged(ArithmeticError):
    """NaN or Inf reached a TD error: the training is stopped, never scored."""


def check_finite(values: np.ndarray, step: int, describe, what: str) -> None:
    """Raise :class:`TrainingDiverged` naming the learners whose ``values`` are not finite.

    Checking the action (before MuJoCo sees it: MuJoCo would reset the simulation and hide the
    fault) and the TD error catches a NaN or Inf in states, rewards and both weight tables,
    since each of them flows into one of the two within the step.
    """
    # The sum is finite whenever every value is, so the common case is one numpy call; a sum
    # that overflows falls through to the exact check, which then finds nothing to report.
    if math.isfinite(np.add.reduce(values, axis=None)):
        return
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
        clip_exploration: bool = True,
        kernels: str = "numpy",
    ):
        self.grid = grid
        self.kernels = check_backend(kernels)
        if kernels == "numba":  # imported on first use: numba's import costs about 0.3 s
            from training.learners import kernels as compiled

            if grid.n_fired > compiled.MAX_FIRED:
                raise ValueError(
                    f"kernels='numba' adds at most {compiled.MAX_FIRED} fired rules (a grid of "
                    f"11 inputs); this grid of {grid.n_inputs} fires {grid.n_fired}: use "
                    "kernels='numpy'"
                )
            self._kernels = compiled
        self.clip_exploration = clip_exploration
        self.n_learners = n_learners
        self.gamma = np.broadcast_to(np.asarray(gamma, dtype=np.float64), (n_learners,)).copy()
        self.sigma = np.broadcast_to(np.asarray(sigma, dtype=np.float64), (n_learners,)).copy()
        self.alpha = float(alpha)
        self.beta = float(beta)
        self.output_limits = output_limits
        # actor and critic are views of one table (see the module docstring); assigning a new
        # array to either is allowed, and then act() and learn() use the plain path
        self._tables = np.zeros((2, n_learners, grid.n_rules))
        self._views = (self._tables[0], self._tables[1])
        self._flat_tables = self._tables.reshape(2, -1)  # the kernels' (2, n_learners * n_rules)
        self.actor, self.critic = self._views
        self._row_offset = (np.arange(n_learners) * grid.n_rules)[:, None]
        self._table_offset = np.array([0, n_learners * grid.n_rules])[:, None, None]
        self._corner_offsets = grid.corner_offsets(self._row_offset)
        self._learners = np.arange(n_learners)
        self._no_mask = np.ones(n_learners, dtype=bool)

    def _compiled(self) -> bool:
        """Whether the kernels run: chosen, and both tables still the views they write."""
        return (
            self.kernels == "numba"
            and self.actor is self._views[0]
            and self.critic is self._views[1]
        )

    def fire_value(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Fire ``x`` (n_learners, n_inputs), one row per learner: the flat indices into the
        weight tables, the strengths (n_learners, 2^n) and the critic's V(s) (n_learners,)."""
        if not self._compiled():
            flat, strength = self.grid.fire(x, self._corner_offsets)
            return flat, strength, self.value(flat, strength)
        n = self.grid.n_fired
        flat = np.empty((self.n_learners, n), dtype=np.int64)
        strength = np.empty((self.n_learners, n))
        value = np.empty(self.n_learners)
        self._kernels.fire_read(
            np.asarray(x, dtype=np.float64),
            *self.grid.kernel_args,
            self._learners,
            self.grid.n_rules,
            self._views[1].reshape(-1),
            flat,
            strength,
            value,
        )
        return flat, strength, value

    def act_explore(
        self,
        flat: np.ndarray,
        strength: np.ndarray,
        standard_normal: np.ndarray,
        rows: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
        """:meth:`act`, :meth:`explore` and :meth:`exploration` in one: the action taken u',
        V(s), the exploration term and the weights read (for :meth:`learn`). With ``rows``,
        ``flat``, ``strength`` and the noise are those learners' only (their sigmas apply)."""
        sigma = self.sigma if rows is None else self.sigma[rows]
        if not self._compiled():
            u, value, weights = self.act(flat, strength)
            taken = self.explore(u, standard_normal, sigma)
            return taken, value, self.exploration(u, taken, standard_normal, sigma), weights
        value, taken, exploration = np.empty((3, len(flat)))
        lo, hi = self.output_limits
        self._kernels.act_explore(
            self._flat_tables,
            flat,
            strength,
            sigma,
            standard_normal,
            float(lo),
            float(hi),
            self.clip_exploration,
            value,
            taken,
            exploration,
        )
        return taken, value, exploration, None

    def learn_act(
        self,
        x: np.ndarray,
        flat: np.ndarray,
        strength: np.ndarray,
        value: np.ndarray,
        exploration: np.ndarray,
        reward: np.ndarray,
        terminated: np.ndarray,
        standard_normal: np.ndarray,
        taken: np.ndarray,
        delta: np.ndarray,
        finished: np.ndarray | None = None,
        learning: np.ndarray | None = None,
    ) -> bool:
        """The learner's whole control step in one compiled call: :meth:`fire_value` of the
        next inputs ``x``, :meth:`learn` of the transition, :meth:`act_explore` of the next
        state, the same numbers bit for bit (:func:`~training.learners.kernels.learn_act`).

        ``flat``, ``strength``, ``value`` (V(s)) and ``exploration`` go in as the transition's
        (from the last call or :meth:`act_explore`) and come out as the next state's, ``taken``
        (the next action) and ``delta`` are written. The transition is terminal where its game
        is ``terminated`` (n_envs,; ``n_learners / n_envs`` learners each) or its learner
        ``finished``. Returns False when a TD error or an action is not finite.
        """
        if not self._compiled():
            raise RuntimeError("FACL.learn_act needs kernels='numba' and the FACL's own tables")
        lo, hi = self.output_limits
        bad = self._kernels.learn_act(
            x,
            *self.grid.kernel_args,
            self._learners,
            self.grid.n_rules,
            self._flat_tables,
            flat,
            strength,
            value,
            exploration,
            reward,
            self.gamma,
            terminated,
            self.n_learners // len(terminated),
            self._no_mask if finished is None else finished,
            finished is not None,
            self._no_mask if learning is None else learning,
            learning is not None,
            self.alpha,
            self.beta,
            self.sigma,
            standard_normal,
            float(lo),
            float(hi),
            self.clip_exploration,
            taken,
            delta,
        )
        return not bad

    def kernel_arguments(self) -> tuple[Any, ...]:
        """The learner's constants in the compiled ``learn_act`` and ``restart``, for a fused
        control step that calls them inside its own kernel: the grid's arguments, the learner
        rows, ``n_rules``, the tables (2, n_learners * n_rules), gamma, alpha, beta, sigma,
        the output limits and ``clip_exploration``. The same arrays while the FACL's tables
        are its own (:meth:`learn_act`'s condition)."""
        if not self._compiled():
            raise RuntimeError("FACL.kernel_arguments needs kernels='numba' and its own tables")
        lo, hi = self.output_limits
        return (
            *self.grid.kernel_args, self._learners, self.grid.n_rules, self._flat_tables,
            self.gamma, self.alpha, self.beta, self.sigma, float(lo), float(hi),
            self.clip_exploration,
        )  # fmt: skip

    def restart(
        self,
        x: np.ndarray,
        rows: np.ndarray,
        standard_normal: np.ndarray,
        flat: np.ndarray,
        strength: np.ndarray,
        value: np.ndarray,
        exploration: np.ndarray,
        taken: np.ndarray,
    ) -> None:
        """Learners ``rows`` start a new game at their rows of ``x`` (every learner's inputs,
        n_learners x n_inputs): their rows of the :meth:`learn_act` arrays become those of the
        new state, as :meth:`fire_value` then :meth:`act_explore` with their noise
        (``standard_normal``: every learner's) give."""
        if not self._compiled():
            index, rows_strength = self.grid.fire(x[rows])
            flat[rows] = index + rows[:, None] * self.grid.n_rules
            strength[rows] = rows_strength
            again = self.act_explore(flat[rows], strength[rows], standard_normal[rows], rows)
            taken[rows], value[rows], exploration[rows] = again[:3]
            return
        lo, hi = self.output_limits
        self._kernels.restart(
            np.asarray(x, dtype=np.float64),
            *self.grid.kernel_args,
            rows,
            self.grid.n_rules,
            self._flat_tables,
            self.sigma,
            standard_normal,
            float(lo),
            float(hi),
            self.clip_exploration,
            flat,
            strength,
            value,
            exploration,
            taken,
        )

    def flat_index(self, index: np.ndarray) -> np.ndarray:
        """(n_learners, 2^n) rule indices -> indices into the flattened weight tables."""
        return index + self._row_offset

    def actor_output(self, flat: np.ndarray, strength: np.ndarray) -> np.ndarray:
        """Greedy output u = sum_l phi_l w_l, clipped to the output limits. (n_learners,)"""
        u = np.add.reduce(self.actor.ravel()[flat] * strength, axis=1)
        return self.clip(u)

    def value(self, flat: np.ndarray, strength: np.ndarray) -> np.ndarray:
        """Critic V(s) = sum_l phi_l z_l. (n_learners,)"""
        return np.add.reduce(self.critic.ravel()[flat] * strength, axis=1)

    def explore(
        self, u: np.ndarray, standard_normal: np.ndarray, sigma: np.ndarray | None = None
    ) -> np.ndarray:
        """Action taken in training: u' = u + N(0, sigma), clipped to what the actuator accepts
        (``sigma``: the learners' own, or those of the rows given)."""
        return self.clip(u + (self.sigma if sigma is None else sigma) * standard_normal)

    def exploration(
        self,
        u: np.ndarray,
        taken: np.ndarray,
        standard_normal: np.ndarray,
        sigma: np.ndarray | None = None,
    ) -> np.ndarray:
        """The exploration term of the actor update: the clipped u' - u (this project's
        default), or the noise drawn, sigma N(0, 1), with ``clip_exploration`` off (the actuator
        still receives the clipped u'). At the output limits the two differ: clipped, the
        update cannot push u further past a limit it already sits at."""
        if self.clip_exploration:
            return taken - u
        return (self.sigma if sigma is None else sigma) * standard_normal

    def clip(self, u: np.ndarray) -> np.ndarray:
        """``np.clip(u, *output_limits)`` as two ufunc calls (a third of its call overhead)."""
        lo, hi = self.output_limits
        out = np.maximum(u, lo)
        return np.minimum(out, hi, out=out)

    def act(
        self, flat: np.ndarray, strength: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Greedy output u and value V(s), and the weights read, for :meth:`learn`.

        The same numbers as :meth:`actor_output` and :meth:`value`, from one gather of both
        tables. ``weights`` is ``(2, n_learners, 2^n)`` (actor, critic at the fired rules), or
        None when a table was replaced and the plain path ran.
        """
        if self.actor is not self._views[0] or self.critic is not self._views[1]:
            return self.actor_output(flat, strength), self.value(flat, strength), None
        # take, not [:, flat]: that result is not C-ordered, and the sums below must run over
        # contiguous rows to add in the same order as actor_output and value do
        weights = self._flat_tables.take(flat, axis=1)
        u_and_v = np.add.reduce(weights * strength, axis=-1)
        return self.clip(u_and_v[0]), u_and_v[1], weights

    def learn(
        self,
        flat: np.ndarray,
        strength: np.ndarray,
        value: np.ndarray,
        weights: np.ndarray | None,
        reward: np.ndarray,
        value_next: np.ndarray,
        exploration: np.ndarray,
        learning: np.ndarray | None = None,
    ) -> np.ndarray:
        """:meth:`update` for a transition whose ``value`` and ``weights`` came from :meth:`act`.

        No update may run between that ``act`` and this call (the weights read must still be
        the current ones). The arithmetic is that of :meth:`update`; returns delta. The kernel
        re-reads the weights (unchanged since ``act``), so ``weights`` may then be None.
        """
        if self._compiled():
            delta = np.empty(self.n_learners)
            self._kernels.learn(
                self._flat_tables,
                flat,
                strength,
                value,
                reward,
                self.gamma,
                value_next,
                exploration,
                self.alpha,
                self.beta,
                self._no_mask if learning is None else learning,
                learning is not None,
                delta,
            )
            return delta
        if weights is None:
            return self.update(flat, strength, reward, value_next, exploration, learning)
        delta = reward + self.gamma * value_next - value
        if learning is not None:
            delta = np.where(learning, delta, 0.0)
        step = np.empty((2, self.n_learners, 1))
        np.multiply(self.beta * delta, exploration, out=step[0, :, 0])
        np.multiply(self.alpha, delta, out=step[1, :, 0])
        # one scatter into the flat table (a 1-D index is numpy's fast path for setting)
        self._tables.reshape(-1)[flat + self._table_offset] = weights + step * strength
        return delta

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
        critic[flat] = critic[flat] + (self.alpha * delta)[:, None] * strength
        actor[flat] = actor[flat] + (self.beta * delta * exploration)[:, None] * strength
        return delta
