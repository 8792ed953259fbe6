"""Robust statistics of a repeatability study (SPEC 4), from scipy wherever scipy has them.

- IQM is ``scipy.stats.trim_mean(x, 0.25)``: it cuts ``int(0.25 n)`` scores from each end
  (so for n = 10, two from each end; for n = 7, one), then averages the rest.
- IQR is ``scipy.stats.iqr(x, interpolation="linear")``, numpy's default "linear" percentile
  method (Hyndman & Fan type 7).
- The 5th percentile uses the same linear interpolation.
- Confidence intervals are ``scipy.stats.bootstrap`` (BCa, 95 %, 10 000 resamples, seeded).
  When every run scores the same the distribution is degenerate and BCa returns NaN; the CI
  is then defined as [x, x], the only value the data supports. If BCa fails on a nearly
  degenerate sample, the percentile method is used and the method is reported.
- The probability of improvement P(A > B) is the Mann-Whitney U statistic of A against B
  divided by n_A n_B, which counts ties as one half (Agarwal et al., 2021).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any, TypeAlias

import numpy as np
from scipy import stats

#: run scores: a list or an array
Scores: TypeAlias = Sequence[float] | np.ndarray

CONFIDENCE = 0.95
RESAMPLES = 10_000
LOW_THRESHOLD = 0.8


def iqm(x: Scores) -> float:
    return float(stats.trim_mean(np.asarray(x, dtype=np.float64), 0.25))


def bootstrap_ci(
    x: Scores, statistic: str = "iqm", seed: int = 0, confidence: float = CONFIDENCE
) -> dict[str, Any]:
    """Seeded bootstrap CI of the IQM or the mean, with a defined result for constant data."""
    data = np.asarray(x, dtype=np.float64)
    func = {"iqm": lambda s, axis=-1: stats.trim_mean(s, 0.25, axis=axis), "mean": np.mean}[
        statistic
    ]
    if len(data) == 0:
        return {"low": float("nan"), "high": float("nan"), "method": "empty"}
    if np.all(data == data[0]):
        value = float(data[0])
        return {"low": value, "high": value, "method": "degenerate (all runs equal)"}
    for method in ("BCa", "percentile"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = stats.bootstrap(
                (data,),
                func,
                confidence_level=confidence,
                n_resamples=RESAMPLES,
                method=method,
                rng=np.random.default_rng(seed),
                vectorized=True,
            )
        low, high = float(result.confidence_interval.low), float(result.confidence_interval.high)
        if np.isfinite(low) and np.isfinite(high):
            return {"low": low, "high": high, "method": method}
    return {"low": float("nan"), "high": float("nan"), "method": "failed"}


def probability_of_improvement(a: Scores, b: Scores) -> float:
    """P(a run of A scores higher than a run of B), ties counting one half."""
    xa, xb = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if np.all(xa == xa[0]) and np.all(xb == xb[0]) and xa[0] == xb[0]:
        return 0.5  # scipy refuses identical constant samples; every pair is a tie
    u = stats.mannwhitneyu(xa, xb, alternative="two-sided", method="asymptotic").statistic
    return float(u / (len(xa) * len(xb)))


def summarize(scores: Scores, seed: int = 0, n_tests: int | None = None) -> dict[str, Any]:
    """Every statistic SPEC 4 asks for, from the scores of the runs."""
    x = np.asarray(scores, dtype=np.float64)
    if len(x) == 0:
        raise ValueError("no scores to summarise")
    summary = {
        "runs": len(x),
        "mean": float(np.mean(x)),
        "median": float(np.median(x)),
        "iqm": iqm(x),
        "iqr": float(stats.iqr(x, interpolation="linear")),
        "iqr_interpolation": "linear (numpy default, Hyndman-Fan type 7)",
        "min": float(np.min(x)),
        "max": float(np.max(x)),
        "p05": float(np.percentile(x, 5, method="linear")),
        "below_0_8": int(np.sum(x < LOW_THRESHOLD)),
        "std": float(np.std(x, ddof=1)) if len(x) > 1 else 0.0,
        "iqm_ci95": bootstrap_ci(x, "iqm", seed),
        "mean_ci95": bootstrap_ci(x, "mean", seed),
    }
    if n_tests is not None:
        summary["n_tests"] = n_tests
    return summary


def compare(a: Sequence[float], b: Sequence[float], seed: int = 0) -> dict[str, Any]:
    """Two studies side by side: their statistics, P(A > B) and whether the IQM CIs overlap."""
    sa, sb = summarize(a, seed), summarize(b, seed)
    ca, cb = sa["iqm_ci95"], sb["iqm_ci95"]
    overlap = not (ca["high"] < cb["low"] or cb["high"] < ca["low"])
    return {
        "a": sa,
        "b": sb,
        "probability_of_improvement": probability_of_improvement(a, b),
        "iqm_ci_overlap": overlap,
    }
