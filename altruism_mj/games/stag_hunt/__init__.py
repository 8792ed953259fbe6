"""Markov Stag Hunt (SPEC 2.2), declared: three hunters choose between a stag that needs two
of them and berries one can take alone; the best team outcome sends one to the berries.

Spec sheet: :mod:`altruism_mj.games.stag_hunt.core`, with ``docs/stag_hunt.md``.
"""

from __future__ import annotations

from altruism_mj.contract import GameSpec
from altruism_mj.games.stag_hunt.core import *  # noqa: F403
from altruism_mj.games.stag_hunt.core import (
    SCRIPTED,
    StagHuntBatch,
    StagHuntConfig,
    best_response,
    scripted,
)

SPEC: GameSpec[StagHuntConfig] = GameSpec.from_package(
    __name__,
    description="Markov Stag Hunt: two on the stag, one on berries",
    config_type=StagHuntConfig,
    core=StagHuntBatch,
    start_shape=(3, 2),
    policies={
        **{name: scripted(choose) for name, choose in SCRIPTED.items()},
        "best_response": best_response(),
    },
    selfish="best_response",
    altruist="nearest_two_hunt",
    individual_reward="stag share 10/k with k >= 2 hunters, -2 for a lone hunter, 4 for berries",
)
