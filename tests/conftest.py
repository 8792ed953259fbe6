"""Shared fixtures: tiny experiments that train in about a second."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
os.environ.setdefault("MPLBACKEND", "Agg")

import altruism_mj  # noqa: E402,F401  (chooses the offscreen GL backend before any test imports mujoco)


@pytest.fixture
def tiny_hallway():
    from training.config import load_experiment
    from training.games.hallway.learning import HallwayExperiment

    return load_experiment(HallwayExperiment, None, ["train.episodes=20"])


def run_cli(*args: str, cwd: Path | None = None, timeout: float = 300):
    """Run the CLI in a subprocess, as a user would."""
    import subprocess

    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "training.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd or ROOT,
        env=env,
        timeout=timeout,
    )
