"""Sparse firing against the dense SPEC formula, partitions of unity, and clipping."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from training.learners.fuzzy import FuzzyGrid, dense_firing, memberships


def scatter(grid: FuzzyGrid, index: np.ndarray, strength: np.ndarray) -> np.ndarray:
    dense = np.zeros((index.shape[0], grid.n_rules))
    np.add.at(dense, (np.arange(index.shape[0])[:, None], index), strength)
    return dense


@pytest.mark.parametrize("mfs", [2, 4, 7, [3, 5, 2]])
def test_sparse_matches_dense_on_random_inputs(mfs):
    n_in = 3
    grid = FuzzyGrid([(-1.0, 2.0), (0.0, 15.0), (-5.0, 5.0)][:n_in], mfs)
    x = np.random.default_rng(1).uniform(-20, 20, size=(500, n_in))
    index, strength = grid.fire(x)
    assert index.shape == (500, 2**n_in)
    np.testing.assert_allclose(scatter(grid, index, strength), dense_firing(grid, x), atol=1e-12)


def test_hallway_grid_has_2401_rules_and_16_fired():
    grid = FuzzyGrid([(0, 15), (-1, 8), (-5, 5), (-1, 8)], 7)
    assert grid.n_rules == 2401
    index, _ = grid.fire(np.array([[3.3, 2.0, -1.0, 0.5]]))
    assert index.shape == (1, 16)
    assert len(set(index[0].tolist())) == 16


def test_memberships_form_a_partition_of_unity():
    grid = FuzzyGrid([(0.0, 10.0)], 6)
    x = np.linspace(-5, 15, 1001)[:, None]
    (mu,) = memberships(grid, x)
    np.testing.assert_allclose(mu.sum(axis=1), 1.0)
    assert (mu >= 0).all()


def test_inputs_outside_the_range_are_clipped_to_the_shoulders():
    grid = FuzzyGrid([(0.0, 10.0), (-1.0, 1.0)], 5)
    inside_index, inside_strength = grid.fire(np.array([[0.0, 1.0]]))
    outside_index, outside_strength = grid.fire(np.array([[-50.0, 7.0]]))
    np.testing.assert_array_equal(
        scatter(grid, inside_index, inside_strength), scatter(grid, outside_index, outside_strength)
    )
    dense = scatter(grid, outside_index, outside_strength)[0]
    assert dense.max() == pytest.approx(1.0)  # only the corner rule (first MF, last MF) fires
    assert int(np.argmax(dense)) == 0 * 5 + 4


def test_centre_of_an_mf_fires_one_rule_fully():
    grid = FuzzyGrid([(0.0, 6.0), (0.0, 6.0)], 4)  # centres 0, 2, 4, 6
    index, strength = grid.fire(np.array([[2.0, 4.0]]))
    dense = scatter(grid, index, strength)[0]
    assert dense[1 * 4 + 2] == pytest.approx(1.0)
    assert np.count_nonzero(dense > 1e-12) == 1


@settings(max_examples=200, deadline=None)
@given(
    x=st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=3, max_size=3),
    mfs=st.integers(2, 9),
)
def test_property_sparse_equals_dense_and_strengths_sum_to_one(x, mfs):
    grid = FuzzyGrid([(-3.0, 3.0), (0.0, 1.0), (10.0, 20.0)], mfs)
    xa = np.array([x])
    index, strength = grid.fire(xa)
    assert np.isfinite(strength).all()
    assert strength.sum() == pytest.approx(1.0, abs=1e-12)
    assert ((index >= 0) & (index < grid.n_rules)).all()
    np.testing.assert_allclose(scatter(grid, index, strength), dense_firing(grid, xa), atol=1e-12)


def test_bad_partitions_are_refused():
    with pytest.raises(ValueError):
        FuzzyGrid([(1.0, 1.0)], 3)
    with pytest.raises(ValueError):
        FuzzyGrid([(0.0, 1.0)], 1)
