"""Real training with fixed seeds must pass thresholds (no mocks, no precomputed results)."""

from __future__ import annotations

import numpy as np

from tests.conftest import ROOT
from training.config import load_experiment
from training.games.hallway.learning import HallwayExperiment, evaluate, train

QUICK = ROOT / "configs" / "hallway" / "quick.toml"


def test_short_training_learns_to_wait_for_the_partner():
    """2500 episodes: far from converged, but clearly above the selfish baseline (0 %)."""
    exp = load_experiment(HallwayExperiment, QUICK, ["train.episodes=2500"])
    genes = {"gamma_sharon": 0.995, "gamma_diana": 0.995, "w": 0.5, "sigma": 0.5}
    seeds = np.random.SeedSequence(0).spawn(2)
    trained = train(exp, [genes, genes], seeds)
    early = trained.success[:, :500].mean()
    late = trained.success[:, -500:].mean()
    assert late > early + 0.15, (early, late)
    fitness = evaluate(exp, trained.actor).passed.mean(axis=1)
    assert fitness.mean() >= 0.4, fitness
