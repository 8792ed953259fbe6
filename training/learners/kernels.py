"""Compiled kernels of the fuzzy learners: firing, reads, exploration and the TD updates.

Why: at the GA's small batches a control step is a few dozen numpy calls on arrays of a few
dozen numbers, each costing microseconds of call overhead (docs/performance.md). These numba
kernels (nopython, no ``fastmath``) do the same arithmetic in one call each, so a flat control
step makes three compiled calls where the numpy path makes about twenty.

Bit-identity with the numpy reference (:mod:`training.learners.fuzzy`, :mod:`.facl`,
:mod:`.hierarchical`) is by construction:

- every elementwise expression is evaluated in the numpy path's order (``a + b * c - d`` as
  ``(a + b * c) - d``, ``beta * delta * e`` as ``(beta * delta) * e``);
- a sum over the fired rules is numpy's own pairwise summation of a contiguous row (eight
  accumulators in blocks of up to 128 elements, a longer row, a power of two of them, halved;
  the identity 0.0 added first), which is what ``np.add.reduce(..., axis=-1)`` does on the
  C-ordered rows the numpy path builds (:func:`_weighted_sum`);
- the firing product runs over the inputs in input order, as ``np.multiply.reduce`` does;
- updates into a shared learner (:class:`~training.learners.hierarchical.SlotFACL`) are applied
  slot after slot, rule after rule, as ``np.add.at`` applies them.

``tests/test_kernels.py`` checks each kernel against the numpy path on random inputs, bit for
bit. One deliberate difference: a NaN input fires rule 0 of its grid with NaN strengths (the
TD error then turns NaN and :func:`~training.learners.facl.check_finite` stops the training),
where the numpy path would index with a garbage integer and raise ``IndexError``.

The compiled code is cached on disk in a user cache folder, never in the repository
(:mod:`altruism_mj.kernels`, which also holds the compile options every kernel shares).
"""

from __future__ import annotations

import math
import time

import numpy as np

from altruism_mj.kernels import inlined_kernel, kernel

#: the most fired rules a compiled weighted sum adds (2^11: a grid of 11 inputs, far more
#: rules than fit in memory at five membership functions an input)
MAX_FIRED = 2048


@inlined_kernel
def _weighted_sum(table: np.ndarray, flat: np.ndarray, strength: np.ndarray, row: int) -> float:
    """``np.add.reduce(table[flat[row]] * strength[row])``: the fired rules' weighted sum.

    numpy's pairwise summation of the products, each product formed
    where the summation reads it: the same additions in the same order without an array of
    the products. Why: allocating that array for every row cost more than the arithmetic at
    the hallway's 16 fired rules, and an allocation anywhere in this inlined helper, even in a
    branch never taken, keeps numba from pruning the reference counts of the row views.
    """
    n = flat.shape[1]
    if n > 128:
        return 0.0 + _long_sum(table, flat[row], strength[row], n)
    fr, sr = flat[row], strength[row]  # 1-d views: indexed without the row's stride
    return 0.0 + _product_block(table, fr, sr, 0, n)  # add.reduce's identity, 0.0, first


