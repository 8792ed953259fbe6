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
from altruism_mj.robots import SLIDER_INTERFACE, planar_robot


class Lockstep:
    """``n_envs`` games of ``config`` on one :class:`BatchedSim` of ``model``."""

    def __init__(self, n_envs: int, config: Any, model: mujoco.MjModel, nthread: int = 0):
        self.config = config
        self.n_envs = n_envs
        self.sim = BatchedSim(model, n_envs, config.substeps, nthread=nthread)
        self.w = np.full(n_envs, 0.5)
        self.steps = np.zeros(n_envs, dtype=np.int64)
        # the state row a reset to the model's defaults leaves (at rest, no control): clear()
        self.sim.reset(np.arange(n_envs))
        self._reset_row = self.sim.state[0].copy()

    def clear(self, ids: np.ndarray) -> None:
        """Reset environments ``ids`` to the model's defaults by writing their state rows; the
        caller then writes the start (qpos, controls).

        A simulation is its state row (``mujoco.batch`` loads it into an MjData at every call),
        so the row a model-default reset leaves is the whole reset: MuJoCo's own reset and
        forward (about 100 us a call) give the same next steps bit for bit
        (``tests/test_fused_step.py``). The derived fields (xpos, contacts) are then those of
        the last call until the next step: no core reads them between a reset and a step.
        """
        self.sim.state[ids] = self._reset_row

    def time(self) -> np.ndarray:
        """(n_envs,) seconds since each environment's episode began."""
        return self.steps * self.config.control_period


class PlanarLockstep(Lockstep):
    """A lockstep batch of planar robots, driven through the driver of ``config.robot``."""

    #: whether, with compiled kernels, every step and reset of this core drops the kept
    #: positions (:meth:`forget_positions`), so that :meth:`positions_now` may keep a read
    keeps_positions = False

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
        # a driver whose positions a kernel reads from the state rows (the planar driver)
        self._compiled_rows = bool(getattr(self.driver, "compiled_rows", False))
        self._positions_kept: np.ndarray | None = None  # positions_now()'s, where kept

    def agent_xy(self, ids: np.ndarray | None = None) -> np.ndarray:
        """(n_envs, n_agents, 2) world x and y, m (rows ``ids`` only when given).

        A core with compiled kernels (``kernels = "numba"``) reads them in one compiled call
        where its driver offers it (``positions``), the same numbers: a control step reads
        them three or four times."""
        if self._compiled_rows and getattr(self, "kernels", None) == "numba":
            return self.driver.positions(ids)  # type: ignore[attr-defined]
        return self.driver.xy(ids)

    def positions_now(self) -> np.ndarray:
        """:meth:`agent_xy` of every environment, without reading them again where the last
        compiled step left them (:meth:`keep_positions`).

        Why: a hierarchical control step reads the positions before its physics three times
        (the LLPs' headings, the rules' start, the HLPs' inputs at decisions), and a compiled
        step reads the positions after it anyway. A core that :attr:`keeps_positions` keeps
        what it read here too, until its next step or reset. Treat the array as read-only; a
        caller that writes the state rows some other way (the driver's ``place`` or
        ``set_pose``) calls :meth:`forget_positions` first."""
        kept = self._positions_kept
        if kept is None:
            kept = self.agent_xy()
            if self.keeps_positions and getattr(self, "kernels", None) == "numba":
                self._positions_kept = kept  # until the next step or reset
        return kept

    def keep_positions(self, xy: np.ndarray) -> None:
        """Keep ``xy`` (n_envs, n_agents, 2), the positions a compiled step just read from the
        state rows, for :meth:`positions_now`."""
        self._positions_kept = xy

    def forget_positions(self) -> None:
        """Drop the kept positions: every step and reset but the compiled one calls this."""
        self._positions_kept = None

    def clear(self, ids: np.ndarray) -> None:
        """:meth:`Lockstep.clear`, the kept positions dropped."""
        self.forget_positions()
        super().clear(ids)

    def agent_vel(self, ids: np.ndarray | None = None) -> np.ndarray:
        """(n_envs, n_agents, 2) world-frame velocity, m/s (rows ``ids`` only when given)."""
        return self.driver.velocity(ids)

    def agent_yaw(self) -> np.ndarray:
        """(n_envs, n_agents) body yaw, rad."""
        return self.driver.yaw()


