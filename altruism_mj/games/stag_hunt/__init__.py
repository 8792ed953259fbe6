"""Markov Stag Hunt (SPEC 2.2): the batched core, its test set, env and scripted policies.

The spec sheet is :mod:`altruism_mj.games.stag_hunt.core`'s docstring and ``docs/stag_hunt.md``.
"""

from __future__ import annotations

import numpy as np

from altruism_mj.contract import GameSpec, lazy
from altruism_mj.games.stag_hunt.core import *  # noqa: F403
from altruism_mj.games.stag_hunt.core import (
    AGENTS,
    INDIVIDUAL_TERMS,
    REWARD_TERMS,
    SCRIPTED,
    StagHuntBatch,
    StagHuntConfig,
    best_response,
    build_model,
    scripted,
)
from altruism_mj.games.stag_hunt.testset import (
    STAG_HUNT_VERSION,
    generate_stag_hunt,
    stag_hunt_tests,
)

SPEC: GameSpec[StagHuntConfig] = GameSpec(
    name="stag_hunt",
    description="Markov Stag Hunt: two on the stag, one on berries",
    agents=AGENTS,
    config_type=StagHuntConfig,
    core=StagHuntBatch,
    build_model=build_model,
    test_starts=stag_hunt_tests,
    test_version=STAG_HUNT_VERSION,
    start_shape=(3, 2),
    policies={
        **{name: scripted(choose) for name, choose in SCRIPTED.items()},
        "best_response": best_response(),
    },
    selfish="best_response",
    altruist="nearest_two_hunt",
    individual_reward="stag share 10/k with k >= 2 hunters, -2 for a lone hunter, 4 for berries",
    env=lazy("altruism_mj.games.stag_hunt.env:StagHuntEnv"),
    bench_scene=lazy("altruism_mj.games.stag_hunt.bench_scene:bench_scene"),
    captions=lazy("altruism_mj.games.stag_hunt.captions:captions"),
    reward_terms=REWARD_TERMS,
    individual_terms=INDIVIDUAL_TERMS,
    random_action=lambda rng, env: rng.uniform(-np.pi, np.pi, (env.n_envs, 3)),
    generate_tests=generate_stag_hunt,
)
