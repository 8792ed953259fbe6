"""What every batched core starts from: n independent games of one config in lockstep.

Each game (environment) has its own self-interest weight ``w``, so one batch can hold many GA
members, and its own step count, so each resets on its own. Planar games add their robots'
driver (point mass, diff drive or a registered kind) and the pose accessors on top of it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np

from altruism_mj.physics import BatchedSim
from altruism_mj.robots import planar_robot


class Lockstep:
    """``n_envs`` games of ``config`` on one :class:`BatchedSim` of ``model``."""

    def __init__(self, n_envs: int, config: Any, model: mujoco.MjModel, nthread: int = 0):
        self.config = config
        self.n_envs = n_envs
        self.sim = BatchedSim(model, n_envs, config.substeps, nthread=nthread)
        self.w = np.full(n_envs, 0.5)
        self.steps = np.zeros(n_envs, dtype=np.int64)

    def time(self) -> np.ndarray:
        """(n_envs,) seconds since each environment's episode began."""
        return self.steps * self.config.control_period


class PlanarLockstep(Lockstep):
    """A lockstep batch of planar robots, driven through the driver of ``config.robot``."""

    def __init__(
        self,
        n_envs: int,
        config: Any,
        model: mujoco.MjModel,
        agents: Sequence[str],
        nthread: int = 0,
    ):
        super().__init__(n_envs, config, model, nthread)
        _, driver = planar_robot(config.robot)
        self.driver = driver(self.sim, agents)  # point mass or diff drive: the same accessors

    def agent_xy(self, ids: np.ndarray | None = None) -> np.ndarray:
        """(n_envs, n_agents, 2) world x and y, m (rows ``ids`` only when given)."""
        return self.driver.xy(ids)

    def agent_vel(self, ids: np.ndarray | None = None) -> np.ndarray:
        """(n_envs, n_agents, 2) world-frame velocity, m/s (rows ``ids`` only when given)."""
        return self.driver.velocity(ids)

    def agent_yaw(self) -> np.ndarray:
        """(n_envs, n_agents) body yaw, rad."""
        return self.driver.yaw()
