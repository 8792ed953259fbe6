"""Fixed, seeded, versioned test games.

Each set is generated once by a documented procedure from a fixed seed and shipped as JSON in
``altruism_mj/testsets/``; a test regenerates it and checks that the file still matches, so a
silent change of the set (which would invalidate every fitness ever reported) cannot happen.
Bump the version to change a set.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import numpy as np

_FOLDER = Path(__file__).resolve().parent / "testsets"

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


def testset_path(game: str, version: int) -> Path:
    return _FOLDER / f"{game}_v{version}.json"


@cache
def _load(game: str, version: int) -> tuple[tuple[float, ...], ...]:
    data = json.loads(testset_path(game, version).read_text())
    if data["game"] != game or data["version"] != version:
        raise ValueError(f"test set file {testset_path(game, version)} is not {game} v{version}")
    return tuple(tuple(s) for s in data["starts"])


def hallway_tests(version: int = HALLWAY_VERSION) -> np.ndarray:
    """(n_tests, 2) start positions of the hallway test games."""
    return np.array(_load("hallway", version))


def write_hallway() -> Path:
    """Regenerate the shipped file (run by hand when the version is bumped)."""
    path = testset_path("hallway", HALLWAY_VERSION)
    payload = {
        "game": "hallway",
        "version": HALLWAY_VERSION,
        "seed": HALLWAY_SEED,
        "procedure": generate_hallway.__doc__.strip().splitlines()[0],
        "starts": generate_hallway(),
    }
    path.write_text(json.dumps(payload, indent=1) + "\n")
    return path
