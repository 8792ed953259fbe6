"""Leaving a Room as a PettingZoo ``ParallelEnv`` (``room-v0``)."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from altruism_mj.envs.base import BatchOfOneEnv
from altruism_mj.games.room import AGENTS, REWARD_TERMS, RoomBatch, RoomConfig, door_heading
from altruism_mj.games.room.testset import room_tests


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
    reward), ``exited``, ``crashed`` and ``success``.

    **Episode end**: terminated when no robot is left in the room; truncated at 80 s.
    Agents stay in ``agents`` until the game ends, so every robot sees the final reward.

    **Arguments**: any :class:`~altruism_mj.games.room.RoomConfig` field (``door_width``,
    ``speed``, ``timestep``, ``robot``, ...), ``w`` (default 0.5), ``render_mode``, ``camera``,
    ``width``, ``height``. ``robot="diff_drive"`` (with ``timestep=0.002``) puts five
    two-wheeled robots on the floor instead of point masses; the rules are the same, and a
    crash is judged between the hull spheres' centres.

    **Reset options**: ``{"starts": (5, 2) array}`` or ``{"test": k}``; otherwise random starts
    (at least 5 m from the door, no overlaps).

    **State**: ``state()`` is the x, y of the five robots (robots that left are parked outside).

    **Versions**: v0 — first release (the ``diff_drive`` robot option added without a
    version bump: the default game is unchanged).
    """

    metadata: ClassVar[dict[str, Any]] = {**BatchOfOneEnv.metadata, "name": "room_v0"}

    env_id = "room-v0"
    config_class = RoomConfig
    batch_class = RoomBatch
    agent_names = AGENTS
    test_starts = staticmethod(room_tests)
    start_shape = (5, 2)

    def _spaces(self) -> tuple[spaces.Space, spaces.Space, spaces.Box]:
        observation = spaces.Box(-np.inf, np.inf, shape=(5,), dtype=np.float64)
        state = spaces.Box(-np.inf, np.inf, shape=(10,), dtype=np.float64)
        return spaces.Discrete(2), observation, state

    def _observations(self) -> dict[str, np.ndarray]:
        obs = self._batch.observations()[0]
        return {a: obs[i].copy() for i, a in enumerate(AGENTS)}

    def step(self, actions: dict[str, Any]):
        if not self.agents:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        go = np.array([[int(np.asarray(actions.get(a, 0)).reshape(-1)[0]) == 1 for a in AGENTS]])
        heading = door_heading(self._batch.agent_xy())
        result = self._batch.step(heading, go)
        rewards = {a: float(result.reward[0, i]) for i, a in enumerate(AGENTS)}
        exited, crashed = self._batch.exited()[0], self._batch.crashed()[0]
        infos = {
            a: {
                **{t: float(result.terms[t][0, i]) for t in REWARD_TERMS},
                "exited": bool(exited[i]),
                "crashed": bool(crashed[i]),
                "success": bool(result.success[0]),
            }
            for i, a in enumerate(AGENTS)
        }
        terminations, truncations = self._finish(
            bool(result.terminated[0]), bool(result.truncated[0])
        )
        return self._observations(), rewards, terminations, truncations, infos

    def state(self) -> np.ndarray:
        return self._batch.agent_xy()[0].reshape(-1).copy()
