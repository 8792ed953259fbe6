"""The hallway test set: its generating procedure and the shipped versions."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from altruism_mj.testsets import load_starts, write_set

_HERE = Path(__file__).resolve().parent

HALLWAY_VERSION = 1
HALLWAY_SEED = 20_261_214
HALLWAY_COUNT = 48


def generate_hallway(seed: int = HALLWAY_SEED, count: int = HALLWAY_COUNT) -> list[list[float]]:
    """Start pairs (x_sharon, x_diana) that need the leader to wait.

    The leader starts in [2, 12] m and the follower 1 to 8 m behind it (never below 0), so
    running at full speed never finishes together. Leaders alternate between the agents.
    """
    rng = np.random.default_rng(seed)
    pairs = []
    for k in range(count):
        lead = rng.uniform(2.0, 12.0)
        gap = rng.uniform(1.0, min(8.0, lead))
        follower = lead - gap
        pair = [lead, follower] if k % 2 == 0 else [follower, lead]
        pairs.append([round(float(v), 3) for v in pair])
    return pairs


def hallway_tests(version: int = HALLWAY_VERSION) -> np.ndarray:
    """(n_tests, 2) start positions of the hallway test games."""
    return load_starts(_HERE, "hallway", version)


def write_hallway() -> Path:
    """Regenerate the shipped file (run by hand when the version is bumped)."""
    return write_set(
        _HERE,
        "hallway",
        HALLWAY_VERSION,
        HALLWAY_SEED,
        generate_hallway.__doc__ or "",
        generate_hallway(),
    )
