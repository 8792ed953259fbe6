"""The share of one batch training's wall time spent in MuJoCo's ``Batch.step``, in-process.

Why: on a shared host the training rate of one commit moves by a third from run to run (the
same code read 247 k and 354 k steps per CPU second in one hour), far more than a change to the
trainer's own work. Both the physics and the rest slow down together, so their ratio holds
still: this times every ``mujoco.batch.Batch.step`` call inside a real training, every step of
a ``BatchedSim.stepper`` (whose steps after the first call the batch's C step directly) and
every ``BatchedSim.step_unchecked`` (the room's fused step), and prints the share of the wall
time it took, and the seconds spent outside it (the trainer: learner, rules, bookkeeping, the
wrappers around the physics).
Compare commits by running it alternately from each one's tree:

    PYTHONPATH=../old python benchmarks/physics_share.py hallway 16 400

The kernels' first calls and a short warm-up training run before the timed one, as the bench's
workers do; one MuJoCo thread.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import mujoco.batch
import numpy as np
from training_rate import quick_batch  # this folder is the script's first import path

from altruism_mj.physics import BatchedSim


def main() -> None:
    args, exp, learning, genes = quick_batch(__doc__.splitlines()[0])

    inside = [0.0]
    step = mujoco.batch.Batch.step
    stepper = getattr(BatchedSim, "stepper", None)  # absent before e57de81
    depth = [0]  # a stepper's first call is Batch.step: timed once, not twice

    def timed(call: Callable[..., None]) -> Callable[..., None]:
        def timed_call(*args: Any, **options: Any) -> None:
            depth[0] += 1
            start = time.perf_counter()
            try:
                call(*args, **options)
            finally:
                depth[0] -= 1
                if not depth[0]:
                    inside[0] += time.perf_counter() - start

        return timed_call

    def timed_stepper(sim: BatchedSim, ids: np.ndarray | None) -> Callable[[int], None]:
        assert stepper is not None
        return timed(stepper(sim, ids))

    unchecked = getattr(BatchedSim, "step_unchecked", None)  # absent before round 12
    mujoco.batch.Batch.step = timed(step)  # type: ignore[method-assign]
    if stepper is not None:
        BatchedSim.stepper = timed_stepper  # type: ignore[method-assign]
    if unchecked is not None:
        BatchedSim.step_unchecked = timed(unchecked)  # type: ignore[method-assign]
    started = time.perf_counter()
    trained = learning.train(exp, genes, np.random.SeedSequence(1).spawn(args.batch))
    wall = time.perf_counter() - started
    mujoco.batch.Batch.step = step  # type: ignore[method-assign]
    if stepper is not None:
        BatchedSim.stepper = stepper  # type: ignore[method-assign]
    if unchecked is not None:
        BatchedSim.step_unchecked = unchecked  # type: ignore[method-assign]
    print(
        f"{args.game} batch {args.batch}: physics share {inside[0] / wall:.3f}, outside "
        f"{wall - inside[0]:.2f} s of {wall:.2f} s ({trained.env_steps / wall / 1e3:.0f} k steps/s)"
    )


if __name__ == "__main__":
    main()
