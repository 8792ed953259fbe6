"""The Markov Stag Hunt as a PettingZoo ``ParallelEnv`` (``stag_hunt-v0``)."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from altruism_mj.envs.base import BatchOfOneEnv
from altruism_mj.games.stag_hunt import AGENTS


class StagHuntEnv(BatchOfOneEnv):
    """Markov Stag Hunt, version 0.

    **Agents**: ``nora``, ``jean``, ``ivan``: planar robots that move along a heading at
    ``speed`` (4 m/s) on a 50 × 50 m field with a stag (needs two hunters) and a berry patch.

    **Observation** (per agent, ``Box(0, 50, (6,))``): x, y of nora, jean and ivan, m. There is
    no communication: every agent sees positions only (the same vector).

    **Action** (per agent, ``Box(-π, π, (1,))``): the heading in rad, held for
    ``control_period`` (0.5 s). A committed agent no longer moves.

    **Rewards** (terminal only): R_i = w R_ind + (1 − w) R_team with R_ind the stag share
    (10 split among ≥ 2 hunters), −2 for a lone hunter, 4 for berries, 0 uncommitted.
    ``infos[agent]`` holds ``stag_share``, ``lone_hunter``, ``berries``, ``team`` (they sum
    exactly to the reward), ``committed`` (0 none, 1 stag, 2 berries), ``success`` and
    ``individual``, the agent's R_ind paid in the step (its payoff in the last step, 0 before);
    summed over an episode it is the agent's R_ind (:mod:`altruism_mj.altruism`).

    **Episode end**: terminated when every agent has committed (arrived within
    ``capture_radius`` of a goal); truncated at 30 s. Both pay the terminal rewards.

    **Arguments**: any :class:`~altruism_mj.games.stag_hunt.StagHuntConfig` field, ``w``
    (default 0.5), ``render_mode``, ``camera``, ``width``, ``height``.

    **Reset options**: ``{"starts": (3, 2) array}`` or ``{"test": k}``; otherwise random starts.

    **State**: ``state()`` is the six coordinates followed by the three commitment codes.

    **Versions**: v0 — first release.
    """

    metadata: ClassVar[dict[str, Any]] = {**BatchOfOneEnv.metadata, "name": "stag_hunt_v0"}

    game = "stag_hunt"

    def _spaces(self) -> tuple[spaces.Space, spaces.Space, spaces.Box]:
        size = self.config.field_size
        action = spaces.Box(-np.pi, np.pi, shape=(1,), dtype=np.float64)
        observation = spaces.Box(0.0, size, shape=(6,), dtype=np.float64)
        low, high = np.r_[np.zeros(6), np.zeros(3)], np.r_[np.full(6, size), np.full(3, 2.0)]
        return action, observation, spaces.Box(low, high, dtype=np.float64)

    @classmethod
    def batch_observations(cls, core: Any) -> np.ndarray:
        """Every agent sees the same six coordinates, clipped to the field (a committed agent
        can stand just outside it)."""
        xy = np.clip(core.observations(), 0.0, core.config.field_size)
        return np.broadcast_to(xy[:, None], (xy.shape[0], len(AGENTS), xy.shape[1]))

    def _agent_infos(self, result: Any) -> list[dict[str, Any]]:
        committed = self._batch.committed[0]
        return [{"committed": int(committed[i])} for i in range(len(AGENTS))]

    def state(self) -> np.ndarray:
        xy = np.clip(self._batch.observations()[0], 0.0, self.config.field_size)
        return np.r_[xy, self._batch.committed[0].astype(np.float64)]
