"""Continuous Hallway (SPEC 2.1): the batched core, its test set, env and scripted policies.

The spec sheet is :mod:`altruism_mj.games.hallway.core`'s docstring and ``docs/hallway.md``.
"""

from __future__ import annotations

from altruism_mj.contract import GameSpec, lazy
from altruism_mj.games.hallway.core import *  # noqa: F403
from altruism_mj.games.hallway.core import (
    AGENTS,
    INDIVIDUAL_TERMS,
    REWARD_TERMS,
    HallwayBatch,
    HallwayConfig,
    build_model,
    full_speed,
    wait_for_partner,
)
from altruism_mj.games.hallway.testset import HALLWAY_VERSION, generate_hallway, hallway_tests

SPEC: GameSpec[HallwayConfig] = GameSpec(
    name="hallway",
    description="Continuous Hallway: finish together",
    agents=AGENTS,
    config_type=HallwayConfig,
    core=HallwayBatch,
    build_model=build_model,
    test_starts=hallway_tests,
    test_version=HALLWAY_VERSION,
    start_shape=(2,),
    policies={
        "wait_for_partner": lambda config: wait_for_partner,
        "full_speed": lambda config: full_speed,
    },
    selfish="full_speed",
    altruist="wait_for_partner",
    individual_reward="own progress (m) plus own terminal reward (+15 together, +3 alone)",
    env=lazy("altruism_mj.games.hallway.env:HallwayEnv"),
    bench_scene=lazy("altruism_mj.games.hallway.bench_scene:bench_scene"),
    captions=lazy("altruism_mj.games.hallway.captions:captions"),
    reward_terms=REWARD_TERMS,
    individual_terms=INDIVIDUAL_TERMS,
    random_action=lambda rng, env: rng.uniform(-3.0, 3.0, (env.n_envs, 2)),
    generate_tests=generate_hallway,
)
