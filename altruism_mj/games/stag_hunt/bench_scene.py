"""The stag hunt's scene for ``altruism-mj bench``: the three robots anywhere on the field,
each driving along a fixed heading (into the fence, as training robots do at times)."""

from __future__ import annotations

import numpy as np

from altruism_mj.bench_scene import BenchScene, PlanarDrive
from altruism_mj.games.stag_hunt.core import AGENTS, StagHuntConfig, build_model


def bench_scene(config: StagHuntConfig) -> BenchScene:
    """Uniform positions on [0, field_size]^2 (the fence), uniform headings, full speed."""
    model = build_model(config)
    drive = PlanarDrive(model, config.substeps, config.robot, AGENTS)
    size, n_agents = config.field_size, len(AGENTS)

    def randomize(qpos: np.ndarray, ctrl: np.ndarray, rng: np.random.Generator) -> None:
        n = len(qpos)
        x = rng.uniform(0.0, size, size=(n, n_agents))
        y = rng.uniform(0.0, size, size=(n, n_agents))
        heading = rng.uniform(-np.pi, np.pi, size=(n, n_agents))
        drive.drive(qpos, ctrl, np.stack([x, y], axis=-1), heading, config.speed)

    return BenchScene(model, config.substeps, randomize)
