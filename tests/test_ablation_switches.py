"""The reproduction's ablation switches (issue 15): a sequential update of a shared HLP, and an
actor update from the unclipped exploration noise. Their defaults are the trainings as before
(the pinned fitnesses of tests/conformance check that); here each switch is checked against a
hand-written form of what it claims, and shown to change a real training."""

from __future__ import annotations

import numpy as np
import pytest

from training.config import load_game_experiment
from training.games import get_game
from training.learners.facl import FACL
from training.learners.fuzzy import FuzzyGrid
from training.learners.hierarchical import HighLevelPolicy, SlotFACL


def _slot_facl(n_learners: int, clip: bool = True) -> SlotFACL:
    grid = FuzzyGrid([(0.0, 1.0), (0.0, 1.0)], 3)
    facl = SlotFACL(
        grid,
        n_learners,
        gamma=np.full(n_learners, 0.9),
        sigma=np.full(n_learners, 0.7),
        alpha=0.3,
        beta=0.2,
        output_limits=(-1.0, 1.0),
        clip_exploration=clip,
    )
    rng = np.random.default_rng(3)
    facl.core.actor[:] = rng.normal(0.0, 0.5, facl.core.actor.shape)
    facl.core.critic[:] = rng.normal(0.0, 0.5, facl.core.critic.shape)
    return facl


def _two_decisions(order: np.ndarray | None, learner: np.ndarray) -> SlotFACL:
    """Two decision rounds of 3 slots, so that the second closes the first with TD steps."""
    facl = _slot_facl(int(learner.max()) + 1)
    hlp = HighLevelPolicy(facl, learner, order)
    rng = np.random.default_rng(5)
    everyone = np.ones(3, dtype=bool)
    hlp.decide(rng.uniform(0, 1, (3, 2)), everyone, rng.standard_normal(3))
    hlp.collect(np.array([1.0, -0.5, 0.25]))
    hlp.decide(rng.uniform(0, 1, (3, 2)), everyone, rng.standard_normal(3))
    return facl


def _by_hand(sequential: bool) -> SlotFACL:
    """The same two rounds with the TD steps written out: one call for all slots, or one per
    slot in slot order."""
    facl = _slot_facl(1)
    learner = np.zeros(3, dtype=np.int64)
    rng = np.random.default_rng(5)
    x0, n0 = rng.uniform(0, 1, (3, 2)), rng.standard_normal(3)
    flat0, s0 = facl.fire(x0, learner)
    u0 = facl.output(flat0, s0)
    explored = facl.explore(u0, learner, n0) - u0
    reward = np.array([1.0, -0.5, 0.25])
    x1 = rng.uniform(0, 1, (3, 2))
    flat1, s1 = facl.fire(x1, learner)
    groups = [[0], [1], [2]] if sequential else [[0, 1, 2]]
    for g in groups:
        v1 = facl.value(flat1[g], s1[g])
        facl.update(flat0[g], s0[g], reward[g], v1, explored[g], learner[g])
    return facl


def test_sequential_update_is_slot_by_slot_from_the_weights_left() -> None:
    shared = np.zeros(3, dtype=np.int64)
    sequential = _two_decisions(np.arange(3), shared)
    synchronous = _two_decisions(None, shared)
    np.testing.assert_array_equal(sequential.actor, _by_hand(True).actor)
    np.testing.assert_array_equal(sequential.critic, _by_hand(True).critic)
    np.testing.assert_array_equal(synchronous.actor, _by_hand(False).actor)
    assert not np.array_equal(sequential.critic, synchronous.critic)


def test_sequential_is_synchronous_where_no_learner_is_shared() -> None:
    own = np.arange(3)
    a, b = _two_decisions(np.arange(3), own), _two_decisions(None, own)
    np.testing.assert_array_equal(a.actor, b.actor)
    np.testing.assert_array_equal(a.critic, b.critic)


def test_unclipped_exploration_is_the_noise_drawn() -> None:
    grid = FuzzyGrid([(0.0, 1.0)], 3)
    kwargs = dict(gamma=0.9, sigma=np.array([0.5, 2.0]), alpha=0.1, beta=0.05)
    clipped = FACL(grid, 2, **kwargs, output_limits=(-1.0, 1.0))
    unclipped = FACL(grid, 2, **kwargs, output_limits=(-1.0, 1.0), clip_exploration=False)
    u, noise = np.array([0.2, 0.9]), np.array([1.0, 1.0])
    taken = clipped.explore(u, noise)
    np.testing.assert_array_equal(taken, unclipped.explore(u, noise))  # the action is clipped
    np.testing.assert_allclose(clipped.exploration(u, taken, noise), [0.5, 0.1])
    np.testing.assert_array_equal(unclipped.exploration(u, taken, noise), [0.5, 2.0])


@pytest.mark.parametrize(
    ("game", "switch"),
    [
        ("hallway", "learner.clip_exploration=false"),
        ("room", 'learner.hlp_update="sequential"'),
        ("room", "learner.clip_exploration=false"),
        ("stag_hunt", "learner.clip_exploration=false"),
    ],
)
def test_a_switch_changes_a_real_training(game: str, switch: str, tmp_path) -> None:
    """At smoke scale, seed 0: the switch reaches the trainer (the weights differ)."""
    learning = get_game(game)
    cache = [f"learner.llp.cache={tmp_path}"] if game != "hallway" else []
    base = load_game_experiment(learning, "smoke", cache)
    switched = load_game_experiment(learning, "smoke", [*cache, switch])
    genes = [{g: 0.6 for g in learning.genes}]
    seeds = [np.random.SeedSequence(0)]
    a = learning.train(base, genes, seeds)
    b = learning.train(switched, genes, seeds)
    assert not np.array_equal(a.actor, b.actor)