@inlined_kernel
def _product_block(table: np.ndarray, fr: np.ndarray, sr: np.ndarray, start: int, n: int) -> float:
    """numpy's pairwise sum of a block of at most 128 products ``table[fr[c]] * sr[c]``, c in
    [start, start + n): below 8 one after the other, else eight accumulators over the multiples
    of 8 then the rest."""
    if n < 8:
        res = 0.0
        for c in range(start, start + n):
            res += table[fr[c]] * sr[c]
        return res
    k = start
    r0, r1 = table[fr[k]] * sr[k], table[fr[k + 1]] * sr[k + 1]
    r2, r3 = table[fr[k + 2]] * sr[k + 2], table[fr[k + 3]] * sr[k + 3]
    r4, r5 = table[fr[k + 4]] * sr[k + 4], table[fr[k + 5]] * sr[k + 5]
    r6, r7 = table[fr[k + 6]] * sr[k + 6], table[fr[k + 7]] * sr[k + 7]
    k, whole = start + 8, start + n - (n % 8)
    while k < whole:
        r0 += table[fr[k]] * sr[k]
        r1 += table[fr[k + 1]] * sr[k + 1]
        r2 += table[fr[k + 2]] * sr[k + 2]
        r3 += table[fr[k + 3]] * sr[k + 3]
        r4 += table[fr[k + 4]] * sr[k + 4]
        r5 += table[fr[k + 5]] * sr[k + 5]
        r6 += table[fr[k + 6]] * sr[k + 6]
        r7 += table[fr[k + 7]] * sr[k + 7]
        k += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while k < start + n:
        res += table[fr[k]] * sr[k]
        k += 1
    return res


@kernel
def _long_sum(table: np.ndarray, fr: np.ndarray, sr: np.ndarray, n: int) -> float:
    """numpy's pairwise sum of ``n`` = 128 * 2^j products, 256 <= n <= :data:`MAX_FIRED`.

    numpy halves a sum of more than 128 elements (the first half a multiple of 8) until the
    parts are blocks of at most 128; a power of two halves evenly, so the sum is a balanced
    tree over blocks of exactly 128. The blocks are added here in order, with one pending
    partial sum a level (a binary counter): one loop, one block inlined, no recursion (numba
    cannot cache it). Why not every width: a grid fires 2^n corners, and the general
    halving, one function a level, cost seconds of compile time.
    """
    blocks = n // 128
    if n % 128 or blocks & (blocks - 1) or n > MAX_FIRED:
        raise ValueError(
            "a compiled weighted sum of more than 128 rules adds a power of two of them (a "
            "grid's 2^n fired corners), at most MAX_FIRED (2048)"
        )
    # pending[k]: the sum of the last 2^k blocks, waiting for its right half; 2048 products
    # are 16 blocks, 4 levels, and the last block's sum climbs to level 4. A separate
    # kernel, not inlined, so this array costs no reference-count pruning in the callers
    pending = np.empty(5)
    total = 0.0
    for j in range(blocks):
        total = _product_block(table, fr, sr, 128 * j, 128)
        level = 0
        while (j >> level) & 1:  # a right half: added to its left, one level up
            total = pending[level] + total
            level += 1
        pending[level] = total
    return total


@kernel
def fire(
    x: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    scale: np.ndarray,
    top: np.ndarray,
    strides: np.ndarray,
    corner: np.ndarray,
    row_offset: np.ndarray,
    row_scale: int,
    index: np.ndarray,
    strength: np.ndarray,
) -> None:
    """:meth:`FuzzyGrid.fire` of ``x`` (rows, n) into ``index`` and ``strength`` (rows, 2^n).

    Row r's indices are offset by ``row_offset[r] * row_scale`` (its learner's first rule in a
    flat weight table; ``row_scale`` 0 for plain rule indices).
    """
    rows, n = x.shape
    n_fired = corner.shape[0]
    if n_fired != 1 << n or strength.shape[1] < n_fired or index.shape[1] < n_fired:
        raise ValueError("fire: n inputs fire 2^n corners into rows of at least 2^n")
    for r in range(rows):
        xr, out, fired = x[r], strength[r], index[r]  # 1-d views
        base = row_offset[r] * row_scale
        half = 1  # the corners of inputs 0..i-1 are out[:half]
        for i in range(n):
            t = xr[i]
            if t < lo[i]:  # np.maximum then np.minimum: NaN passes, ties keep t
                t = lo[i]
            if t > hi[i]:
                t = hi[i]
            t = (t - lo[i]) * scale[i]
            # NaN: rule 0 with NaN strengths (see the module docstring)
            k = 0 if t != t else min(np.int64(t), top[i])
            u = t - k
            base += k * strides[i]
            # corner c's strength is the product over the inputs in input order, input i's
            # factor u where bit i of c is set and 1 - u where not: doubling the corners
            # input by input forms each product in that order, without a branch per factor
            if i == 0:
                out[0], out[1] = 1.0 - u, u
            else:
                for c in range(half):
                    f = out[c]
                    out[c + half] = f * u
                    out[c] = f * (1.0 - u)
            half *= 2
        for c in range(n_fired):
            fired[c] = base + corner[c]