class SliderLockstep(Lockstep):
    """A lockstep batch of two sliders on one axis (the hallway, the merge example): each
    agent a slider robot with one slide joint and one force actuator.

    It owns what two racers on a line share: the joint and actuator addresses, positions and
    velocities, the SPEC 2.1 observation (own x, own v, partner x - own x, partner v) in one
    gather, and a reset at rest. Subclasses set ``agents`` and add their rules and their own
    per-game state to :meth:`reset`.
    """

    agents: tuple[str, ...]
    n_agents = 2
    obs_size = 4

    def __init__(self, n_envs: int, config: Any, model: mujoco.MjModel, nthread: int = 0):
        super().__init__(n_envs, config, model, nthread)
        joints = [f"{a}/{SLIDER_INTERFACE.joints[0]}" for a in self.agents]
        self.x_address = self.sim.joint_qpos_address(joints)
        self.v_address = self.sim.joint_dof_address(joints)
        self._u_ids = self.sim.actuator_ids(
            [f"{a}/{SLIDER_INTERFACE.actuators[0]}" for a in self.agents]
        )
        self._max_steps = config.max_steps
        # read-only constants the rules hand out where nothing happened, without allocating
        self._zeros = np.zeros((n_envs, 2))
        self._false = np.zeros(n_envs, dtype=bool)
        for constant in (self._zeros, self._false):
            constant.flags.writeable = False
        # observation (env, agent, k) is state column _obs_columns[agent, k]: own x, own v,
        # partner x (made relative in observations()), partner v; one gather
        x_col = self.sim.state_columns("qpos", self.x_address)
        v_col = self.sim.state_columns("qvel", self.v_address)
        self._obs_columns = np.array(
            [[x_col[i], v_col[i], x_col[1 - i], v_col[1 - i]] for i in range(2)]
        )
        self._x_state_columns = x_col

    def positions(self) -> np.ndarray:
        """(n_envs, 2) x of the two agents, m."""
        return self.sim.qpos[:, self.x_address]

    def velocities(self) -> np.ndarray:
        """(n_envs, 2) velocity along the axis, m/s."""
        return self.sim.qvel[:, self.v_address]

    def observations(self) -> np.ndarray:
        """(n_envs, 2, 4): own x, own v, partner x - own x, partner v (SPEC 2.1)."""
        obs = self.sim.state.take(self._obs_columns, axis=1)
        obs[..., 2] -= obs[..., 0]
        return obs

    def state(self) -> np.ndarray:
        """(n_envs, 4): the two x, then the two velocities."""
        return np.concatenate([self.positions(), self.velocities()], axis=1)

    def reset(self, ids: np.ndarray, starts: np.ndarray) -> None:
        """Put environments ``ids`` at rest at x = ``starts`` (len(ids), 2): :meth:`clear`,
        then the two x written into the state rows."""
        ids = np.asarray(ids, dtype=np.int64)
        if not len(ids):
            return
        self.clear(ids)
        self.sim.state[ids[:, None], self._x_state_columns] = starts
        self.steps[ids] = 0

    def sample_starts(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Training starts: both x uniform in ``config.start_range``, (n, 2)."""
        lo, hi = self.config.start_range
        return rng.uniform(lo, hi, size=(n, 2))

    def replay(
        self, time: np.ndarray, position: np.ndarray
    ) -> tuple[mujoco.MjModel, np.ndarray, np.ndarray]:
        """The model, frame times and per-frame qpos of one recorded game, from its x trace
        (T, 2) (NaN after the game ended): what the renderer plays back."""
        keep = ~np.isnan(position[:, 0])
        qpos = np.tile(self.sim.model.qpos0, (int(keep.sum()), 1))
        qpos[:, self.x_address] = position[keep]
        return self.sim.model, time[keep], qpos
