"""A thin batched-physics layer over ``mujoco.batch.Batch``.

It owns n independent simulations of one model in lockstep, exposes live ``(n, ...)`` views
of qpos, qvel and ctrl, and resolves element names to addresses once, so game code never uses
magic indices. Games build their rules on top of it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import mujoco
import mujoco.batch
import numpy as np

from altruism_mj.errors import ModelError


class BatchedSim:
    """n simulations of ``model``; controls are held over ``substeps`` physics steps."""

    def __init__(self, model: mujoco.MjModel, n_envs: int, substeps: int, nthread: int = 0):
        if n_envs < 1:
            raise ValueError("n_envs must be at least 1")
        self.model = model
        self.n_envs = n_envs
        self.substeps = substeps
        self.batch = mujoco.batch.Batch(model, n_envs, nthread=nthread, persistent=True)
        self.qpos = self.batch.bind("qpos")
        self.qvel = self.batch.bind("qvel")
        self.ctrl = self.batch.bind("ctrl")
        #: the (n, nstate) state rows; qpos, qvel and ctrl are views of parts of them
        self.state = self.batch.state
        #: ``step(nstep)`` of every simulation: each control step's call, checked once
        self._step_every = self.stepper(None)

    def state_columns(self, field: str, addresses: Sequence[int] | np.ndarray) -> np.ndarray:
        """Columns of :attr:`state` holding ``field[addresses]``, for one gather of many fields.

        ``field`` is one of the bound state fields (``"qpos"``, ``"qvel"``, ``"ctrl"``).
        """
        view = {"qpos": self.qpos, "qvel": self.qvel, "ctrl": self.ctrl}[field]
        offset, rest = divmod(view.ctypes.data - self.state.ctypes.data, view.itemsize)
        addresses = np.asarray(addresses, dtype=np.int64)
        if rest or view.strides != self.state.strides or offset < 0:
            raise ModelError(f"'{field}' is not a view of the batch's state rows")
        if ((addresses < 0) | (addresses >= view.shape[1])).any():
            raise ModelError(f"address out of range for '{field}' of size {view.shape[1]}")
        return offset + addresses

    def joint_qpos_address(self, names: Sequence[str]) -> np.ndarray:
        return np.array(
            [self.model.jnt_qposadr[self._id(mujoco.mjtObj.mjOBJ_JOINT, n)] for n in names]
        )

    def joint_dof_address(self, names: Sequence[str]) -> np.ndarray:
        return np.array(
            [self.model.jnt_dofadr[self._id(mujoco.mjtObj.mjOBJ_JOINT, n)] for n in names]
        )

    def actuator_ids(self, names: Sequence[str]) -> np.ndarray:
        return np.array([self._id(mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in names])

    def _id(self, obj: mujoco.mjtObj, name: str) -> int:
        index = mujoco.mj_name2id(self.model, obj, name)
        if index < 0:
            raise ModelError(
                f"model has no {obj.name.removeprefix('mjOBJ_').lower()} named '{name}'"
            )
        return index

    def reset(self, ids: np.ndarray) -> None:
        """Reset the given simulations to the model defaults; the caller then writes the state."""
        if len(ids):
            self.batch.reset(ids, stage=mujoco.mjtStage.mjSTAGE_NONE)

    def forward(self, ids: np.ndarray) -> None:
        if len(ids):
            self.batch.forward(ids)

    def step(self, ids: np.ndarray | None = None) -> None:
        """Advance the given simulations (default all) by one control period.

        ``ids`` are sorted and unique, so all of them is passed as None: the batch then skips
        validating them, which costs more than stepping a few cheap simulations. Every
        simulation steps through :meth:`stepper`, whose later calls skip ``Batch.step``'s
        Python wrapper too (four of the hallway's seventeen Python-level calls a control step).
        """
        if ids is None or len(ids) == self.n_envs:
            self._step_every(self.substeps)
        elif len(ids):
            self.batch.step(ids, nstep=self.substeps)

    def stepper(self, ids: np.ndarray | None) -> Callable[[int], None]:
        """``step(nstep)``: ``batch.step(ids, nstep=nstep)``, the ids validated once.

        Why: ``Batch.step`` checks its ids in Python at every call (about 9 us, which is more
        than one physics step of a few of the room's simulations), and the room's near rooms
        make ten single physics steps a control period with the same ids. The first call is
        the public one, which validates them; the later ones call the batch's C step directly
        (``Batch._b.step``, what ``Batch.step`` calls once its ids are valid) and raise the
        batch's own ``SimulationError`` if a simulation failed. A mujoco whose ``Batch`` has
        no such step gets the public call every time. ``ids`` sorted and unique, as for
        :meth:`step`.
        """
        batch = self.batch
        ids32 = None if ids is None or len(ids) == self.n_envs else ids.astype(np.int32)
        raw = getattr(getattr(batch, "_b", None), "step", None)
        stage = int(mujoco.mjtStage.mjSTAGE_NONE)
        validated = False

        def step(nstep: int) -> None:
            nonlocal validated
            if raw is None or not validated:
                batch.step(ids32, nstep=nstep)
                validated = True
                return
            failed = raw(ids32, nstep, stage)
            if failed:
                batch._check(ids32, failed)

        return step

    def get_data(self, env: int) -> mujoco.MjData:
        """A full MjData of one simulation, for rendering or inspection (not for hot paths)."""
        return self.batch.get_data(env)
