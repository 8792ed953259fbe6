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
    for case in STAG_HUNT_FIXED:
        quota[int((nearest_goal(config, np.array(case)[None]) == STAG).sum())] -= 1
        starts.append([list(p) for p in case])
    while len(starts) < count:
        case = np.round(rng.uniform(0.0, config.field_size, size=(3, 2)), 3)
        near = np.linalg.norm(case[:, None] - goals, axis=-1).min() < config.start_clearance
        stratum = int((nearest_goal(config, case[None]) == STAG).sum())
        if near or quota.get(stratum, 0) <= 0:
            continue
        quota[stratum] -= 1
        starts.append([[float(v) for v in p] for p in case])
    return starts


def stag_hunt_tests(version: int = STAG_HUNT_VERSION) -> np.ndarray:
    """(n_tests, 3, 2) start positions of the stag hunt test games."""
    return np.array(_load("stag_hunt", version))


def write_stag_hunt() -> Path:
    """Regenerate the shipped file (run by hand when the version is bumped)."""
    from altruism_mj.games.stag_hunt import StagHuntConfig

    config = StagHuntConfig()
    path = testset_path("stag_hunt", STAG_HUNT_VERSION)
    payload = {
        "game": "stag_hunt",
        "version": STAG_HUNT_VERSION,
        "seed": STAG_HUNT_SEED,
        "procedure": generate_stag_hunt.__doc__.strip().splitlines()[0],
        "layout": {"stag": list(config.stag), "berries": list(config.berries)},
        "starts": generate_stag_hunt(),
    }
    path.write_text(json.dumps(payload, indent=1) + "\n")
    return path


ROOM_VERSION = 1
ROOM_SEED = 20_260_605
ROOM_COUNT = 55
ROOM_CANDIDATES = 64  # starts drawn and simulated per round


def generate_room(seed: int = ROOM_SEED, count: int = ROOM_COUNT) -> list[list[list[float]]]:
    """Starts (r0 ... r4) x (x, y) in which the all-go policy crashes, verified by simulation.

    Candidates are training starts (uniform in the room, at least 5 m from the door, no
    overlaps; default RoomConfig), rounded to 1 mm, drawn in rounds of ROOM_CANDIDATES from one
    seeded stream. Each round is played with every robot driving straight for the door without
    waiting (``altruism_mj.games.room.all_go``, batched); a candidate is kept only if at least
    two robots crash, so in every test game somebody has to wait. The first ``count`` kept, in
    draw order, form the set.
    """
    from altruism_mj.games.room import RoomBatch, RoomConfig, all_go, play

    config = RoomConfig()
    sampler = RoomBatch(1, config)
    rng = np.random.default_rng(seed)
    starts: list[list[list[float]]] = []
    while len(starts) < count:
        candidates = np.round(sampler.sample_starts(rng, ROOM_CANDIDATES), 3)
        played = play(config, candidates, all_go, nthread=1)
        crashed = (played.crash_step >= 0).any(axis=1)
        starts.extend(c.tolist() for c in candidates[crashed])
    return starts[:count]


def room_tests(version: int = ROOM_VERSION) -> np.ndarray:
    """(n_tests, 5, 2) start positions of the room test games."""
    return np.array(_load("room", version))


def write_room() -> Path:
    """Regenerate the shipped file (run by hand when the version is bumped)."""
    from altruism_mj.games.room import RoomConfig

    config = RoomConfig()
    path = testset_path("room", ROOM_VERSION)
    payload = {
        "game": "room",
        "version": ROOM_VERSION,
        "seed": ROOM_SEED,
        "procedure": generate_room.__doc__.strip().splitlines()[0],
        "layout": {
            "door_width": config.door_width,
            "speed": config.speed,
            "timestep": config.timestep,
            "control_period": config.control_period,
        },
        "starts": generate_room(),
    }
    path.write_text(json.dumps(payload, indent=1) + "\n")
    return path
