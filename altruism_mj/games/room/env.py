"""Leaving a Room as a PettingZoo ``ParallelEnv`` (``room-v0``)."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from altruism_mj.contract import PlanarAction
from altruism_mj.envs.base import BatchOfOneEnv
from altruism_mj.games.room import (
    AGENTS,
    ROOM,
    door_heading,
)


class RoomEnv(BatchOfOneEnv):
    """Leaving a Room, version 0.

    **Agents**: ``r0`` … ``r4``: round robots (radius 0.15 m) in a 10 × 10 m room with a door
    in the middle of the north wall. Robot–robot and robot–wall contacts are real.

    **Observation** (per agent, ``Box(5,)``): the signed distances of SPEC 2.3: the four other
    robots nearest first (positive when the other is closer to the exit in y; a robot that has
    left reads ``-absent_distance``), then the distance to the door, m.

    **Action** (per agent, ``Discrete(2)``): 0 = stop (hold position), 1 = go: drive along the
    straight path to the door (:func:`altruism_mj.games.room.door_heading`) at ``speed``, for
    one ``control_period``. A robot that has left the game ignores its action.

    **Rewards**: ``decision`` = −0.1 to each robot in the room at every decision instant
    (every ``decision_period``, 3 s); at the end R_i = w R_ind + (1 − w) R_team with R_ind
    8, 7, 6, 5, 4 by exit order, −2 for a crash (two robots within 0.3 m: MuJoCo contact).
    ``infos[agent]`` holds ``decision``, ``exit``, ``crash``, ``team`` (they sum exactly to the
    reward), ``exited``, ``crashed``, ``success`` and ``individual``, the robot's R_ind earned
    in the step (decision costs, then its exit or crash reward in the last step); summed over
    an episode it is the robot's R_ind (:mod:`altruism_mj.altruism`).

    **Episode end**: terminated when no robot is left in the room; truncated at 80 s.
    Agents stay in ``agents`` until the game ends, so every robot sees the final reward.

    **Arguments**: any :class:`~altruism_mj.games.room.RoomConfig` field (``door_width``,
    ``speed``, ``timestep``, ``robot``, ...), ``w`` (default 0.5), ``render_mode``, ``camera``,
    ``width``, ``height``. ``robot="diff_drive"`` (with ``timestep=0.002``) puts five
    two-wheeled robots on the floor instead of point masses; the rules are the same, and a
    crash is judged between the hull spheres' centres.

    **Reset options**: ``{"starts": (5, 2) array}`` or ``{"test": k}`` (test game k of the
    current test set, v2 since issue 14); otherwise random starts (at least 5 m from the door,
    no overlaps).

    **State**: ``state()`` is the x, y of the five robots (robots that left are parked outside).

    **Versions**: v0 — first release (the ``diff_drive`` robot option added without a
    version bump: the default game is unchanged).
    """

    metadata: ClassVar[dict[str, Any]] = {**BatchOfOneEnv.metadata, "name": "room_v0"}

    game = "room"

    def _spaces(self) -> tuple[spaces.Space, spaces.Space, spaces.Box]:
        """Bounded by the scene: robots stay in the room or at their parking spots outside it
        (within 2.5 m of the walls), so no distance exceeds the diagonal of that area."""
        extent = ROOM + 5.0  # the room and its parking rows, m
        reach = float(np.hypot(extent, extent))
        far = max(reach, self.config.absent_distance)
        low, high = np.r_[np.full(4, -far), 0.0], np.r_[np.full(4, reach), reach]
        observation = spaces.Box(low, high, dtype=np.float64)
        state = spaces.Box(-2.5, ROOM + 2.5, shape=(10,), dtype=np.float64)
        return spaces.Discrete(2), observation, state

    def _action(self, actions: dict[str, Any]) -> PlanarAction:
        go = [[int(np.asarray(actions.get(a, 0)).reshape(-1)[0]) for a in AGENTS]]
        return self.batch_action(self._batch, np.array(go))

    @classmethod
    def batch_action(cls, core: Any, actions: np.ndarray) -> PlanarAction:
        """Go (1) or stop (anything else) per robot, (n_envs, 5); going heads for the door."""
        actions = np.asarray(actions)
        go = actions.reshape(actions.shape[0], actions.shape[1]).astype(np.int64) == 1
        return PlanarAction(door_heading(core.agent_xy()), go)

    def _agent_infos(self, result: Any) -> list[dict[str, Any]]:
        exited, crashed = self._batch.exited()[0], self._batch.crashed()[0]
        return [
            {"exited": bool(exited[i]), "crashed": bool(crashed[i])} for i in range(len(AGENTS))
        ]

    def state(self) -> np.ndarray:
        return self._batch.agent_xy()[0].reshape(-1).copy()
