"""A thin batched-physics layer over ``mujoco.batch.Batch``.

It owns n independent simulations of one model in lockstep, exposes live ``(n, ...)`` views
of qpos, qvel and ctrl, and resolves element names to addresses once, so game code never uses
magic indices. Games build their rules on top of it.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from types import ModuleType

import mujoco
import mujoco.batch
import numpy as np

from altruism_mj.errors import ModelError


def _mask_error(ids: np.ndarray) -> ValueError:
    """Boolean ids are refused: ``Batch.step`` would take them silently (mujoco 4.2.0), and a
    mask of every simulation's length would read as all of them."""
    return ValueError(
        "BatchedSim steps simulation ids (sorted, unique integers), got a boolean mask of "
        f"{len(ids)}: pass np.flatnonzero(mask)"
    )


@functools.cache
def _batch_ids() -> ModuleType:
    """:mod:`altruism_mj.batch_ids`, imported on first use (numba's import is 0.3 s)."""
    from altruism_mj import batch_ids

    return batch_ids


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
        #: the batch's C step (``Batch._b.step``) where mujoco has it, for step_unchecked
        self._raw_step = getattr(getattr(self.batch, "_b", None), "step", None)
        self._stage = int(mujoco.mjtStage.mjSTAGE_NONE)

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
        simulation steps through :meth:`stepper`, whose calls skip ``Batch.step``'s Python
        wrapper (four of the hallway's seventeen Python-level calls a control step).
        """
        if ids is None:
            self._step_every(self.substeps)
            return
        try:  # no call on the hot path: an attribute read
            mask = ids.dtype.kind == "b"
        except AttributeError:  # a list or tuple of ids
            mask = False
        if mask:
            raise _mask_error(ids)
        if len(ids) == self.n_envs:
            self._step_every(self.substeps)
        elif len(ids):
            self.stepper(ids)(self.substeps)

    def step_unchecked(self, ids: np.ndarray, nstep: int) -> None:
        """``nstep`` physics steps of simulations ``ids``, which compiled code made the
        batch's own ids: int32, sorted, unique and in range (the room's fused step splits its
        rooms so, in a kernel). Nothing of :meth:`stepper`'s checks runs (about ten Python
        calls a step that a near room's single physics steps would pay each); the batch's C
        step is called directly and raises the batch's ``SimulationError`` if a simulation
        failed. Where mujoco's ``Batch`` has no such step, the public one checks the ids."""
        raw = self._raw_step
        if raw is None:
            self.batch.step(ids, nstep=nstep)
            return
        failed = raw(ids, nstep, self._stage)
        if failed:
            self.batch._check(ids, failed)

    def stepper(self, ids: np.ndarray | None) -> Callable[[int], None]:
        """``step(nstep)``: ``batch.step(ids, nstep=nstep)``, the ids validated once.

        Why: ``Batch.step`` checks its ids in Python at every call (about 9 us, which is more
        than one physics step of a few of the room's simulations), and the room's near rooms
        make ten single physics steps a control period with the same ids. The ids are checked
        here once, in one compiled call (:mod:`altruism_mj.batch_ids`), and every call goes
        to the batch's C step directly (``Batch._b.step``, what ``Batch.step`` calls once its
        ids are valid), raising the batch's own ``SimulationError`` if a simulation failed.
        Ids the check cannot vouch for (not integers, out of order, none) go through the public
        call at every call, which validates them (and raises its own error), as does every
        call where mujoco's ``Batch`` has no such step; all simulations (None) make their first
        call the public one. ``ids`` sorted and unique, as for :meth:`step`.
        """
        try:  # as in step: an attribute read, no call (the room asks once a near period)
            mask = ids.dtype.kind == "b"  # type: ignore[union-attr]
        except AttributeError:  # None, or a list or tuple of ids
            mask = False
        if mask:
            raise _mask_error(ids)  # type: ignore[arg-type]
        batch = self.batch
        raw = getattr(getattr(batch, "_b", None), "step", None)
        stage = int(mujoco.mjtStage.mjSTAGE_NONE)
        if ids is not None and len(ids) != self.n_envs:  # some of them
            some = self._narrowed(ids)
            if some is None or raw is None:
                return functools.partial(batch.step, ids)  # step(nstep), checked every call

            def step_some(nstep: int) -> None:
                failed = raw(some, nstep, stage)
                if failed:
                    batch._check(some, failed)

            return step_some
        validated = False  # all of them: the first call public, the later ones direct

        def step(nstep: int) -> None:
            nonlocal validated
            if raw is None or not validated:
                batch.step(None, nstep=nstep)
                validated = True
                return
            failed = raw(None, nstep, stage)
            if failed:
                batch._check(None, failed)

        return step

    def _narrowed(self, ids: np.ndarray) -> np.ndarray | None:
        """``ids`` as the batch's int32 ids, checked in one compiled call; None where the
        public ``Batch.step`` must check them (see :meth:`stepper`)."""
        if not isinstance(ids, np.ndarray) or ids.ndim != 1 or ids.dtype.kind != "i":
            return None
        if not len(ids):
            return None
        out = np.empty(len(ids), dtype=np.int32)
        return out if _batch_ids().narrow(ids, self.n_envs, out) else None

    def get_data(self, env: int) -> mujoco.MjData:
        """A full MjData of one simulation, for rendering or inspection (not for hot paths)."""
        return self.batch.get_data(env)
