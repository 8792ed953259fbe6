"""Leaving a Room, the learner: the "go" LLP, the shared HLP's updates, and a real training."""

from __future__ import annotations

import numpy as np
import pytest

from altruism_mj.games.room import RoomBatch
from training.config import load_experiment
from training.games.room import learning as T
from training.learners.hierarchical import SlotFACL

QUICK = "configs/room/quick.toml"


@pytest.fixture(scope="module")
def exp(tmp_path_factory):
    cache = tmp_path_factory.mktemp("room_llp")
    return load_experiment(T.RoomExperiment, QUICK, [f"learner.llp.cache={cache}"])


def test_go_llp_reaches_the_door_from_random_starts(exp):
    starts = RoomBatch(1, exp.game).sample_starts(np.random.default_rng(11), 400)[:, 0]
    assert T.go_success(exp, starts).mean() >= 0.99


def test_shared_hlp_sums_every_robots_update(exp):
    """Five robots in the same state close a decision together: five times one robot's update."""
    grid = T.make_grid(exp)

    def facl():
        return SlotFACL(grid, 1, gamma=np.ones(1), sigma=np.ones(1), alpha=0.3, beta=0.15,
                        output_limits=(-1.0, 1.0))  # fmt: skip

    obs = np.tile([[1.3, -2.1, 3.3, -4.2, 6.1]], (5, 1))
    one, five = facl(), facl()
    for f, n in ((one, 1), (five, 5)):
        flat, strength = f.fire(obs[:n], np.zeros(n, dtype=np.int64))
        f.update(flat, strength, np.ones(n), np.zeros(n), np.full(n, 0.5), np.zeros(n, np.int64))
    assert np.allclose(five.critic, 5 * one.critic) and np.allclose(five.actor, 5 * one.actor)
    assert np.count_nonzero(one.critic) == 32


def test_training_is_deterministic_and_learns(exp):
    genes = [{"gamma": exp.hyper.gamma, "w": exp.hyper.w, "sigma": exp.hyper.sigma}]
    short = T.with_episodes(exp, 40)
    seed = np.random.SeedSequence(7)
    a = T.train(short, genes, seed.spawn(1))
    b = T.train(short, genes, np.random.SeedSequence(7).spawn(1))
    assert np.array_equal(a.actor, b.actor) and np.array_equal(a.critic, b.critic)
    untrained = T.fitness(T.evaluate(exp, np.zeros((1, T.make_grid(exp).n_rules))))
    # output 0 everywhere means all go; with the learned LLP's curved paths (not the straight
    # ones the test set was verified with) some test games happen to pass anyway
    assert untrained[0] <= 0.35
    trained = T.train(T.with_episodes(exp, 400), genes, np.random.SeedSequence(3).spawn(1))
    fitness = T.fitness(T.evaluate(exp, trained.actor))
    assert fitness[0] >= 0.45 and fitness[0] >= untrained[0] + 0.15, (fitness, untrained)
