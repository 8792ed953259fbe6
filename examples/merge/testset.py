"""The merge test set: its generating procedure, its certification and the shipped versions.

Uses the project's shared file format (:mod:`altruism_mj.testsets`) with this folder as the
game's package folder, so the set lives in ``examples/merge/testsets/merge_v1.json``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from altruism_mj.play import play
from altruism_mj.testsets import load_starts, write_set
from examples.merge.core import MergeBatch, MergeConfig, full_speed, yield_to_leader

_HERE = Path(__file__).resolve().parent

MERGE_VERSION = 1
MERGE_SEED = 20_270_101
MERGE_COUNT = 40
CLOSE = 0.8  # start gaps are drawn below this fraction of the safety gap


def certify(starts: np.ndarray, config: MergeConfig | None = None) -> np.ndarray:
    """(n,) True where full force for both collides and yield-to-the-leader merges cleanly."""
    config = config or MergeConfig()
    selfish = play(MergeBatch, config, starts, full_speed, nthread=1)
    altruist = play(MergeBatch, config, starts, yield_to_leader, nthread=1)
    return ~selfish.success & selfish.outcome["collided"] & altruist.success


def generate_merge(seed: int = MERGE_SEED, count: int = MERGE_COUNT) -> list[list[float]]:
    """Start pairs (x_ada, x_bo) closer than the safety gap, so that one agent must yield.

    The leader starts in [1, 6] m and the other 0 to 0.8 safety gaps behind it; leaders alternate
    between the agents. Candidates are drawn in blocks of ``count`` and kept, in order, where the
    default config certifies them (:func:`certify`), until ``count`` are kept.
    """
    config = MergeConfig()
    rng = np.random.default_rng(seed)
    kept: list[list[float]] = []
    while len(kept) < count:
        lead = rng.uniform(1.0, config.start_range[1], count)
        gap = rng.uniform(0.0, CLOSE * config.safety_gap, count)
        pairs = np.stack([lead, lead - gap], axis=1)
        pairs[1::2] = pairs[1::2, ::-1]  # bo leads every other candidate
        pairs = np.round(pairs, 3)
        good = certify(pairs, config)
        kept += [[float(v) for v in pair] for pair in pairs[good]]
    return kept[:count]


def merge_tests(version: int = MERGE_VERSION) -> np.ndarray:
    """(n_tests, 2) start positions of the merge test games."""
    return load_starts(_HERE, "merge", version)


def write_merge() -> Path:
    """Regenerate the shipped file, when bumping the version::

    python -c "from examples.merge.testset import write_merge; print(write_merge())"
    """
    return write_set(
        _HERE, "merge", MERGE_VERSION, MERGE_SEED, generate_merge.__doc__ or "", generate_merge()
    )
