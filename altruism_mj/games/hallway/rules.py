"""The hallway's rules of one control step as compiled kernels (numba), for
:meth:`HallwayBatch.step <altruism_mj.games.hallway.core.HallwayBatch.step>`.

Why: at the GA's batch of 4 races the rules are about twenty numpy calls on (4, 2) arrays, which
cost more than the physics of the step. These kernels do the same arithmetic per environment in
one pass, bit for bit (``tests/test_kernels.py`` checks them against the numpy rules on random
positions): every expression is evaluated in the numpy code's order, and the terminal terms are
added only in a step in which someone crossed, as the numpy code does.

The one part left to numpy is the exponential of the proximity term: numba's ``exp`` (the C
library's) and numpy's (its own SIMD code) differ in the last bit for a few per cent of the
arguments, so :func:`gap_exponent` writes the argument, ``np.exp`` takes it in place, and
:func:`rules` does the rest.
"""

from __future__ import annotations

import numpy as np

from altruism_mj.kernels import inlined_kernel, kernel


@kernel
def gap_exponent(x1: np.ndarray, width: float, out: np.ndarray) -> None:
    """``out[e] = -((x1[e, 0] - x1[e, 1]) / width) ** 2``, the argument of the proximity exp."""
    for e in range(x1.shape[0]):
        g = (x1[e, 0] - x1[e, 1]) / width
        out[e] = -(g * g)


@kernel
def rules(
    x0: np.ndarray,
    x1: np.ndarray,
    w: np.ndarray,
    closeness: np.ndarray,
    steps: np.ndarray,
    moving: np.ndarray,
    masked: bool,
    max_steps: int,
    length: float,
    gain: float,
    together_distance: float,
    reward_together: float,
    reward_alone: float,
    terms: np.ndarray,
    flags: np.ndarray,
    state: np.ndarray,
    obs_columns: np.ndarray,
    obs: np.ndarray,
) -> int:
    """One control step's rules for every environment, from the positions before (``x0``) and
    after (``x1``) it, both (n, 2), and ``closeness`` (n,) ``exp(gap_exponent)``.

    Advances ``steps`` (of the ``moving`` environments when ``masked``) and writes ``terms``
    (7, n, 2): reward, progress, proximity, finish_together, finish_alone, advance (the
    unweighted progress) and the individual reward; ``flags`` (3, n): terminated, truncated,
    together; and ``obs`` (n, 2, 4), the observations of
    :meth:`~altruism_mj.games.lockstep.SliderLockstep.observations`, from the state rows at
    ``obs_columns``. Returns how many games ended (terminated or truncated).
    """
    n = x0.shape[0]
    any_crossed = False
    for e in range(n):
        for a in range(2):
            if x1[e, a] >= length and x0[e, a] < length:
                any_crossed = True
    for e in range(n):
        live = not masked or moving[e]
        if live:
            steps[e] += 1
        truncated = steps[e] >= max_steps and live
        near = gain * closeness[e]
        if masked:
            near = near * (1.0 if moving[e] else 0.0)
        proximity = (1.0 - w[e]) * near
        crossed0 = x1[e, 0] >= length and x0[e, 0] < length
        crossed1 = x1[e, 1] >= length and x0[e, 1] < length
        terminated = crossed0 or crossed1
        together = False
        if any_crossed:
            # the crossing instant, as a fraction of the step, of the first to cross
            t_first = np.inf
            for a, crossed in ((0, crossed0), (1, crossed1)):
                if crossed:
                    dx = x1[e, a] - x0[e, a] if x1[e, a] > x0[e, a] else 1.0
                    t_first = min(t_first, (length - x0[e, a]) / dx)
            t_first = min(t_first, 1.0)
            at0 = x0[e, 0] + t_first * (x1[e, 0] - x0[e, 0])
            at1 = x0[e, 1] + t_first * (x1[e, 1] - x0[e, 1])
            together = terminated and abs(at0 - at1) <= together_distance
            if terminated:
                truncated = False
        # (flag * reward) as numpy's bool-times-float: a negative reward gives -0.0 when unmet
        finish_together = (1.0 if together else 0.0) * reward_together
        for a in range(2):
            crossed = crossed0 if a == 0 else crossed1
            advance = min(x1[e, a], length) - min(x0[e, a], length)
            progress = w[e] * advance
            finish_alone = (1.0 if crossed and not together else 0.0) * reward_alone
            terms[1, e, a] = progress
            terms[2, e, a] = proximity * 1.0
            terms[5, e, a] = advance
            if any_crossed:
                terms[0, e, a] = progress + proximity + finish_together + finish_alone
                terms[6, e, a] = advance + finish_together + finish_alone
                terms[3, e, a] = finish_together
                terms[4, e, a] = finish_alone
            else:
                terms[0, e, a] = progress + proximity
                terms[6, e, a] = advance
                terms[3, e, a] = 0.0
                terms[4, e, a] = 0.0
        flags[0, e] = terminated
        flags[1, e] = truncated
        flags[2, e] = together
    ended = 0
    for e in range(n):
        if flags[0, e] or flags[1, e]:
            ended += 1
        _observe(state, obs_columns, e, obs)
    return ended


