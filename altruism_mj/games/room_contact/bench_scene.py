"""The contact room's scene for ``altruism-mj bench``: five wheeled robots at training starts,
each driving along the game's go path, so they meet at the door and push as in all-go."""

from __future__ import annotations

import numpy as np

from altruism_mj.bench_scene import BenchScene, PlanarDrive
from altruism_mj.games.room_contact.core import (
    AGENTS,
    RoomContactBatch,
    RoomContactConfig,
    build_model,
    door_line_heading,
)


def bench_scene(config: RoomContactConfig) -> BenchScene:
    """The game's own start sampler and go path at full speed (the all-go jam's contacts)."""
    model = build_model(config)
    drive = PlanarDrive(model, config.substeps, config.robot, AGENTS)
    sampler = RoomContactBatch(1, config)

    def randomize(qpos: np.ndarray, ctrl: np.ndarray, rng: np.random.Generator) -> None:
        starts = sampler.sample_starts(rng, len(qpos))
        heading = door_line_heading(starts, config.lookahead)
        drive.drive(qpos, ctrl, starts, heading, config.speed)

    return BenchScene(model, config.substeps, randomize)
