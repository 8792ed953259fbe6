"""Leaving a Room, the learner: the "go" LLP, the shared HLP's updates, and a real training."""

from __future__ import annotations

import numpy as np
import pytest

from altruism_mj.games.room import RoomBatch
from training.config import load_experiment
from training.games.room import learning as T
from training.learners.hierarchical import SlotFACL
from training.learners.trained import fitness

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
    untrained = fitness(T.evaluate(exp, np.zeros((1, T.make_grid(exp).n_rules))))
    # output 0 everywhere means all go along the learned LLP: test set v2 is certified against
    # exactly that (every game crashes), so nothing passes (v1, certified on straight paths: 0.29)
    assert untrained[0] == 0.0
    trained = T.train(T.with_episodes(exp, 400), genes, np.random.SeedSequence(3).spawn(1))
    score = fitness(T.evaluate(exp, trained.actor))
    # measured at this seed: 0.42 on test set v2 (untrained 0.0), 0.55 on v1 (untrained 0.29)
    assert score[0] >= 0.4, score


def test_runs_in_one_batch_are_independent_and_share_one_hlp(exp):
    """The shared trainer's room layout: one HLP per run, whatever else is in the batch."""
    short = T.with_episodes(exp, 24)
    genes = [{"gamma": 1.0, "w": 0.0, "sigma": 0.5}, {"gamma": 0.8, "w": 0.6, "sigma": 0.9}]
    seeds = np.random.SeedSequence(11).spawn(2)
    both = T.train(short, genes, seeds)
    alone = T.train(short, genes[1:], seeds[1:])
    assert both.actor.shape == (2, T.make_grid(exp).n_rules) == both.critic.shape
    assert both.success.shape == (2, 24) and both.episode_steps.min() > 0
    np.testing.assert_array_equal(alone.actor[0], both.actor[1])
    np.testing.assert_array_equal(alone.critic[0], both.critic[1])
    np.testing.assert_array_equal(alone.success[0], both.success[1])
    assert not np.array_equal(both.actor[0], both.actor[1])


def test_recorded_hlp_outputs_are_nan_exactly_where_a_robot_does_not_drive(exp):
    actor = np.random.default_rng(2).normal(0.0, 0.3, (1, T.make_grid(exp).n_rules))
    tests = T.room_tests(exp.test_version)[:4]
    rollout = T.evaluate(exp, actor, record=True, tests=tests)
    assert rollout.hlp_output.shape == rollout.go.shape == (1, 4, rollout.position.shape[2], 5)
    np.testing.assert_array_equal(np.isnan(rollout.hlp_output), np.isnan(rollout.go))
    driving = ~np.isnan(rollout.go)
    np.testing.assert_array_equal(rollout.go[driving] == 1.0, rollout.hlp_output[driving] <= 0.0)
    np.testing.assert_array_equal(fitness(rollout), rollout.passed.mean(axis=1))
