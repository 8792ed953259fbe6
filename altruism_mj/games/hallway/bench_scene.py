"""The hallway's scene for ``altruism-mj bench``: both sliders anywhere in the start range,
each pushed by a constant force from its actuator's range."""

from __future__ import annotations

from altruism_mj.bench_scene import BenchScene, slider_scene
from altruism_mj.games.hallway.core import AGENTS, HallwayConfig, build_model


def bench_scene(config: HallwayConfig) -> BenchScene:
    """Training-like starts (uniform over ``start_range``) and constant forces."""
    return slider_scene(build_model(config), config.substeps, AGENTS, config.start_range)
