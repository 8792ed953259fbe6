"""The stag hunt test set: its generating procedure and the shipped versions."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from altruism_mj.testsets import load_starts, write_set

_HERE = Path(__file__).resolve().parent

STAG_HUNT_VERSION = 1
STAG_HUNT_SEED = 20_260_522
STAG_HUNT_COUNT = 30
#: The SPEC's analysis cases, first in the set: all three at (25, 15); spread agents.
STAG_HUNT_FIXED = (
    ((25.0, 15.0), (25.0, 15.0), (25.0, 15.0)),
    ((0.0, 40.0), (10.0, 50.0), (15.0, 0.0)),
)


def generate_stag_hunt(
    seed: int = STAG_HUNT_SEED, count: int = STAG_HUNT_COUNT
) -> list[list[list[float]]]:
    """Starts (nora, jean, ivan) x (x, y) where going to the nearest goal fails the test.

    The two SPEC analysis cases come first; the rest are uniform on the default field, at least
    start_clearance from each goal, kept only when "each agent to its nearest goal" does not give
    two on the stag and one on the berries (all stag, the R_ind-greedy choice, never does). The
    set is stratified by how many agents are nearest the stag (3, 1 or 0; count / 3 each, the
    analysis cases included), so in every test some agent must pass up the richer stag and some
    must pass up the goal nearest to it.
    """
    from altruism_mj.games.stag_hunt import STAG, StagHuntConfig, nearest_goal

    config = StagHuntConfig()
    goals = config.goals()
    rng = np.random.default_rng(seed)
    quota = {3: count // 3, 1: count // 3, 0: count - 2 * (count // 3)}
    starts = []
    for fixed in STAG_HUNT_FIXED:
        quota[int((nearest_goal(config, np.array(fixed)[None]) == STAG).sum())] -= 1
        starts.append([list(p) for p in fixed])
    while len(starts) < count:
        case: np.ndarray = np.round(rng.uniform(0.0, config.field_size, size=(3, 2)), 3)
        near = np.linalg.norm(case[:, None] - goals, axis=-1).min() < config.start_clearance
        stratum = int((nearest_goal(config, case[None]) == STAG).sum())
        if near or quota.get(stratum, 0) <= 0:
            continue
        quota[stratum] -= 1
        starts.append([[float(v) for v in p] for p in case])
    return starts


def stag_hunt_tests(version: int = STAG_HUNT_VERSION) -> np.ndarray:
    """(n_tests, 3, 2) start positions of the stag hunt test games."""
    return load_starts(_HERE, "stag_hunt", version)


def write_stag_hunt() -> Path:
    """Regenerate the shipped file (run by hand when the version is bumped)."""
    from altruism_mj.games.stag_hunt import StagHuntConfig

    config = StagHuntConfig()
    return write_set(
        _HERE,
        "stag_hunt",
        STAG_HUNT_VERSION,
        STAG_HUNT_SEED,
        generate_stag_hunt.__doc__ or "",
        generate_stag_hunt(),
        layout={"stag": list(config.stag), "berries": list(config.berries)},
    )
