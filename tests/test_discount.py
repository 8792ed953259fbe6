"""Discounts converted between time steps, on hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from training.learners.discount import describe, horizon_seconds, per_learning_step


def test_the_reference_hallway_gamma_per_millisecond_on_a_fifth_of_a_second():
    # 0.995 per 1 ms held over 0.2 s is 0.995 ** 200 = 0.366958...
    assert per_learning_step(0.995, 0.001, 0.2) == pytest.approx(0.3669578217, rel=1e-9)
    # and back: 0.5 per 0.2 s is 0.5 ** (1 / 200) per 1 ms
    assert per_learning_step(0.5, 0.2, 0.001) == pytest.approx(0.99654026282, rel=1e-10)


def test_no_reference_step_or_the_same_step_leaves_gamma_bit_for_bit():
    genes = np.array([0.0, 0.3, 0.995, 1.0])
    for step in (None, 3.0):
        out = per_learning_step(genes, step, 3.0)
        assert out.dtype == np.float64
        np.testing.assert_array_equal(out, genes)


def test_the_extremes_stay_extremes():
    np.testing.assert_array_equal(per_learning_step(np.array([0.0, 1.0]), 0.001, 0.2), [0.0, 1.0])


def test_the_horizon_is_the_same_on_either_step():
    tau_ms = horizon_seconds(0.995, 0.001)
    assert tau_ms == pytest.approx(-0.001 / math.log(0.995))  # 0.1995 s
    assert tau_ms == pytest.approx(0.19950, abs=1e-5)
    assert horizon_seconds(float(per_learning_step(0.995, 0.001, 0.2)), 0.2) == pytest.approx(
        tau_ms, rel=1e-12
    )
    assert horizon_seconds(1.0, 0.2) == math.inf and horizon_seconds(0.0, 0.2) == 0.0


def test_describe_lists_only_the_discount_genes():
    out = describe({"gamma_sharon": 0.995, "w": 0.5}, 0.001, 0.2)
    assert set(out) == {"gamma_sharon"}
    row = out["gamma_sharon"]
    assert row["per_seconds"] == 0.001 and row["learning_step_seconds"] == 0.2
    assert row["per_learning_step"] == pytest.approx(0.3669578217, rel=1e-9)
    assert row["horizon_seconds"] == pytest.approx(0.19950, abs=1e-5)
    assert describe({"gamma": 0.9}, None, 3.0)["gamma"]["per_seconds"] == 3.0
    assert describe({"gamma": 1.0}, None, 3.0)["gamma"]["horizon_seconds"] is None


def test_a_gamma_stated_per_millisecond_trains_as_its_value_per_control_step():
    from training.config import load_game_experiment
    from training.games import get_game, train_and_test

    game = get_game("hallway")
    per_step = load_game_experiment(game, "quick", ["train.episodes=30"])
    per_ms = load_game_experiment(game, "quick", ["train.episodes=30", "learner.gamma_step=0.001"])
    dt = per_step.game.control_period
    converted = float(per_learning_step(0.995, 0.001, dt))
    genes = {"gamma_sharon": 0.995, "gamma_diana": 0.995, "w": 0.5, "sigma": 0.5}
    seed = [np.random.SeedSequence(5)]
    [a] = train_and_test("hallway", per_ms, [genes], seed, keep_weights=True)
    same = {**genes, "gamma_sharon": converted, "gamma_diana": converted}
    [b] = train_and_test("hallway", per_step, [same], seed, keep_weights=True)
    [c] = train_and_test("hallway", per_step, [genes], seed, keep_weights=True)
    np.testing.assert_array_equal(a.actor, b.actor)
    assert not np.array_equal(a.actor, c.actor)  # 0.995 per 0.2 s is another learner
    described = game.discounts(per_ms, genes)["gamma_sharon"]
    assert described["per_learning_step"] == converted
    assert described["horizon_seconds"] == pytest.approx(0.19950, abs=1e-5)
