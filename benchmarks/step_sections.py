"""Where a hierarchical training's control step spends its wall time, section by section.

Why: a sampling profile spreads a control step's few hundred microseconds over hundreds of
frames, and a count of calls (``calls_per_step.py``) says nothing of their cost. This wraps
the trainer's parts (the physics calls, the core's ``advance`` and its pieces, the HLP's
``decide``, ``collect`` and ``finish``, the LLPs' ``heading``, the driver's commands and
position reads) with ``perf_counter`` and prints each one's own time (its wrapped callees'
taken out) per control step; the rest is the trainer's loop and whatever it calls unwrapped.
Each wrapper costs about half a microsecond, counted in its caller's time.

    python benchmarks/step_sections.py stag_hunt 4 300

The kernels' first calls and a warm-up training run before the timed one; one MuJoCo thread.
A section a commit does not have (a method it lacks) is left out.
"""

from __future__ import annotations

import importlib
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

import mujoco.batch
import numpy as np
from training_rate import quick_batch  # this folder is the script's first import path

from altruism_mj import robots
from altruism_mj.physics import BatchedSim
from training.learners import hierarchical

#: the core's methods timed, where the core has them
CORE_SECTIONS = (
    "advance", "reset", "move", "_judge", "_near_period", "_may_touch", "observations",
    "_compiled_judge", "_park",
)  # fmt: skip

own: dict[str, float] = defaultdict(float)
calls: dict[str, int] = defaultdict(int)
stack: list[float] = []  # the time of each open section's wrapped callees


def timed(label: str, call: Callable[..., Any]) -> Callable[..., Any]:
    """``call``, its own time (less its wrapped callees') added to ``own[label]``."""

    def section(*args: Any, **options: Any) -> Any:
        stack.append(0.0)
        start = time.perf_counter()
        try:
            return call(*args, **options)
        finally:
            spent = time.perf_counter() - start
            own[label] += spent - stack.pop()
            calls[label] += 1
            if stack:
                stack[-1] += spent

    return section


def wrap(owner: Any, name: str, label: str) -> None:
    if hasattr(owner, name):
        setattr(owner, name, timed(label, getattr(owner, name)))


def main() -> None:
    args, exp, learning, genes = quick_batch(__doc__.splitlines()[0])
    learning.train(exp, genes, np.random.SeedSequence(1).spawn(args.batch))  # warm-up

    wrap(mujoco.batch.Batch, "step", "physics: Batch.step")
    stepper = BatchedSim.stepper

    def timed_stepper(sim: BatchedSim, ids: np.ndarray | None) -> Callable[[int], None]:
        return timed("physics: a stepper's steps", stepper(sim, ids))

    BatchedSim.stepper = timed_stepper  # type: ignore[method-assign]
    core = importlib.import_module(f"altruism_mj.games.{args.game}.core")
    classes = [
        c
        for c in vars(core).values()
        if isinstance(c, type) and c.__module__ == core.__name__ and hasattr(c, "advance")
    ]
    for cls in classes:
        for name in CORE_SECTIONS:
            wrap(cls, name, f"core.{name}")
    for name in ("decide", "collect", "finish"):
        wrap(hierarchical.HighLevelPolicy, name, f"hlp.{name}")
    wrap(hierarchical.LowLevelPolicies, "heading", "llp.heading")
    for name in ("command", "xy", "positions", "park", "stop_outside"):
        wrap(robots.PlanarDriver, name, f"driver.{name}")

    start = time.perf_counter()
    learning.train(exp, genes, np.random.SeedSequence(1).spawn(args.batch))
    wall = time.perf_counter() - start
    steps = calls.get("core.advance", 0)
    if not steps:
        raise SystemExit("no control steps counted: the core has no advance()")
    print(f"{args.game} batch {args.batch}, {args.episodes} episodes: {steps} control steps, "
          f"{wall:.2f} s, {wall / steps * 1e6:.0f} us a control step")  # fmt: skip
    rest = wall
    for label, seconds in sorted(own.items(), key=lambda kv: -kv[1]):
        rest -= seconds
        print(f"  {label:28s} {seconds / wall:6.1%} {calls[label] / steps:6.2f} a step "
              f"{seconds / steps * 1e6:7.1f} us a step")  # fmt: skip
    print(
        f"  {'the trainer (the rest)':28s} {rest / wall:6.1%} {'':13s}{rest / steps * 1e6:7.1f}"
        " us a step"
    )


if __name__ == "__main__":
    main()
