"""Fuzzy partitions with sparse firing (SPEC 1).

Each input has K triangular membership functions whose centres are evenly spaced over
[lo, hi], ends included; inputs outside the range are clipped, so the edge MFs are shoulders.
With such a partition at most two adjacent MFs are non-zero per input, so at most 2^n rules
fire. :meth:`FuzzyGrid.fire` computes exactly those, as (index, strength) arrays, without ever
touching the K^n rule table. :func:`dense_firing` is the reference used only in tests.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


class FuzzyGrid:
    """The rule grid over n inputs: rule index = sum_i mf_i * stride_i (C order)."""

    def __init__(self, ranges: Sequence[tuple[float, float]], mfs: Sequence[int] | int):
        n_inputs = len(ranges)
        counts = np.full(n_inputs, mfs) if np.isscalar(mfs) else np.asarray(mfs)
        if counts.shape != (n_inputs,) or (counts < 2).any():
            raise ValueError("every input needs at least 2 membership functions")
        self.lo = np.array([r[0] for r in ranges], dtype=np.float64)
        self.hi = np.array([r[1] for r in ranges], dtype=np.float64)
        if (self.hi <= self.lo).any():
            raise ValueError(f"every input range must have hi > lo, got {list(ranges)}")
        self.counts = counts.astype(np.int64)
        self.n_inputs = n_inputs
        self.n_rules = int(np.prod(self.counts))
        self.strides = np.cumprod(np.r_[self.counts[1:], 1][::-1])[::-1].astype(np.int64)
        self.n_fired = 2**n_inputs
        # corner c of the hypercube takes the upper MF of input i when bit i of c is set
        self._bits = ((np.arange(self.n_fired)[:, None] >> np.arange(n_inputs)) & 1).astype(bool)
        self._scale = (self.counts - 1) / (self.hi - self.lo)
        self._offsets = (self._bits * self.strides).sum(axis=1)  # (2^n,)
        self._top = self.counts - 2
        # strength of corner c is the product over inputs i of column i + n * bit_i(c) of
        # [1 - upper_weight, upper_weight]; laid out (n_inputs, 2^n) for the product below
        self._columns = np.ascontiguousarray((np.arange(n_inputs) + n_inputs * self._bits).T)
        #: the grid as the compiled kernels take it (training.learners.kernels.fire)
        self.kernel_args = (self.lo, self.hi, self._scale, self._top, self.strides, self._offsets)

    def fire(
        self, x: np.ndarray, offsets: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Firing of the 2^n active rules for inputs ``x`` (..., n_inputs).

        Returns ``index`` (..., 2^n) int64 and ``strength`` (..., 2^n) summing to 1.
        ``offsets`` (integers broadcasting against ``index``, from :meth:`corner_offsets`)
        replaces the plain corner offsets, so that callers that index flattened weight tables
        get ``index + their row offset`` without a further call.
        """
        # One numpy call per line, on small arrays: this runs once per control step of every
        # training, so its cost is the number of calls. The arithmetic (clip, shift, scale,
        # and the product over inputs taken in input order) is that of the SPEC formula.
        t = np.maximum(x, self.lo)
        np.minimum(t, self.hi, out=t)
        t -= self.lo
        t *= self._scale
        lower = np.minimum(t.astype(np.int64), self._top)
        upper_weight = t - lower  # membership of the upper MF, in [0, 1]
        index = (lower @ self.strides)[..., None] + (self._offsets if offsets is None else offsets)
        factors = np.concatenate((1.0 - upper_weight, upper_weight), axis=-1)
        corners = factors.take(self._columns, axis=-1)  # (..., n_inputs, 2^n)
        # the product over inputs, in input order: a reduction along a non-last axis multiplies
        # each output element by the factors one input after the other (exactly corner 0, then
        # *= corner 1, ...), in one call
        strength = np.multiply.reduce(corners, axis=-2)
        return index, strength

    def corner_offsets(self, row_offsets: np.ndarray) -> np.ndarray:
        """Offsets for :meth:`fire` that add ``row_offsets`` (rows, 1) to every rule index."""
        return np.asarray(row_offsets, dtype=np.int64) + self._offsets


def memberships(grid: FuzzyGrid, x: np.ndarray) -> list[np.ndarray]:
    """Dense memberships of every MF of every input: list of (..., K_i). Reference only."""
    out = []
    for i in range(grid.n_inputs):
        centres = np.linspace(grid.lo[i], grid.hi[i], grid.counts[i])
        width = centres[1] - centres[0]
        xi = np.clip(x[..., i], grid.lo[i], grid.hi[i])
        out.append(np.maximum(0.0, 1.0 - np.abs(xi[..., None] - centres) / width))
    return out


def dense_firing(grid: FuzzyGrid, x: np.ndarray) -> np.ndarray:
    """phi_l for all K^n rules, (..., n_rules), by the SPEC formula. For tests only."""
    mus = memberships(grid, x)
    prod = mus[0]
    for mu in mus[1:]:
        prod = (prod[..., :, None] * mu[..., None, :]).reshape(*prod.shape[:-1], -1)
    return prod / prod.sum(axis=-1, keepdims=True)
