"""The stag hunt's rules of one control step as one compiled kernel (numba), for
:meth:`StagHuntBatch.step <altruism_mj.games.stag_hunt.core.StagHuntBatch.step>`.

Why: after the physics, a control step's rules (closest approach to each goal along the
travelled segment, commitment, termination, the terminal payoffs and their terms) are about
thirty numpy calls on (n, 3, 2, 2) arrays, microseconds each. This kernel does the same
arithmetic per game in one pass, bit for bit (``tests/test_kernels.py`` checks it against the
numpy rules on random positions and commitments):

- every expression is evaluated in the numpy code's order;
- a sum along a short last axis (``np.add.reduce`` of 2 or 3 numbers) is numpy's: the identity
  0.0 first, then each element in order (``0.0 + a + b``, which differs from ``a + b`` only
  for ``a = b = -0.0``);
- the payoffs are written only for games that ended, zeros elsewhere, as the numpy code's
  ``np.where(done, ..., 0.0)``.
"""

from __future__ import annotations

import numpy as np

from altruism_mj.kernels import kernel
from altruism_mj.planar_commands import positions, restart_row

#: commitment codes (``altruism_mj.games.stag_hunt.core``: NONE, STAG, BERRIES)
_NONE, _STAG, _BERRIES = 0, 1, 2
#: rows of the kernel's ``values`` output
REWARD, TERMS, SPLIT, INDIVIDUAL = 0, slice(1, 5), slice(5, 8), 8
N_VALUES = 9
#: the ``stepping`` argument when every game steps (``masked`` False: never read)
NO_MASK = np.zeros(0, dtype=np.bool_)
#: the ``ids`` argument of :func:`rules_after_physics` when every game steps
NO_IDS = np.zeros(0, dtype=np.int64)


@kernel
def rules(
    x0: np.ndarray,
    x1: np.ndarray,
    goals: np.ndarray,
    committed: np.ndarray,
    arrival_step: np.ndarray,
    steps: np.ndarray,
    stepping: np.ndarray,
    masked: bool,
    w: np.ndarray,
    max_steps: int,
    capture2: float,
    stag_value: float,
    min_hunters: int,
    lone_hunter_value: float,
    berries_value: float,
    arrived: np.ndarray,
    values: np.ndarray,
    flags: np.ndarray,
) -> None:
    """One control step's rules for every game, from the positions before (``x0``) and after
    (``x1``) it, both (n, 3, 2); ``committed`` (n, 3) are the commitments before the step.

    Advances ``steps`` (of the ``stepping`` games when ``masked``), commits the agents that
    reached a goal (``committed``, ``arrival_step``, in place) and writes ``arrived`` (n, 3),
    ``values`` (9, n, 3): the reward, the terms stag_share, lone_hunter, berries, team, the
    unweighted R_ind terms stag_share, lone_hunter, berries, and R_ind; and ``flags`` (3, n):
    terminated, truncated, success.
    """
    n = x0.shape[0]
    for e in range(n):
        live = not masked or stepping[e]
        if live:
            steps[e] += 1
        for a in range(3):
            free = committed[e, a] == _NONE
            sx = x1[e, a, 0] - x0[e, a, 0]
            sy = x1[e, a, 1] - x0[e, a, 1]
            length2 = 0.0 + sx * sx + sy * sy
            hit = False
            best = np.inf
            code = _STAG
            for g in range(2):
                rx = goals[g, 0] - x0[e, a, 0]
                ry = goals[g, 1] - x0[e, a, 1]
                along = (0.0 + rx * sx + ry * sy) / max(length2, 1e-12)
                if not along >= 0.0 and along == along:  # np.maximum(along, 0.0), NaN kept
                    along = 0.0
                if not along <= 1.0 and along == along:  # np.minimum(along, 1.0)
                    along = 1.0
                gx = rx - along * sx
                gy = ry - along * sy
                if 0.0 + gx * gx + gy * gy <= capture2:
                    hit = True
                    if along < best:  # argmin: the first goal of the smallest along
                        best = along
                        code = _STAG if g == 0 else _BERRIES
            now = hit and free and live
            arrived[e, a] = now
            if now:
                committed[e, a] = code
                arrival_step[e, a] = steps[e]
        everyone = True
        hunters = 0
        for a in range(3):
            everyone = everyone and committed[e, a] != _NONE
            hunters += 1 if committed[e, a] == _STAG else 0
        terminated = everyone and live
        truncated = not everyone and steps[e] >= max_steps and live
        done = terminated or truncated
        caught = hunters >= min_hunters
        share = stag_value / max(hunters, 1) if caught else 0.0
        success = False
        team = 0.0
        for a in range(3):
            c = committed[e, a]
            stag_part = share if c == _STAG and caught else 0.0
            lone_part = lone_hunter_value if c == _STAG and not caught else 0.0
            berries_part = berries_value if c == _BERRIES else 0.0
            values[5, e, a] = stag_part
            values[6, e, a] = lone_part
            values[7, e, a] = berries_part
            values[8, e, a] = stag_part + lone_part + berries_part
            team += values[8, e, a]
        if done:
            success = hunters == 2 and (
                (committed[e, 0] == _BERRIES)
                + (committed[e, 1] == _BERRIES)
                + (committed[e, 2] == _BERRIES)
                == 1
            )
            team_term = (1.0 - w[e]) * team * 1.0
            for a in range(3):
                stag_share = w[e] * values[5, e, a]
                lone_hunter = w[e] * values[6, e, a]
                berries = w[e] * values[7, e, a]
                values[1, e, a] = stag_share
                values[2, e, a] = lone_hunter
                values[3, e, a] = berries
                values[4, e, a] = team_term
                values[0, e, a] = stag_share + lone_hunter + berries + team_term
        else:
            for k in range(N_VALUES):
                for a in range(3):
                    values[k, e, a] = 0.0
        flags[0, e] = terminated
        flags[1, e] = truncated
        flags[2, e] = success