@inlined_kernel
def _observe(state: np.ndarray, obs_columns: np.ndarray, e: int, obs: np.ndarray) -> None:
    """Race ``e``'s observations (2, 4) from its state row, as
    :meth:`~altruism_mj.games.lockstep.SliderLockstep.observations`."""
    for a in range(2):
        for k in range(4):
            obs[e, a, k] = state[e, obs_columns[a, k]]
        obs[e, a, 2] = obs[e, a, 2] - obs[e, a, 0]


@kernel
def restart_races(
    state: np.ndarray,
    reset_row: np.ndarray,
    ids: np.ndarray,
    x_columns: np.ndarray,
    starts: np.ndarray,
    steps: np.ndarray,
    obs_columns: np.ndarray,
    obs: np.ndarray,
) -> None:
    """:meth:`~altruism_mj.games.lockstep.SliderLockstep.reset` of races ``ids`` at ``starts``
    (len(ids), 2): the model-default state row, the two x, no steps; and their observations
    into ``obs``."""
    for j in range(ids.shape[0]):
        e = ids[j]
        state[e, :] = reset_row
        for a in range(2):
            state[e, x_columns[a]] = starts[j, a]
        steps[e] = 0
        _observe(state, obs_columns, e, obs)


@kernel
def apply_action(
    state: np.ndarray, ctrl_columns: np.ndarray, x_columns: np.ndarray, force: np.ndarray,
    x0: np.ndarray,
) -> None:  # fmt: skip
    """Before the physics: ``force`` (n * 2,) into the actuators' state columns, and the
    positions the step starts from into ``x0`` (n, 2)."""
    for e in range(state.shape[0]):
        for a in range(2):
            state[e, ctrl_columns[a]] = force[2 * e + a]
            x0[e, a] = state[e, x_columns[a]]


@kernel
def read_positions(
    state: np.ndarray, x_columns: np.ndarray, width: float, x1: np.ndarray, exponent: np.ndarray
) -> None:
    """After the physics: the positions ``x1`` (n, 2) and :func:`gap_exponent` of them."""
    for e in range(state.shape[0]):
        for a in range(2):
            x1[e, a] = state[e, x_columns[a]]
    gap_exponent(x1, width, exponent)


def compile_all() -> None:
    """Compile (or load from the disk cache) every kernel for its float64 signature."""
    x, f = np.zeros((1, 2)), np.zeros(1)
    gap_exponent(x, 1.0, f)
    flags = np.zeros((3, 1), dtype=np.bool_)
    state, columns = np.zeros((1, 8)), np.zeros(2, np.int64)
    obs_columns, obs = np.zeros((2, 4), np.int64), np.zeros((1, 2, 4))
    rules(x, x, f, f, np.zeros(1, np.int64), flags[0], False, 1, 1.0, 1.0, 1.0, 1.0, 1.0,
          np.zeros((7, 1, 2)), flags, state, obs_columns, obs)  # fmt: skip
    apply_action(state, columns, columns, f, x)
    read_positions(state, columns, 1.0, x, f)
    restart_races(state, state[0], np.zeros(1, np.int64), columns, x, np.zeros(1, np.int64),
                  obs_columns, obs)  # fmt: skip
