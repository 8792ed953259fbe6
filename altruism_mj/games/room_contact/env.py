"""Leaving a Room with real contacts as a PettingZoo ``ParallelEnv`` (``room_contact-v0``)."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from altruism_mj.contract import PlanarAction
from altruism_mj.games.room.env import RoomEnv
from altruism_mj.games.room_contact.core import AGENTS, door_line_heading


class RoomContactEnv(RoomEnv):
    """Leaving a Room with real contacts, version 0.

    **Agents**: ``r0`` … ``r4``: two-wheeled robots (hull radius 0.15 m, torque-limited
    wheels on a floor with friction) in the room's 10 × 10 m room with a 0.7 m door in the
    middle of the north wall. Collisions are MuJoCo contacts with friction: robots push,
    deflect, slide along the walls and jam the door; nobody is removed.

    **Observation** (per agent, ``Box(5,)``): the room's signed distances: the four other
    robots nearest first (positive when the other is closer to the exit in y; a robot that
    has left reads ``-absent_distance``), then the distance to the door, m.

    **Action** (per agent, ``Discrete(2)``): 0 = stop (wheels braked), 1 = go: drive along the
    go path (:func:`~altruism_mj.games.room_contact.core.door_line_heading`) at ``speed`` for
    one ``control_period``. A robot that has left ignores its action.

    **Rewards**: per step ``time`` (−``time_cost`` per second in the room) and ``damage``
    (−``damage_cost`` per N s of contact impulse received), and at the end ``exit`` (8 … 4 by
    exit order), each times ``w``, plus ``team`` = (1 − w) × the step's R_ind summed over the
    robots. ``infos[agent]`` holds these four terms (they sum exactly to the reward),
    ``individual`` (R_ind of the step), ``success``, ``exited`` and ``contact``, a dict with
    the step's ``impulse`` and the game's total ``damage`` so far (N s).

    **Episode end**: terminated when no robot is left in the room; truncated at 15 s.

    **Arguments**: any :class:`~altruism_mj.games.room_contact.RoomContactConfig` field,
    ``w`` (default 0.5), ``render_mode``, ``camera``, ``width``, ``height``.

    **Reset options**: ``{"starts": (5, 2) array}`` or ``{"test": k}`` (test game k of v1);
    otherwise random starts in the start box.

    **Versions**: v0 — first release.
    """

    metadata: ClassVar[dict[str, Any]] = {**RoomEnv.metadata, "name": "room_contact_v0"}

    game = "room_contact"

    @classmethod
    def batch_action(cls, core: Any, actions: np.ndarray) -> PlanarAction:
        """Go (1) or stop (anything else) per robot, (n_envs, 5); going follows the go path."""
        actions = np.asarray(actions)
        go = actions.reshape(actions.shape[0], actions.shape[1]).astype(np.int64) == 1
        heading = door_line_heading(core.agent_xy(), core.config.lookahead)
        return PlanarAction(heading, go)

    def _agent_infos(self, result: Any) -> list[dict[str, Any]]:
        exited = self._batch.exited()[0]
        damage = float(self._batch.damage()[0])
        return [
            {
                "exited": bool(exited[i]),
                "contact": {"impulse": float(result.impulse[0, i]), "damage": damage},
            }
            for i in range(len(AGENTS))
        ]
