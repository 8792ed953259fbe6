"""What a game gives ``altruism-mj bench`` for its physics limit: scene and training-like states.

The limit is raw MuJoCo stepping of the game's own model (timestep, contacts), every simulation
holding a constant control from a random training-like start. Only the game knows what such a
start is, so each game declares ``bench_scene(config) -> BenchScene`` next to its core; bench
only steps what it is given. Planar games pose and drive their robots through the robot's
registered driver (:func:`altruism_mj.robots.planar_robot`), on rows bench owns
(:class:`StateRows`), so the limit moves a robot exactly as the game does.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from altruism_mj.errors import ModelError
from altruism_mj.robots import SLIDER_INTERFACE, planar_robot

#: ``randomize(qpos (n, nq), ctrl (n, nu), rng)`` writes starts and constant controls in place.
Randomize = Callable[[np.ndarray, np.ndarray, np.random.Generator], None]


@dataclass(frozen=True)
class BenchScene:
    """One game's scene for the physics limit.

    ``substeps`` physics steps make one control period (bench steps whole periods);
    ``randomize`` fills qpos rows (from ``model.qpos0``) and ctrl rows (from zeros).
    """

    model: mujoco.MjModel
    substeps: int
    randomize: Randomize


class StateRows:
    """qpos, qvel and ctrl rows owned by the caller, seen by a robot driver as a ``BatchedSim``.

    A driver resolves names through ``model`` and the address helpers once, then writes
    ``qpos``/``qvel``/``ctrl`` at each call; :meth:`bind` points those at the arrays to write.
    """

    def __init__(self, model: mujoco.MjModel, substeps: int):
        self.model = model
        self.substeps = substeps
        self.bind(model.qpos0[None].copy(), np.zeros((1, model.nu)))

    def bind(self, qpos: np.ndarray, ctrl: np.ndarray, qvel: np.ndarray | None = None) -> None:
        self.qpos, self.ctrl = qpos, ctrl
        self.qvel = np.zeros((len(qpos), self.model.nv)) if qvel is None else qvel

    def joint_qpos_address(self, names: Sequence[str]) -> np.ndarray:
        return self.model.jnt_qposadr[self._ids(mujoco.mjtObj.mjOBJ_JOINT, names)]

    def joint_dof_address(self, names: Sequence[str]) -> np.ndarray:
        return self.model.jnt_dofadr[self._ids(mujoco.mjtObj.mjOBJ_JOINT, names)]

    def actuator_ids(self, names: Sequence[str]) -> np.ndarray:
        return self._ids(mujoco.mjtObj.mjOBJ_ACTUATOR, names)

    def _ids(self, obj: mujoco.mjtObj, names: Sequence[str]) -> np.ndarray:
        ids = np.array([mujoco.mj_name2id(self.model, obj, n) for n in names], dtype=np.int64)
        if (ids < 0).any():
            missing = names[int(np.flatnonzero(ids < 0)[0])]
            kind = obj.name.removeprefix("mjOBJ_").lower()
            raise ModelError(f"model has no {kind} named '{missing}'")
        return ids


class PlanarDrive:
    """Poses planar robots in caller-owned rows and commands them, through their driver.

    The driver is the one the game itself uses for ``robot`` (point mass, diff drive or a
    registered kind), so the limit's robots turn and drive as the game's do.
    """

    def __init__(
        self, model: mujoco.MjModel, substeps: int, robot: str | Path, agents: Sequence[str]
    ):
        interface, driver = planar_robot(robot)
        self.rows = StateRows(model, substeps)
        self.driver = driver(self.rows, agents, interface)

    def drive(
        self,
        qpos: np.ndarray,
        ctrl: np.ndarray,
        xy: np.ndarray,
        heading: np.ndarray,
        speed: float,
    ) -> None:
        """Put the robots at world ``xy`` (n, agents, 2) facing ``heading`` (n, agents), and
        command each to drive that way at ``speed``."""
        self.rows.bind(qpos, ctrl)
        self.driver.set_pose(np.arange(len(qpos)), xy, heading)
        self.driver.apply(heading, np.full(heading.shape, float(speed)))


__all__ = ["BenchScene", "PlanarDrive", "Randomize", "StateRows"]


def slider_scene(
    model: mujoco.MjModel, substeps: int, agents: Sequence[str], start_range: tuple[float, float]
) -> BenchScene:
    """The bench scene of a game of sliders (``SLIDER_INTERFACE``): every slider anywhere in
    ``start_range``, each pushed by a constant force drawn from its actuator's range."""
    slide = SLIDER_INTERFACE.joints[0]
    x = StateRows(model, substeps).joint_qpos_address([f"{a}/{slide}" for a in agents])
    lo, hi = start_range
    ctrl_lo, ctrl_hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]

    def randomize(qpos: np.ndarray, ctrl: np.ndarray, rng: np.random.Generator) -> None:
        qpos[:, x] = rng.uniform(lo, hi, size=(len(qpos), len(x)))
        ctrl[:] = rng.uniform(ctrl_lo, ctrl_hi, size=ctrl.shape)

    return BenchScene(model, substeps, randomize)
