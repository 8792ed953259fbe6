"""One way to play whole games: every game, every caller, one policy convention.

``play(core, config, starts, policy)`` plays one game per start, batched, to its end, with
``policy(env) -> action`` (see :mod:`altruism_mj.contract`). The test evaluation of every
learner, the scripted policies, the test-set certification and the altruism counterfactuals all
go through it, so "what a test game is" is defined once.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from altruism_mj.contract import BatchedGame, Policy


@dataclass
class Episodes:
    """The outcome of one batch of games played to the end; per-agent arrays are (n, A).

    ``returns`` is the sum of each agent's rewards (at the batch's ``w``), ``individual`` the
    sum of its R_ind (``individual_terms``: split by term, where the core splits it), ``terms``
    the sum of each reward term. Traces (``trace[name]``, shaped
    ``(n, T, ...)``) are recorded only when asked for and are NaN once a game is over; ``time``
    is the clock of the trace frames.
    """

    success: np.ndarray  # (n,) the game ended in its good outcome
    returns: np.ndarray
    individual: np.ndarray
    terms: dict[str, np.ndarray]
    steps: np.ndarray  # (n,) control steps played
    time: np.ndarray  # (T,) s, empty unless recorded
    outcome: dict[str, np.ndarray] = field(default_factory=dict)
    trace: dict[str, np.ndarray] = field(default_factory=dict)
    individual_terms: dict[str, np.ndarray] = field(default_factory=dict)


def _over(active: np.ndarray, values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Each snapshot array with NaN in the environments whose game is over."""
    out = {}
    for name, value in values.items():
        value = np.asarray(value, dtype=np.float64)
        mask = active.reshape(active.shape + (1,) * (value.ndim - 1))
        out[name] = np.where(mask, value, np.nan)
    return out


def play(
    core: Callable[..., BatchedGame],
    config: Any,
    starts: np.ndarray,
    policy: Policy,
    w: float | np.ndarray = 0.5,
    record: bool = False,
    nthread: int = 0,
) -> Episodes:
    """Play one game per start (n, *start_shape) with ``policy`` until every game has ended."""
    starts = np.asarray(starts, dtype=np.float64)
    n = len(starts)
    env = core(n, config, nthread=nthread)
    env.w = np.broadcast_to(np.asarray(w, dtype=np.float64), (n,)).copy()
    env.reset(np.arange(n), starts)
    n_agents = len(env.agents)
    active = np.ones(n, dtype=bool)
    success = np.zeros(n, dtype=bool)
    returns = np.zeros((n, n_agents))
    individual = np.zeros((n, n_agents))
    terms: dict[str, np.ndarray] = {}
    individual_terms: dict[str, np.ndarray] = {}
    steps = np.zeros(n, dtype=np.int64)
    frames: list[dict[str, np.ndarray]] = []
    for _ in range(config.max_steps):
        action = policy(env)
        if record:
            frames.append(_over(active, env.snapshot(action)))
        ids = np.flatnonzero(active)
        step = env.step(action, ids)
        steps[ids] += 1
        returns += step.reward
        individual += step.individual
        for name, value in step.terms.items():
            terms[name] = terms.get(name, 0.0) + value
        for name, value in step.individual_terms.items():
            individual_terms[name] = individual_terms.get(name, 0.0) + value
        success |= step.success
        active &= ~(step.terminated | step.truncated)
        if not active.any():
            break
    trace: dict[str, np.ndarray] = {}
    if record:
        frames.append(_over(active, env.snapshot(None)))
        trace = {name: np.stack([f[name] for f in frames], axis=1) for name in frames[0]}
    n_frames = len(frames)
    clock = np.arange(n_frames) * config.control_period
    terms = {k: np.broadcast_to(v, (n, n_agents)).copy() for k, v in terms.items()}
    split = {k: np.broadcast_to(v, (n, n_agents)).copy() for k, v in individual_terms.items()}
    return Episodes(success, returns, individual, terms, steps, clock, env.outcome(), trace, split)
