"""The Continuous Hallway as a PettingZoo ``ParallelEnv`` (``hallway-v0``)."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from altruism_mj.envs.base import BatchOfOneEnv
from altruism_mj.games.hallway import AGENTS


class HallwayEnv(BatchOfOneEnv):
    """Continuous Hallway, version 0.

    **Agents**: ``sharon``, ``diana``: 1 kg sliders on a 15 m hall (a = F/m − 0.1 v).

    **Observation** (per agent, ``Box(4,)`` float64): own x (m), own velocity (m/s), partner x
    minus own x (m), partner velocity (m/s).

    **Action** (per agent, ``Box(-3, 3, (1,))``): the force in N, held for ``control_period``
    (default 0.1 s; the physics steps at ``timestep``, default 0.01 s).

    **Rewards**: per control step ``progress`` = w·(decrease of own distance to the line) and
    ``proximity`` = (1 − w)·0.01·exp(−(d/0.1)²); at the end ``finish_together`` = +15 to both
    when the gap is ≤ 0.3 m as the first agent crosses, else ``finish_alone`` = +3 to each
    agent that crossed. ``infos[agent]`` holds every term; they sum exactly to the reward.
    ``infos[agent]["individual"]`` is the agent's own reward R_ind earned in the step
    (unweighted progress plus its terminal reward); summed over an episode it is the agent's
    R_ind, the quantity the altruism measures compare (:mod:`altruism_mj.altruism`).

    **Episode end**: terminated when the first agent crosses x = 15 (both agents leave);
    truncated after ``max_episode_seconds`` (80 s). ``infos[agent]["success"]`` tells the
    outcome (``"together"`` is its v0 name, kept as an alias).

    **Arguments**: any :class:`~altruism_mj.games.hallway.HallwayConfig` field (``timestep``,
    ``control_period``, ``max_episode_seconds``, ``start_range``, ``robot`` ...), ``w``
    (default 0.5), ``render_mode`` (``"rgb_array"`` or None), ``camera`` ("angled" or "top"),
    ``width``/``height`` of frames.

    **Reset options**: ``{"starts": (x_sharon, x_diana)}`` or ``{"test": k}`` for test game k
    of the fixed test set; otherwise random starts drawn from the seed.

    **State**: ``state()`` is (x_sharon, x_diana, v_sharon, v_diana).

    **Versions**: v0 — first release.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "name": "hallway_v0",
        "render_modes": ["rgb_array"],
        "render_fps": 30,
    }

    game = "hallway"

    def _spaces(self) -> tuple[spaces.Space, spaces.Space, spaces.Box]:
        """The observation is left unbounded on purpose: the hall has no back wall, so x is
        bounded only by how far a robot can back away in an episode (terminal speed F/(m b) =
        30 m/s times 80 s, about 2.4 km), and a box that loose would mislead any learner that
        normalises by the space's bounds. The room and the stag hunt, whose walls and field do
        bound what an agent sees, declare their bounds."""
        limit = float(self._batch.sim.model.actuator_ctrlrange[0, 1])
        action = spaces.Box(-limit, limit, shape=(1,), dtype=np.float64)
        observation = spaces.Box(-np.inf, np.inf, shape=(4,), dtype=np.float64)
        return action, observation, spaces.Box(-np.inf, np.inf, shape=(4,), dtype=np.float64)

    def _agent_infos(self, result: Any) -> list[dict[str, Any]]:
        return [{"together": bool(result.success[0])} for _ in AGENTS]  # v0's name for success

    def state(self) -> np.ndarray:
        return self._batch.state()[0].copy()
