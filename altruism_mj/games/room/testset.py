"""The room test set: its generating procedure and the shipped versions."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from altruism_mj.testsets import load_starts, write_set

_HERE = Path(__file__).resolve().parent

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
    return load_starts(_HERE, "room", version)


def write_room() -> Path:
    """Regenerate the shipped file (run by hand when the version is bumped)."""
    from altruism_mj.games.room import RoomConfig

    config = RoomConfig()
    return write_set(
        _HERE,
        "room",
        ROOM_VERSION,
        ROOM_SEED,
        generate_room.__doc__ or "",
        generate_room(),
        layout={
            "door_width": config.door_width,
            "speed": config.speed,
            "timestep": config.timestep,
            "control_period": config.control_period,
        },
    )
