"""Fixed, seeded, versioned test games: the shared file format and loader.

Each game's set is generated once by a documented procedure from a fixed seed and shipped as
JSON in that game's package (``altruism_mj/games/<game>/testsets/<game>_v<N>.json``); the game's
``testset`` module holds the procedure, and a test regenerates the set and checks that the file
still matches, so a silent change of the set (which would invalidate every fitness ever reported)
cannot happen. Bump the version to change a set.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np


def testset_path(folder: Path, game: str, version: int) -> Path:
    """Where version ``version`` of ``game``'s set lives inside its package ``folder``."""
    return folder / "testsets" / f"{game}_v{version}.json"


@cache
def _load(path: Path, game: str, version: int) -> tuple[Any, ...]:
    data = json.loads(path.read_text())
    if data["game"] != game or data["version"] != version:
        raise ValueError(f"test set file {path} is not {game} v{version}")
    return tuple(data["starts"])


def load_starts(folder: Path, game: str, version: int) -> np.ndarray:
    """The start positions of a shipped set, as a fresh array (callers may modify it)."""
    return np.array(_load(testset_path(folder, game, version), game, version), dtype=np.float64)


def write_set(
    folder: Path, game: str, version: int, seed: int, procedure: str, starts: Any, **extra: Any
) -> Path:
    """Write a regenerated set (run by hand when the version is bumped)."""
    path = testset_path(folder, game, version)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "game": game,
        "version": version,
        "seed": seed,
        "procedure": procedure.strip().splitlines()[0],
        **extra,
        "starts": starts,
    }
    path.write_text(json.dumps(payload, indent=1) + "\n")
    return path