@kernel
def rules_after_physics(
    state: np.ndarray,
    xy_columns: np.ndarray,
    origin: np.ndarray,
    ids: np.ndarray,
    masked: bool,
    stepping: np.ndarray,
    x0: np.ndarray,
    x1: np.ndarray,
    goals: np.ndarray,
    committed: np.ndarray,
    arrival_step: np.ndarray,
    steps: np.ndarray,
    w: np.ndarray,
    max_steps: int,
    capture2: float,
    stag_value: float,
    min_hunters: int,
    lone_hunter_value: float,
    berries_value: float,
    arrived: np.ndarray,
    values: np.ndarray,
    flags: np.ndarray,
) -> int:
    """:func:`rules` after a physics step, in one call: reads the positions after it (``x1``,
    written) from the state rows as the driver's ``positions`` does, marks the games ``ids``
    in ``stepping`` (scratch, (n,)) when ``masked``, and judges. Returns how many games ended.

    Why: the compiled ``advance`` would otherwise make three more calls a control step (the
    positions, the mask, the count of ended games) around the one that does the work."""
    positions(state, xy_columns, origin, ids, True, x1)  # every row (ids unread there)
    if masked:
        stepping[:] = False
        for k in range(ids.shape[0]):
            stepping[ids[k]] = True
    rules(x0, x1, goals, committed, arrival_step, steps, stepping, masked, w, max_steps,
          capture2, stag_value, min_hunters, lone_hunter_value, berries_value, arrived, values,
          flags)  # fmt: skip
    ended = 0
    for e in range(flags.shape[1]):
        ended += 1 if flags[0, e] or flags[1, e] else 0
    return ended


@kernel
def reset_rows(
    state: np.ndarray,
    reset_row: np.ndarray,
    xy_columns: np.ndarray,
    origin: np.ndarray,
    ids: np.ndarray,
    starts: np.ndarray,
    runs: np.ndarray,
    episodes: np.ndarray,
    steps: np.ndarray,
    committed: np.ndarray,
    arrival_step: np.ndarray,
) -> None:
    """:meth:`StagHuntBatch.reset <altruism_mj.games.stag_hunt.core.StagHuntBatch.reset>` of
    games ``ids`` in one call: game ``ids[k]`` to the model's default state row
    (``reset_row``), its robots at ``starts[runs[k], episodes[k]]`` (starts (runs, episodes,
    3, 2)) as the driver's ``place`` writes them, no step played and nobody committed.

    Why: a batch of stag hunts restarts a game in about every other control step, and the
    numpy reset (the gather of the starts, the row copy, the fancy-indexed writes) was a dozen
    calls each time."""
    for k in range(ids.shape[0]):
        e = ids[k]
        restart_row(state, reset_row, xy_columns, origin, e, starts[runs[k], episodes[k]])
        for a in range(3):
            committed[e, a] = _NONE
            arrival_step[e, a] = -1
        steps[e] = 0


def compile_all() -> None:
    """Compile (or load from the disk cache) the kernels for their signatures in the core."""
    x = np.zeros((1, 3, 2))
    flags = np.zeros((3, 1), dtype=np.bool_)
    committed, ids = np.zeros((1, 3), np.int64), np.zeros(1, np.int64)
    arrived, values = np.zeros((1, 3), np.bool_), np.zeros((N_VALUES, 1, 3))
    rules(x, x, np.zeros((2, 2)), committed, committed.copy(), ids.copy(), flags[0], False,
          np.zeros(1), 1, 1.0, 1.0, 1, 1.0, 1.0, arrived, values, flags)  # fmt: skip
    rules_after_physics(np.zeros((1, 4)), np.zeros((3, 2), np.int64), np.zeros((3, 2)), ids,
                        False, flags[0], x, x.copy(), np.zeros((2, 2)), committed,
                        committed.copy(), ids.copy(), np.zeros(1), 1, 1.0, 1.0, 1, 1.0, 1.0,
                        arrived, values, flags)  # fmt: skip
    reset_rows(np.zeros((1, 4)), np.zeros(4), np.zeros((3, 2), np.int64), np.zeros((3, 2)),
               ids, np.zeros((1, 1, 3, 2)), ids, ids, ids.copy(), committed,
               committed.copy())  # fmt: skip