@inlined_kernel
def read(
    table: np.ndarray,
    flat: np.ndarray,
    strength: np.ndarray,
    lo: float,
    hi: float,
    clip: bool,
    out: np.ndarray,
) -> None:
    """``out[r] = sum_c table[flat[r, c]] * strength[r, c]``, clipped to [lo, hi] if ``clip``.

    Inlined into the kernels that call it: called as a kernel with a constant ``clip``, numba
    would compile it once more for each constant (a second of compile time each)."""
    for r in range(flat.shape[0]):
        u = _weighted_sum(table, flat, strength, r)
        if clip:
            u = _clip(u, lo, hi)
        out[r] = u


@inlined_kernel
def _clip(u: float, lo: float, hi: float) -> float:
    """``np.minimum(np.maximum(u, lo), hi)`` (NaN passes)."""
    if u < lo:
        u = lo
    if u > hi:
        u = hi
    return u


@kernel
def explore(
    u: np.ndarray,
    sigma: np.ndarray,
    learner: np.ndarray,
    noise: np.ndarray,
    lo: float,
    hi: float,
    clip_exploration: bool,
    taken: np.ndarray,
    exploration: np.ndarray,
) -> None:
    """u' = clip(u + sigma N(0, 1)) with each row's learner's sigma, and the actor update's
    exploration term: u' - u, or the noise sigma N(0, 1) with ``clip_exploration`` off."""
    for r in range(u.shape[0]):
        drawn = sigma[learner[r]] * noise[r]
        t = _clip(u[r] + drawn, lo, hi)
        taken[r] = t
        exploration[r] = t - u[r] if clip_exploration else drawn


@kernel
def act_explore(
    tables: np.ndarray,
    flat: np.ndarray,
    strength: np.ndarray,
    sigma: np.ndarray,
    noise: np.ndarray,
    lo: float,
    hi: float,
    clip_exploration: bool,
    value: np.ndarray,
    taken: np.ndarray,
    exploration: np.ndarray,
) -> None:
    """:meth:`FACL.act` then :meth:`FACL.explore` and :meth:`FACL.exploration`, for one learner
    per row; ``tables`` is the (2, n_learners * n_rules) actor and critic."""
    actor, critic = tables[0], tables[1]
    for r in range(flat.shape[0]):
        u = _clip(_weighted_sum(actor, flat, strength, r), lo, hi)
        value[r] = _weighted_sum(critic, flat, strength, r)
        drawn = sigma[r] * noise[r]
        t = _clip(u + drawn, lo, hi)
        taken[r] = t
        exploration[r] = t - u if clip_exploration else drawn


@kernel
def learn(
    tables: np.ndarray,
    flat: np.ndarray,
    strength: np.ndarray,
    value: np.ndarray,
    reward: np.ndarray,
    gamma: np.ndarray,
    value_next: np.ndarray,
    exploration: np.ndarray,
    alpha: float,
    beta: float,
    learning: np.ndarray,
    masked: bool,
    delta: np.ndarray,
) -> None:
    """:meth:`FACL.learn`: one TD step per learner (row), in place; ``learning`` is read only
    when ``masked`` (a learner outside it gets delta 0 and an unchanged table)."""
    actor, critic = tables[0], tables[1]
    for r in range(flat.shape[0]):
        d = reward[r] + gamma[r] * value_next[r] - value[r]
        if masked and not learning[r]:
            d = 0.0
        delta[r] = d
        step_actor = beta * d * exploration[r]
        step_critic = alpha * d
        fired, sr = flat[r], strength[r]  # 1-d views
        for c in range(fired.shape[0]):
            i = fired[c]
            actor[i] = actor[i] + step_actor * sr[c]
            critic[i] = critic[i] + step_critic * sr[c]


