"""Leaving a Room with real contacts (issue 18), declared. Five wheeled robots, one narrow
door; collisions are MuJoCo contact forces, nobody is removed; success is all five out within
the time limit with total contact damage under a threshold.

The spec sheet is :mod:`altruism_mj.games.room_contact.core`'s docstring and
``docs/room_contact.md``. A separate game rather than a room option: its rules (nobody is
removed), rewards (damage and time costs), success (damage threshold) and outcomes
(evacuation time, damage) all differ from the room's, so each keeps an exact contract.
"""

from __future__ import annotations

from altruism_mj.contract import GameSpec
from altruism_mj.games.room_contact.core import *  # noqa: F403
from altruism_mj.games.room_contact.core import (
    N_ROBOTS,
    RoomContactBatch,
    RoomContactConfig,
    all_go,
    polite_policy,
)

SPEC: GameSpec[RoomContactConfig] = GameSpec.from_package(
    __name__,
    description="Leaving a Room with real contacts: five wheeled robots, one narrow door",
    config_type=RoomContactConfig,
    core=RoomContactBatch,
    start_shape=(N_ROBOTS, 2),
    policies={"all_go": all_go, "polite": polite_policy},
    selfish="all_go",
    altruist="polite",
    individual_reward=(
        "exit-order reward (8 ... 4) minus damage_cost per N s of contact impulse received,"
        " minus time_cost per second in the room"
    ),
)
