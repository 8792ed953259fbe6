"""FACL updates against hand-computed numbers (SPEC 1)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from training.learners.facl import FACL
from training.learners.fuzzy import FuzzyGrid


def make(n_learners=2, gamma=0.9, sigma=0.5):
    grid = FuzzyGrid([(0.0, 2.0), (0.0, 2.0)], 3)  # centres 0, 1, 2 on each input; 9 rules
    return grid, FACL(
        grid, n_learners, gamma=gamma, sigma=sigma, alpha=0.1, beta=0.05, output_limits=(-3.0, 3.0)
    )


def test_one_update_matches_hand_computed_numbers():
    grid, facl = make(n_learners=1)
    facl.critic[0] = np.arange(9, dtype=float)  # z_l = l
    facl.actor[0] = 0.5
    # s = (0.5, 1.0): MF memberships input0 {0: 0.5, 1: 0.5}, input1 {1: 1.0}
    index, strength = grid.fire(np.array([[0.5, 1.0]]))
    flat = facl.flat_index(index)
    # rules fired with phi > 0: (0,1) -> 1 and (1,1) -> 4, each 0.5
    v_s = 0.5 * 1 + 0.5 * 4
    assert facl.value(flat, strength)[0] == pytest.approx(v_s)
    u = facl.actor_output(flat, strength)[0]
    assert u == pytest.approx(0.5)
    reward, v_next, u_taken = 1.0, 3.0, 0.9
    delta = facl.update(
        flat, strength, np.array([reward]), np.array([v_next]), np.array([u_taken - u])
    )[0]
    assert delta == pytest.approx(1.0 + 0.9 * 3.0 - v_s)
    expected_critic = np.arange(9, dtype=float)
    expected_critic[[1, 4]] += 0.1 * delta * 0.5
    expected_actor = np.full(9, 0.5)
    expected_actor[[1, 4]] += 0.05 * delta * 0.5 * (u_taken - u)
    np.testing.assert_allclose(facl.critic[0], expected_critic)
    np.testing.assert_allclose(facl.actor[0], expected_actor)


def test_rules_that_did_not_fire_do_not_change_and_learners_are_independent():
    grid, facl = make(n_learners=3)
    rng = np.random.default_rng(0)
    facl.critic[:] = rng.normal(size=facl.critic.shape)
    facl.actor[:] = rng.normal(size=facl.actor.shape)
    before_c, before_a = facl.critic.copy(), facl.actor.copy()
    x = rng.uniform(0, 2, size=(3, 2))
    index, strength = grid.fire(x)
    flat = facl.flat_index(index)
    facl.update(
        flat,
        strength,
        np.ones(3),
        np.zeros(3),
        np.full(3, 0.3),
        learning=np.array([True, False, True]),
    )
    fired = np.zeros_like(before_c, dtype=bool)
    for r in range(3):
        fired[r, index[r][strength[r] > 0]] = True
    assert (facl.critic[~fired] == before_c[~fired]).all()
    assert (facl.actor[~fired] == before_a[~fired]).all()
    assert (facl.critic[1] == before_c[1]).all()  # masked learner untouched
    assert (facl.critic[0] != before_c[0]).any()


def test_terminal_transition_uses_zero_next_value():
    grid, facl = make(n_learners=1, gamma=0.99)
    index, strength = grid.fire(np.array([[1.0, 1.0]]))
    flat = facl.flat_index(index)
    delta = facl.update(flat, strength, np.array([15.0]), np.array([0.0]), np.array([0.0]))
    assert delta[0] == pytest.approx(15.0)
    assert facl.critic[0, 4] == pytest.approx(0.1 * 15.0)


def test_each_learner_uses_its_own_gamma_and_sigma():
    grid, facl = make(n_learners=2, gamma=np.array([0.0, 1.0]), sigma=np.array([0.0, 2.0]))
    index, strength = grid.fire(np.array([[1.0, 1.0], [1.0, 1.0]]))
    flat = facl.flat_index(index)
    delta = facl.update(flat, strength, np.zeros(2), np.array([5.0, 5.0]), np.zeros(2))
    np.testing.assert_allclose(delta, [0.0, 5.0])
    explored = facl.explore(np.zeros(2), np.array([1.0, 1.0]))
    np.testing.assert_allclose(explored, [0.0, 2.0])


def test_outputs_are_clipped_to_the_limits():
    grid, facl = make(n_learners=1)
    facl.actor[:] = 10.0
    index, strength = grid.fire(np.array([[0.3, 1.7]]))
    flat = facl.flat_index(index)
    assert facl.actor_output(flat, strength)[0] == 3.0
    assert facl.explore(np.array([3.0]), np.array([5.0]))[0] == 3.0


@settings(max_examples=100, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    reward_scale=st.floats(0.0, 100.0),
    gamma=st.floats(0.0, 1.0),
    sigma=st.floats(0.0, 2.0),
)
def test_property_weights_stay_finite_and_bounded_updates(seed, reward_scale, gamma, sigma):
    """Hundreds of updates with arbitrary bounded rewards never produce NaN or Inf."""
    grid, facl = make(n_learners=4, gamma=gamma, sigma=sigma)
    rng = np.random.default_rng(seed)
    for _ in range(300):
        x = rng.uniform(-1.0, 3.0, size=(4, 2))  # partly outside the range: clipped
        index, strength = grid.fire(x)
        flat = facl.flat_index(index)
        u = facl.actor_output(flat, strength)
        u_taken = facl.explore(u, rng.standard_normal(4))
        next_index, next_strength = grid.fire(np.clip(x + rng.normal(0, 0.1, (4, 2)), -1, 3))
        v_next = facl.value(facl.flat_index(next_index), next_strength)
        reward = rng.uniform(-reward_scale, reward_scale, 4)
        facl.update(flat, strength, reward, v_next, u_taken - u)
    assert np.isfinite(facl.actor).all() and np.isfinite(facl.critic).all()
    assert (np.abs(facl.actor_output(flat, strength)) <= 3.0).all()