@kernel
def fire_read(
    x: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    scale: np.ndarray,
    top: np.ndarray,
    strides: np.ndarray,
    corner: np.ndarray,
    row_offset: np.ndarray,
    row_scale: int,
    table: np.ndarray,
    index: np.ndarray,
    strength: np.ndarray,
    value: np.ndarray,
) -> None:
    """:func:`fire` then :func:`read` of ``table`` (no clip) at the fired rules: the firing of
    the next state and its value V(s') in one call."""
    fire(x, lo, hi, scale, top, strides, corner, row_offset, row_scale, index, strength)
    read(table, index, strength, 0.0, 0.0, False, value)


@kernel
def learn_act(
    x: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    scale: np.ndarray,
    top: np.ndarray,
    strides: np.ndarray,
    corner: np.ndarray,
    learners: np.ndarray,
    n_rules: int,
    tables: np.ndarray,
    flat: np.ndarray,
    strength: np.ndarray,
    value: np.ndarray,
    exploration: np.ndarray,
    reward: np.ndarray,
    gamma: np.ndarray,
    terminated: np.ndarray,
    agents: int,
    finished: np.ndarray,
    own_finish: bool,
    learning: np.ndarray,
    masked: bool,
    alpha: float,
    beta: float,
    sigma: np.ndarray,
    noise: np.ndarray,
    out_lo: float,
    out_hi: float,
    clip_exploration: bool,
    taken: np.ndarray,
    delta: np.ndarray,
) -> int:
    """A flat trainer's whole learner part of one control step, one learner (``learners[r]``,
    the ``arange``) per row: :func:`fire_read` of the next state ``x``, the TD step of
    :func:`learn`, then :func:`act_explore` of the next state with the updated tables. The
    transition is terminal (V(s') = 0) where its game is ``terminated`` (n_envs,; learner r
    plays game r // agents) or, with ``own_finish``, where its agent has ``finished``.

    ``flat``, ``strength``, ``value`` (V(s)) and ``exploration`` hold the transition's state on
    entry and the next state's on return, so the next call continues from them; ``taken`` is
    the next action. The same three kernels as the trainer's reference loop, in its order.
    Returns 0, or 1 when a TD error or an action is not finite (the caller says which).
    """
    rows, n_fired = x.shape[0], corner.shape[0]
    next_flat = np.empty((rows, n_fired), dtype=np.int64)
    next_strength = np.empty((rows, n_fired))
    value_next = np.empty(rows)
    fire_read(x, lo, hi, scale, top, strides, corner, learners, n_rules, tables[1],
              next_flat, next_strength, value_next)  # fmt: skip
    for r in range(rows):
        if terminated[r // agents] or (own_finish and finished[r]):
            value_next[r] = 0.0
    learn(tables, flat, strength, value, reward, gamma, value_next, exploration, alpha, beta,
          learning, masked, delta)  # fmt: skip
    flat[:] = next_flat
    strength[:] = next_strength
    act_explore(tables, flat, strength, sigma, noise, out_lo, out_hi, clip_exploration,
                value, taken, exploration)  # fmt: skip
    for r in range(rows):
        if not (math.isfinite(delta[r]) and math.isfinite(taken[r])):
            return 1
    return 0


@kernel
def restart(
    x: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    scale: np.ndarray,
    top: np.ndarray,
    strides: np.ndarray,
    corner: np.ndarray,
    rows: np.ndarray,
    n_rules: int,
    tables: np.ndarray,
    sigma: np.ndarray,
    noise: np.ndarray,
    out_lo: float,
    out_hi: float,
    clip_exploration: bool,
    flat: np.ndarray,
    strength: np.ndarray,
    value: np.ndarray,
    exploration: np.ndarray,
    taken: np.ndarray,
) -> None:
    """Learners ``rows`` start a new game at their rows of ``x`` (every learner's inputs):
    :func:`fire` and :func:`act_explore` of those rows, written into their rows of ``flat``,
    ``strength``, ``value``, ``exploration`` and ``taken`` (``sigma`` and ``noise``: every
    learner's)."""
    k, n_fired = len(rows), corner.shape[0]
    index = np.empty((k, n_fired), dtype=np.int64)
    s = np.empty((k, n_fired))
    fire(x[rows], lo, hi, scale, top, strides, corner, rows, n_rules, index, s)
    v, t, e = np.empty(k), np.empty(k), np.empty(k)
    act_explore(tables, index, s, sigma[rows], noise[rows], out_lo, out_hi, clip_exploration,
                v, t, e)  # fmt: skip
    for j in range(k):
        flat[rows[j]] = index[j]
        strength[rows[j]] = s[j]
    value[rows], taken[rows], exploration[rows] = v, t, e


@kernel
def slot_update(
    actor: np.ndarray,
    critic: np.ndarray,
    flat: np.ndarray,
    strength: np.ndarray,
    reward: np.ndarray,
    gamma: np.ndarray,
    learner: np.ndarray,
    value_next: np.ndarray,
    exploration: np.ndarray,
    alpha: float,
    beta: float,
    delta: np.ndarray,
) -> None:
    """:meth:`SlotFACL.update`: every delta from the weights before the call, then the updates
    summed into shared learners slot by slot, as ``np.add.at`` does."""
    slots = flat.shape[0]
    for s in range(slots):
        value = _weighted_sum(critic, flat, strength, s)
        delta[s] = reward[s] + gamma[learner[s]] * value_next[s] - value
    for s in range(slots):
        step = alpha * delta[s]
        for c in range(flat.shape[1]):
            i = flat[s, c]
            critic[i] = critic[i] + step * strength[s, c]
    for s in range(slots):
        step = beta * delta[s] * exploration[s]
        for c in range(flat.shape[1]):
            i = flat[s, c]
            actor[i] = actor[i] + step * strength[s, c]


@kernel
def heading(
    xy: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    scale: np.ndarray,
    top: np.ndarray,
    strides: np.ndarray,
    corner: np.ndarray,
    rows: np.ndarray,
    n_rules: int,
    actor: np.ndarray,
    centre: np.ndarray,
    limit: float,
    out: np.ndarray,
) -> None:
    """:meth:`LowLevelPolicies.heading`: fire ``xy`` (n, 2), read LLP ``rows[k]``'s actor
    (flattened, n_llp * n_rules), clip to +-``limit``, add its centre."""
    n, n_fired = xy.shape[0], corner.shape[0]
    index = np.empty((n, n_fired), dtype=np.int64)
    strength = np.empty((n, n_fired))
    fire(xy, lo, hi, scale, top, strides, corner, rows, n_rules, index, strength)
    for k in range(n):
        u = _clip(_weighted_sum(actor, index, strength, k), -limit, limit)
        out[k] = u + centre[rows[k]]


@kernel
def headings(
    xy: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    scale: np.ndarray,
    top: np.ndarray,
    strides: np.ndarray,
    corner: np.ndarray,
    which: np.ndarray,
    actor: np.ndarray,
    centre: np.ndarray,
    limit: float,
    out: np.ndarray,
) -> None:
    """:func:`heading` of LLPs ``which`` (...) at ``xy`` (..., 2) into ``out`` (like
    ``which``), the actor as its table (n_llp, n_rules); every array C-ordered.

    Why: the trainer's control step then passes its arrays as they are, where flattening them
    for :func:`heading` took five numpy calls a step."""
    heading(xy.reshape(-1, 2), lo, hi, scale, top, strides, corner, which.reshape(-1),
            actor.shape[1], actor.reshape(-1), centre, limit, out.reshape(-1))  # fmt: skip


@inlined_kernel
def _slots_where(mask: np.ndarray, also: np.ndarray) -> np.ndarray:
    """The slots (ascending) where both ``mask`` and ``also`` hold: ``np.flatnonzero(mask &
    also)``; pass one mask twice for one mask's slots."""
    k = 0
    for s in range(mask.shape[0]):
        if mask[s] and also[s]:
            k += 1
    slots = np.empty(k, dtype=np.int64)
    j = 0
    for s in range(mask.shape[0]):
        if mask[s] and also[s]:
            slots[j] = s
            j += 1
    return slots


@inlined_kernel
def _close_ranked(
    slots: np.ndarray,
    new_flat: np.ndarray,
    new_strength: np.ndarray,
    terminal: bool,
    learner: np.ndarray,
    rank: np.ndarray,
    ranked: bool,
    actor: np.ndarray,
    critic: np.ndarray,
    gamma: np.ndarray,
    alpha: float,
    beta: float,
    flat: np.ndarray,
    strength: np.ndarray,
    exploration: np.ndarray,
    pending: np.ndarray,
    collected: np.ndarray,
    failed_values: np.ndarray,
    failed_slots: np.ndarray,
) -> int:
    """Close the open decisions (``pending``) among ``slots`` with one TD step each
    (:func:`slot_update`): towards V of the new states (row j of ``new_flat`` and
    ``new_strength`` for ``slots[j]``, read from the critic the ranks before left) or, with
    ``terminal``, towards 0; with ``ranked``, rank by rank of ``rank``, lowest first, as
    :meth:`HighLevelPolicy._td <training.learners.hierarchical.HighLevelPolicy._td>` does.

    Returns 0, or the m > 0 TD errors of a rank that were not finite (their values and
    slots in ``failed_values[:m]`` and ``failed_slots[:m]``; the later ranks are not updated,
    as the numpy path raises there)."""
    k, n_fired = slots.shape[0], flat.shape[1]
    lowest, highest = 0, 0
    if ranked:
        first = True
        for j in range(k):
            if pending[slots[j]]:
                r = rank[slots[j]]
                if first or r < lowest:
                    lowest = r
                if first or r > highest:
                    highest = r
                first = False
    for r in range(lowest, highest + 1):
        m = 0
        for j in range(k):
            if pending[slots[j]] and (not ranked or rank[slots[j]] == r):
                m += 1
        if m == 0:
            continue
        group = np.empty(m, dtype=np.int64)  # indices into slots
        m = 0
        for j in range(k):
            if pending[slots[j]] and (not ranked or rank[slots[j]] == r):
                group[m] = j
                m += 1
        old_flat = np.empty((m, n_fired), dtype=np.int64)
        old_strength = np.empty((m, n_fired))
        reward, value_next = np.empty(m), np.empty(m)
        taken_before, group_learner = np.empty(m), np.empty(m, dtype=np.int64)
        for g in range(m):
            c = slots[group[g]]
            for f in range(n_fired):
                old_flat[g, f] = flat[c, f]
                old_strength[g, f] = strength[c, f]
            reward[g] = collected[c]
            taken_before[g] = exploration[c]
            group_learner[g] = learner[c]
            if terminal:
                value_next[g] = 0.0
            else:
                value_next[g] = _weighted_sum(critic, new_flat, new_strength, group[g])
        delta = np.empty(m)
        slot_update(
            actor, critic, old_flat, old_strength, reward, gamma, group_learner, value_next,
            taken_before, alpha, beta, delta,
        )  # fmt: skip
        bad = 0
        for g in range(m):
            if not math.isfinite(delta[g]):
                failed_values[bad] = delta[g]
                failed_slots[bad] = slots[group[g]]
                bad += 1
        if bad:
            return bad
        if not ranked:
            break
    return 0


@kernel
def finish(
    ending: np.ndarray,
    learner: np.ndarray,
    rank: np.ndarray,
    ranked: bool,
    actor: np.ndarray,
    critic: np.ndarray,
    gamma: np.ndarray,
    alpha: float,
    beta: float,
    flat: np.ndarray,
    strength: np.ndarray,
    exploration: np.ndarray,
    pending: np.ndarray,
    collected: np.ndarray,
    failed_values: np.ndarray,
    failed_slots: np.ndarray,
) -> int:
    """:meth:`HighLevelPolicy.finish <training.learners.hierarchical.HighLevelPolicy.finish>`
    in one call: the terminal TD step (V(s') = 0) of every slot in ``ending`` with a decision
    open, rank by rank as :func:`decide` closes them, then the ending slots' bookkeeping.

    Why: a stag hunt's game ends in about every other control step of a batch, and the numpy
    path's rank groups were some fifteen calls each time. Returns the number of decisions
    closed, or -(1 + m) when m TD errors were not finite (``failed_values[:m]`` and
    ``failed_slots[:m]``; nothing after the check is written)."""
    n_slots = ending.shape[0]
    slots = _slots_where(ending, pending)
    k = slots.shape[0]
    bad = _close_ranked(slots, flat, strength, True, learner, rank, ranked, actor, critic,
                        gamma, alpha, beta, flat, strength, exploration, pending, collected,
                        failed_values, failed_slots)  # fmt: skip
    if bad:
        return -1 - bad
    for s in range(n_slots):
        if ending[s]:
            pending[s] = False
            collected[s] = 0.0
    return k


@kernel
def decide(
    obs: np.ndarray,
    deciding: np.ndarray,
    noise: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    scale: np.ndarray,
    top: np.ndarray,
    strides: np.ndarray,
    corner: np.ndarray,
    learner: np.ndarray,
    n_rules: int,
    actor: np.ndarray,
    critic: np.ndarray,
    gamma: np.ndarray,
    sigma: np.ndarray,
    alpha: float,
    beta: float,
    out_lo: float,
    out_hi: float,
    clip_exploration: bool,
    rank: np.ndarray,
    ranked: bool,
    flat: np.ndarray,
    strength: np.ndarray,
    exploration: np.ndarray,
    pending: np.ndarray,
    collected: np.ndarray,
    output: np.ndarray,
    failed_values: np.ndarray,
    failed_slots: np.ndarray,
) -> int:
    """:meth:`HighLevelPolicy.decide <training.learners.hierarchical.HighLevelPolicy.decide>`
    (learning, with ``noise``) in one call: fire the deciding slots' ``obs``, close their open
    decisions with TD steps towards the new states (:func:`slot_update`; with ``ranked``, rank
    by rank of ``rank``, each rank from the weights the ranks before it left), read and
    explore the new outputs from the updated actor, and write the slots' bookkeeping.

    Returns the number of deciding slots, or -(1 + m) when m TD errors (``what`` "TD error",
    returned -1 - m) or, as -(1 + m) - n_slots, m outputs were not finite: their values and
    slots are then in ``failed_values[:m]`` and ``failed_slots[:m]``, for the caller's error,
    and nothing after the check is written (as the numpy path raises there).
    """
    n_slots = deciding.shape[0]
    n_in, n_fired = obs.shape[1], corner.shape[0]
    slots = _slots_where(deciding, deciding)
    k = slots.shape[0]
    x = np.empty((k, n_in))
    rows = np.empty(k, dtype=np.int64)
    for j in range(k):
        rows[j] = learner[slots[j]]
        for i in range(n_in):
            x[j, i] = obs[slots[j], i]
    new_flat = np.empty((k, n_fired), dtype=np.int64)
    new_strength = np.empty((k, n_fired))
    fire(x, lo, hi, scale, top, strides, corner, rows, n_rules, new_flat, new_strength)

    # the open decisions of the deciding slots, closed rank by rank (one rank: synchronous)
    bad = _close_ranked(slots, new_flat, new_strength, False, learner, rank, ranked, actor,
                        critic, gamma, alpha, beta, flat, strength, exploration, pending,
                        collected, failed_values, failed_slots)  # fmt: skip
    if bad:
        return -1 - bad

    u = np.empty(k)
    read(actor, new_flat, new_strength, out_lo, out_hi, True, u)
    noise_k = np.empty(k)
    for j in range(k):
        noise_k[j] = noise[slots[j]]
    taken, explored = np.empty(k), np.empty(k)
    explore(u, sigma, rows, noise_k, out_lo, out_hi, clip_exploration, taken, explored)
    bad = 0
    for j in range(k):
        if not math.isfinite(taken[j]):
            failed_values[bad] = taken[j]
            failed_slots[bad] = slots[j]
            bad += 1
    if bad:
        return -1 - bad - n_slots
    for j in range(k):
        c = slots[j]
        for f in range(n_fired):
            flat[c, f] = new_flat[j, f]
            strength[c, f] = new_strength[j, f]
        exploration[c] = explored[j]
        pending[c] = True
        collected[c] = 0.0
        output[c] = taken[j]
    return k


def compile_all() -> float:
    """Compile (or load from the disk cache) every kernel for its float64/int64 signature by
    calling it once on tiny inputs; returns the seconds it took. The bench reports it."""
    start = time.perf_counter()
    # one learner of one input: two fired corners, every index 0
    f, i, c = np.zeros(1), np.zeros(1, dtype=np.int64), np.zeros(2, dtype=np.int64)
    f2, i2 = np.zeros((1, 2)), np.zeros((1, 2), dtype=np.int64)
    x = np.zeros((1, 1))
    b = np.zeros(1, dtype=np.bool_)
    tables = np.zeros((2, 1))
    fire(x, f, f, f, i, i, c, i, 0, i2, f2)
    read(f, i2, f2, 0.0, 0.0, False, f)
    explore(f, f, i, f, 0.0, 0.0, True, f, f)
    act_explore(tables, i2, f2, f, f, 0.0, 0.0, True, f, f, f)
    learn(tables, i2, f2, f, f, f, f, f, 0.0, 0.0, b, False, f)
    fire_read(x, f, f, f, i, i, c, i, 0, f, i2, f2, f)
    slot_update(f, f, i2, f2, f, f, i, f, f, 0.0, 0.0, f)
    learn_act(x, f, f, f, i, i, c, i, 0, tables, i2, f2, f, f, f, f, b, 1, b, False, b, False,
              0.0, 0.0, f, f, 0.0, 0.0, True, f, f)  # fmt: skip
    restart(x, f, f, f, i, i, c, i, 0, tables, f, f, 0.0, 0.0, True, i2, f2, f, f, f)
    heading(x, f, f, f, i, i, c, i, 0, f, f, 0.0, f)
    # the trainer's headings: a grid of two inputs (x, y), its four fired corners
    f_xy, i_xy = np.zeros(2), np.zeros(2, dtype=np.int64)
    rows, one = np.zeros((1, 1), dtype=np.int64), np.zeros((1, 1))
    headings(np.zeros((1, 1, 2)), f_xy, f_xy, f_xy, i_xy, i_xy, np.zeros(4, dtype=np.int64), rows,
             one, f, 0.0, one.copy())  # fmt: skip
    decide(x, b, f, f, f, f, i, i, c, i, 0, f, f, f, f, 0.0, 0.0, 0.0, 0.0, True, i, False,
           i2, f2, f, b, f, f, f, i)  # fmt: skip
    finish(b, i, i, False, f, f, f, 0.0, 0.0, i2, f2, f, b, f, f, i)
    return time.perf_counter() - start
