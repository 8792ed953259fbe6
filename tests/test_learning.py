"""Real training with fixed seeds must pass thresholds (no mocks, no precomputed results)."""

from __future__ import annotations

import json

import numpy as np

from tests.conftest import ROOT, run_cli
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


def test_quick_config_reaches_fitness_0_9(tmp_path):
    """The issue's acceptance: `train hallway --config quick.toml --seed 0` reaches >= 0.9."""
    out = tmp_path / "quick"
    result = run_cli(
        "train", "hallway", "--config", str(QUICK), "--seed", "0", "--out", str(out), timeout=900
    )
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["fitness"] >= 0.9, summary["fitness_per_run"]
