"""The optional seams a game's core offers for a compiled control step.

Why: at the GA's small batches a control step's Python calls, not MuJoCo, set the training's
speed (docs/performance.md). A core that implements :class:`CompiledControl` plays a whole
control step (the actions into the actuators, the physics, the rules and the next
observations) in a few compiled calls and leaves its results in preallocated arrays, where
:meth:`~altruism_mj.contract.BatchedGame.step` builds a :class:`~altruism_mj.contract.GameStep`
with its dicts of terms. The flat trainer uses it when the learner's kernels are compiled, and
the numpy ``step`` stays the reference: the two must agree bit for bit (``tests/test_kernels.py``).

A hierarchical game's core offers :class:`CompiledGameStep` instead: the same step without the
next observations, which its high-level policies read only at their decisions (every few
control steps), so computing them at every step would be wasted work.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True)
class StepOutcome:
    """What a compiled game step leaves behind, overwritten by the next one."""

    reward: np.ndarray  # (n_envs, agents) the step's rewards
    terminated: np.ndarray  # (n_envs,) bool
    truncated: np.ndarray  # (n_envs,) bool
    success: np.ndarray  # (n_envs,) bool, meaningful where the game ended


@dataclass(frozen=True)
class ControlResult(StepOutcome):
    """A compiled control step's outcome and the next observations."""

    observations: np.ndarray  # (n_envs, agents, obs_size) after the step, as observations()


@runtime_checkable
class CompiledControl(Protocol):
    """A core that can play a control step in compiled code (see the module docstring)."""

    @property
    def control(self) -> ControlResult: ...

    def advance(self, action: np.ndarray, ids: np.ndarray | None = None, /) -> int:
        """``step(action.reshape(n_envs, agents), ids)`` and ``observations()``, their results
        in :attr:`control`; ``action`` is (n_envs * agents,). Returns how many games ended."""
        ...

    def reset(self, ids: np.ndarray, starts: np.ndarray, /) -> None:
        """The core's reset, which also brings the rows ``ids`` of :attr:`control`'s
        observations to the new starts: a trainer reads a restarted game's first inputs
        there."""
        ...


@runtime_checkable
class CompiledGameStep(Protocol):
    """A hierarchical core that can play a game step in compiled code, without building a
    :class:`~altruism_mj.contract.GameStep` (see the module docstring)."""

    @property
    def last_step(self) -> StepOutcome: ...

    def advance(self, action: object, ids: np.ndarray | None = None, /) -> int:
        """``step(action, ids)``, its reward, termination and success in
        :attr:`last_step`. Returns how many games ended."""
        ...
