"""Leaving a Room (SPEC 2.3): the batched core, its test set, env and scripted policies.

The spec sheet is :mod:`altruism_mj.games.room.core`'s docstring and ``docs/room.md``.
"""

from __future__ import annotations

import numpy as np

from altruism_mj.contract import GameSpec, PlanarAction, lazy
from altruism_mj.games.room.core import *  # noqa: F403
from altruism_mj.games.room.core import (
    AGENTS,
    INDIVIDUAL_TERMS,
    N_ROBOTS,
    REWARD_TERMS,
    RoomBatch,
    RoomConfig,
    all_go,
    build_model,
    polite,
)
from altruism_mj.games.room.testset import ROOM_VERSION, generate_room, room_tests


def random_action(rng: np.random.Generator, env: RoomBatch) -> PlanarAction:
    """Uniform headings and a fair coin for go."""
    heading = rng.uniform(-np.pi, np.pi, (env.n_envs, N_ROBOTS))
    return PlanarAction(heading, rng.random((env.n_envs, N_ROBOTS)) < 0.5)


SPEC: GameSpec[RoomConfig] = GameSpec(
    name="room",
    description="Leaving a Room: five robots, one door, no crashes",
    agents=AGENTS,
    config_type=RoomConfig,
    core=RoomBatch,
    build_model=build_model,
    test_starts=room_tests,
    test_version=ROOM_VERSION,
    start_shape=(N_ROBOTS, 2),
    policies={"all_go": lambda config: all_go, "polite": lambda config: polite()},
    selfish="all_go",
    altruist="polite",
    individual_reward="exit-order reward (8 ... 4) or the crash reward (-2), plus decision costs",
    env=lazy("altruism_mj.games.room.env:RoomEnv"),
    bench_scene=lazy("altruism_mj.games.room.bench_scene:bench_scene"),
    captions=lazy("altruism_mj.games.room.captions:captions"),
    reward_terms=REWARD_TERMS,
    individual_terms=INDIVIDUAL_TERMS,
    random_action=random_action,
    generate_tests=generate_room,
)
