"""A batch's simulation ids checked and narrowed to int32 in one compiled call.

Why: ``mujoco.batch.Batch.step`` checks its ids in Python at every call (shape, dtype, order,
uniqueness, range, then the narrowing: about 9 us and a dozen calls), and the room steps a
subset of its rooms (the far ones, and then the near ones substep by substep) at most control
steps. :func:`narrow` makes the same checks in one pass; ids it cannot vouch for (another dtype
or shape, out of order, out of range) go to ``Batch.step`` itself, which raises its own error.
"""

from __future__ import annotations

import numpy as np

from altruism_mj.kernels import kernel


@kernel
def narrow(ids: np.ndarray, nsim: int, out: np.ndarray) -> bool:
    """``out = ids`` as int32 when ``ids`` are sorted, unique and in [0, ``nsim``) (what
    ``Batch.step`` requires); False, with ``out`` partly written, when they are not."""
    for k in range(ids.shape[0]):
        v = ids[k]
        if v < 0 or v >= nsim or (k > 0 and v <= ids[k - 1]):
            return False
        out[k] = v
    return True


def compile_all() -> None:
    """Compile (or load from the disk cache) the kernel for the trainers' int64 ids."""
    narrow(np.zeros(1, dtype=np.int64), 1, np.zeros(1, dtype=np.int32))
