"""Python-level calls per control step of a quick training, counted (not sampled).

Why: issue 17 asks that at most a few calls per control step stay in Python; a sampling
profile gives time shares, not counts. This runs one training of GAME (the quick config,
BATCH runs, EPISODES each, one MuJoCo thread, compiled kernels) under cProfile, which counts
every Python function and C builtin called (numpy's functions and methods, a kernel's
dispatch, ``Batch.step``), and divides by the control steps: the calls of the game's fused
control step (``step`` of a ``training/games/<game>/control.py``) or else of its core's
``advance`` (or, in a core without it, ``step``), one per control step of the batch.

    python benchmarks/calls_per_step.py stag_hunt 4 100 [--top 25]

Prints the total, then the most-called functions with their calls per control step. The
count is exact and repeatable (the same seed plays the same games), unlike a timing.
"""

from __future__ import annotations

import cProfile
import pstats
from pathlib import Path

import numpy as np
from training_rate import quick_batch  # this folder is the script's first import path

#: the per-control-step entry points, one call each per control step of the batch, the first
#: found counted: the fused control step, the core's compiled seam ``advance`` or, in a core
#: without it (an older commit), its ``step``; each (the file's name, the function's)
ENTRIES = (("control.py", "step"), ("core.py", "advance"), ("core.py", "step"))


def main() -> None:
    args, exp, learning, genes = quick_batch(
        __doc__.splitlines()[0],
        lambda parser: parser.add_argument("--top", type=int, default=25, help="rows listed"),
    )
    profile = cProfile.Profile()
    profile.enable()
    learning.train(exp, genes, np.random.SeedSequence(1).spawn(args.batch))
    profile.disable()
    stats = pstats.Stats(profile).stats  # type: ignore[attr-defined]
    entries: dict[tuple[str, str], int] = {}
    for (path, _, name), (calls, *_rest) in stats.items():
        entry = (Path(path).name, name)
        if entry in ENTRIES and "/games/" in path:
            entries[entry] = entries.get(entry, 0) + calls
    steps = next((entries[entry] for entry in ENTRIES if entry in entries), 0)
    if not steps:
        raise SystemExit("no control steps counted: no fused step, no core advance() or step()")
    total = sum(primitive for primitive, *_rest in stats.values())
    print(f"{args.game} batch {args.batch}, {args.episodes} episodes: {steps} control steps")
    print(f"{total / steps:.1f} Python-level calls per control step ({total} in all)")
    rows = sorted(stats.items(), key=lambda kv: -kv[1][0])[: args.top]
    for (path, line, name), (calls, *_rest) in rows:
        where = f"{Path(path).name}:{line}" if line else path
        print(f"  {calls / steps:7.2f}  {name}  ({where})")


if __name__ == "__main__":
    main()
