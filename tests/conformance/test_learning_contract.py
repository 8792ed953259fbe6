"""The learning side of the game contract, checked for every registered game: train and test
through the same calls, with a run's result its own.

Every game's ``GameLearning`` trains, tests and reports through the same calls; a game
registered from outside (``ALTRUISM_MJ_PLUGINS=examples.merge``) is checked by these tests
unchanged. Tiny runs use the smallest config the game ships with few episodes; the CLI round
trip is ``test_learning_cli.py``, the pinned quick fitnesses ``test_pinned_fitness.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.conformance import GAMES, IDS, genes_of, tiny_experiment
from training.games import train_and_test


@pytest.mark.parametrize("game", GAMES, ids=IDS)
def test_train_and_test_round_trip_and_shapes(game):
    exp = tiny_experiment(game)
    genes = genes_of(game, exp)
    seeds = np.random.SeedSequence(7).spawn(2)
    results = train_and_test(game.name, exp, [genes, genes], seeds, keep_weights=True)
    assert len(results) == 2
    actor = np.stack([r.actor for r in results])
    rollout = game.evaluate(exp, actor)
    n_tests = rollout.passed.shape[1]
    assert rollout.passed.shape == (2, n_tests) and n_tests > 0
    for r, passed in zip(results, rollout.passed, strict=True):
        assert r.passed == passed.tolist()
        assert r.fitness == pytest.approx(passed.mean())
        assert r.env_steps > 0 and np.isfinite(r.actor).all()


@pytest.mark.parametrize("game", GAMES, ids=IDS)
def test_a_run_depends_only_on_its_genes_and_seed(game):
    exp = tiny_experiment(game)
    genes = genes_of(game, exp)
    other = {**genes, "w": 1.0 - genes["w"]} if "w" in genes else genes
    seeds = np.random.SeedSequence(11).spawn(2)
    pair = train_and_test(game.name, exp, [other, genes], seeds, keep_weights=True)
    alone = train_and_test(game.name, exp, [genes], seeds[1:], keep_weights=True)
    again = train_and_test(game.name, exp, [genes], seeds[1:], keep_weights=True)
    np.testing.assert_array_equal(pair[1].actor, alone[0].actor)
    np.testing.assert_array_equal(alone[0].actor, again[0].actor)
    assert pair[1].passed == alone[0].passed == again[0].passed
