"""The room's scene for ``altruism-mj bench``: the five robots at training starts, each
driving along a fixed heading into walls and each other, so contacts are as in the game."""

from __future__ import annotations

import numpy as np

from altruism_mj.bench_scene import BenchScene, PlanarDrive
from altruism_mj.games.room.core import AGENTS, RoomBatch, RoomConfig, build_model


def bench_scene(config: RoomConfig) -> BenchScene:
    """The game's own start sampler, uniform headings, full speed."""
    model = build_model(config)
    drive = PlanarDrive(model, config.substeps, config.robot, AGENTS)
    sampler = RoomBatch(1, config)  # its sample_starts: all five in the room, spread out

    def randomize(qpos: np.ndarray, ctrl: np.ndarray, rng: np.random.Generator) -> None:
        n = len(qpos)
        starts = sampler.sample_starts(rng, n)  # (n, 5, 2)
        heading = rng.uniform(-np.pi, np.pi, size=(n, len(AGENTS)))
        drive.drive(qpos, ctrl, starts, heading, config.speed)

    return BenchScene(model, config.substeps, randomize)
