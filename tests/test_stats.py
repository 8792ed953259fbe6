"""Statistics against hand-computed values on small arrays."""

from __future__ import annotations

import math

import numpy as np
import pytest

from training.study.stats import bootstrap_ci, compare, iqm, probability_of_improvement, summarize


def test_iqm_even_count_cuts_a_quarter_from_each_end():
    # n = 8: cut 2 from each end -> mean of [3, 4, 5, 6]
    assert iqm([1, 2, 3, 4, 5, 6, 7, 100]) == pytest.approx(4.5)


def test_iqm_odd_count_cuts_int_quarter():
    # n = 7: int(1.75) = 1 from each end -> mean of [2, 3, 4, 5, 6]
    assert iqm([100, 2, 3, 4, 5, 6, -50]) == pytest.approx(4.0)


def test_iqr_and_p05_use_linear_interpolation():
    s = summarize([0.0, 0.25, 0.5, 0.75, 1.0])
    assert s["iqr"] == pytest.approx(0.5)  # 0.75 - 0.25
    assert s["p05"] == pytest.approx(0.05)  # 0 + 0.2 * (0.25 - 0)
    assert s["median"] == 0.5 and s["mean"] == 0.5 and s["min"] == 0.0
    assert s["below_0_8"] == 4


def test_all_equal_scores_give_a_defined_ci():
    s = summarize([0.9] * 20)
    for key in ("iqm_ci95", "mean_ci95"):
        assert s[key]["low"] == 0.9 and s[key]["high"] == 0.9
        assert "degenerate" in s[key]["method"]
    assert not any(isinstance(v, float) and math.isnan(v) for v in s.values())


def test_bootstrap_ci_is_seeded_and_brackets_the_iqm():
    x = np.random.default_rng(0).uniform(0.5, 1.0, 40)
    a = bootstrap_ci(x, "iqm", seed=3)
    b = bootstrap_ci(x, "iqm", seed=3)
    assert a == b
    assert a["low"] < iqm(x) < a["high"]


def test_probability_of_improvement_known_values():
    assert probability_of_improvement([2, 3], [0, 1]) == 1.0
    assert probability_of_improvement([0, 1], [2, 3]) == 0.0
    # pairs: (1 vs 1) tie -> 0.5, (1 vs 2) loss, (3 vs 1) win, (3 vs 2) win: (0.5 + 2) / 4
    assert probability_of_improvement([1, 3], [1, 2]) == pytest.approx(0.625)
    assert probability_of_improvement([1, 1], [1, 1]) == 0.5


def test_compare_reports_overlap():
    low, high = [0.1, 0.2, 0.15, 0.12] * 5, [0.9, 0.95, 0.92, 0.97] * 5
    result = compare(high, low)
    assert result["probability_of_improvement"] == 1.0
    assert result["iqm_ci_overlap"] is False
