"""Leaving a Room (SPEC 2.3), declared. Five robots, one door: two that touch crash and leave
the game, so some must wait; success is all five out and none crashed.

See :mod:`altruism_mj.games.room.core` (the spec sheet) and ``docs/room.md``.
"""

from __future__ import annotations

from altruism_mj.contract import GameSpec
from altruism_mj.games.room.core import *  # noqa: F403
from altruism_mj.games.room.core import N_ROBOTS, RoomBatch, RoomConfig, all_go, polite

SPEC: GameSpec[RoomConfig] = GameSpec.from_package(
    __name__,
    description="Leaving a Room: five robots, one door, no crashes",
    config_type=RoomConfig,
    core=RoomBatch,
    start_shape=(N_ROBOTS, 2),
    policies={"all_go": lambda config: all_go, "polite": lambda config: polite()},
    selfish="all_go",
    altruist="polite",
    individual_reward="exit-order reward (8 ... 4) or the crash reward (-2), plus decision costs",
)
