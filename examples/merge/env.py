"""The merge as a PettingZoo ``ParallelEnv`` (``merge-v0``), over a batched core of one game."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces

from altruism_mj.envs.base import BatchOfOneEnv
from examples.merge.core import AGENTS, REWARD_TERMS


class MergeEnv(BatchOfOneEnv):
    """Merge, version 0 (the spec sheet is :mod:`examples.merge.core`).

    **Agents**: ``ada`` (left lane) and ``bo`` (right lane): 1 kg sliders (a = F/m − 0.1 v)
    whose lanes merge at x = 8; the finish line is at x = 14.

    **Observation** (per agent, ``Box(4,)`` float64, bounded by the physics): own x (m), own
    velocity (m/s), partner x minus own x (m), partner velocity (m/s).

    **Action** (per agent, ``Box(-3, 3, (1,))``): the force in N, held for ``control_period``
    (0.2 s; the physics steps at ``timestep``, 0.05 s). A finished agent's force is ignored.

    **Rewards**: ``w R_ind + (1 − w) R_team`` for each of the three ``infos`` terms, which sum
    exactly to the reward: ``progress`` (decrease of the distance to the line), ``finish``
    (+10 first, +6 second) and ``collision`` (−5 each when the gap in the merged lane falls
    below 1 m). ``infos[agent]["individual"]`` is the agent's own R_ind of the step.

    **Episode end**: terminated when both have finished (``infos[agent]["success"]``) or on a
    collision (``infos[agent]["collided"]``); truncated after ``max_episode_seconds`` (10 s).

    **Arguments**: any :class:`~examples.merge.core.MergeConfig` field, ``w`` (default 0.5),
    ``render_mode`` (``"rgb_array"`` or None), ``camera`` ("angled" or "top"), ``width`` and
    ``height`` of frames.

    **Reset options**: ``{"starts": (x_ada, x_bo)}`` or ``{"test": k}`` for test game k of the
    fixed test set; otherwise random starts drawn from the seed.

    **State**: ``state()`` is (x_ada, x_bo, v_ada, v_bo).

    **Versions**: v0 — first release.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "name": "merge_v0",
        "render_modes": ["rgb_array"],
        "render_fps": 30,
    }

    game = "merge"

    def _spaces(self) -> tuple[spaces.Space, spaces.Space, spaces.Box]:
        """Bounded by the physics: from rest, |v| stays below the terminal speed F/(m b), so no
        agent gets further from its start than that speed times the episode."""
        model = self._batch.sim.model
        limit = float(model.actuator_ctrlrange[0, 1])
        dof = self._batch.v_address[0]
        mass = float(model.body_mass[model.dof_bodyid[dof]])
        speed = limit / (mass * float(model.dof_damping[dof]))
        cfg = self.config
        reach = speed * cfg.max_episode_seconds
        x_lo, x_hi = cfg.start_range[0] - reach, cfg.start_range[1] + reach
        span = x_hi - x_lo
        low, high = np.array([x_lo, -speed, -span, -speed]), np.array([x_hi, speed, span, speed])
        action = spaces.Box(-limit, limit, shape=(1,), dtype=np.float64)
        observation = spaces.Box(low, high, dtype=np.float64)
        state_low, state_high = np.r_[x_lo, x_lo, -speed, -speed], np.r_[x_hi, x_hi, speed, speed]
        return action, observation, spaces.Box(state_low, state_high, dtype=np.float64)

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
        collided = bool(self._batch.collided[0])
        infos = {
            a: {
                **{t: float(result.terms[t][0, i]) for t in REWARD_TERMS},
                "individual": float(result.individual[0, i]),
                "success": bool(result.success[0]),
                "collided": collided,
                "finished": bool(self._batch.finished[0, i]),
            }
            for i, a in enumerate(AGENTS)
        }
        terminations, truncations = self._finish(terminated, truncated)
        return observations, rewards, terminations, truncations, infos

    def state(self) -> np.ndarray:
        return self._batch.state()[0].copy()
