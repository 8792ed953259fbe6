"""The Continuous Hallway as a PettingZoo ``ParallelEnv`` (``hallway-v0``)."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from altruism_mj.envs.base import BatchOfOneEnv
from altruism_mj.games.hallway import AGENTS, REWARD_TERMS, HallwayBatch, HallwayConfig
from altruism_mj.games.hallway.testset import hallway_tests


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

    **Episode end**: terminated when the first agent crosses x = 15 (both agents leave);
    truncated after ``max_episode_seconds`` (80 s). ``infos[agent]["together"]`` tells the
    outcome.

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

    env_id = "hallway-v0"
    config_class = HallwayConfig
    batch_class = HallwayBatch
    agent_names = AGENTS
    test_starts = staticmethod(hallway_tests)
    start_shape = (2,)

    def _spaces(self) -> tuple[spaces.Space, spaces.Space, spaces.Box]:
        limit = float(self._batch.sim.model.actuator_ctrlrange[0, 1])
        action = spaces.Box(-limit, limit, shape=(1,), dtype=np.float64)
        observation = spaces.Box(-np.inf, np.inf, shape=(4,), dtype=np.float64)
        return action, observation, spaces.Box(-np.inf, np.inf, shape=(4,), dtype=np.float64)

    def _observations(self) -> dict[str, np.ndarray]:
        obs = self._batch.observations()[0]
        return {a: obs[i].copy() for i, a in enumerate(AGENTS)}

    def step(self, actions: dict[str, Any]):
        if not self.agents:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        force = np.array([[float(np.asarray(actions[a]).reshape(-1)[0]) for a in AGENTS]])
        result = self._batch.step(force)
        observations = self._observations()
        rewards = {a: float(result.reward[0, i]) for i, a in enumerate(AGENTS)}
        terminated, truncated = bool(result.terminated[0]), bool(result.truncated[0])
        infos = {
            a: {
                **{t: float(result.terms[t][0, i]) for t in REWARD_TERMS},
                "together": bool(result.together[0]),
            }
            for i, a in enumerate(AGENTS)
        }
        terminations, truncations = self._finish(terminated, truncated)
        return observations, rewards, terminations, truncations, infos

    def state(self) -> np.ndarray:
        return self._batch.state()[0].copy()
