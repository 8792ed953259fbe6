"""Continuous Hallway (SPEC 2.1), declared: two sliders race down a 15 m hall and score only
if they cross the finish within 0.3 m of each other, so the faster one must slow down.

Rules, rewards and observations: :mod:`altruism_mj.games.hallway.core` and ``docs/hallway.md``;
everything else in the spec is found there and in ``testset.py`` by
:meth:`~altruism_mj.contract.GameSpec.from_package`.
"""

from __future__ import annotations

from altruism_mj.contract import GameSpec
from altruism_mj.games.hallway.core import *  # noqa: F403
from altruism_mj.games.hallway.core import HallwayBatch, HallwayConfig, full_speed, wait_for_partner

SPEC: GameSpec[HallwayConfig] = GameSpec.from_package(
    __name__,
    description="Continuous Hallway: finish together",
    config_type=HallwayConfig,
    core=HallwayBatch,
    start_shape=(2,),
    policies={
        "wait_for_partner": lambda config: wait_for_partner,
        "full_speed": lambda config: full_speed,
    },
    selfish="full_speed",
    altruist="wait_for_partner",
    individual_reward="own progress (m) plus own terminal reward (+15 together, +3 alone)",
)
