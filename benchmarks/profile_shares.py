"""Where a training's time goes: shares of a py-spy sampling profile, by frame.

Why: the docs quote what share of a training a part takes (``Batch.step``'s C call, the
resets, the drivers); this turns py-spy's raw output into those shares, counting only the
samples under one function (the trainer) and leaving out the bench's warm-up training.

    pip install py-spy    # a profiler, not a dependency of the package
    py-spy record -r 1000 -f raw -o stag.txt -- python benchmarks/training_rate.py stag_hunt 4 300
    python benchmarks/profile_shares.py stag.txt --under train_hierarchical
"""

from __future__ import annotations

import argparse
from collections import Counter


def shares(path: str, under: str, exclude: str) -> tuple[int, Counter[str], Counter[str]]:
    """(samples, own samples by frame, inclusive samples by frame) of the stacks through
    ``under`` and not through ``exclude``."""
    total, own, inclusive = 0, Counter[str](), Counter[str]()
    with open(path) as f:
        for line in f:
            stack, count = line.rsplit(" ", 1)
            n = int(count)
            if under not in stack or (exclude and exclude in stack):
                continue
            frames = stack.split(";")
            total += n
            own[frames[-1]] += n
            for frame in set(frames):
                inclusive[frame] += n
    return total, own, inclusive


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("raw", help="py-spy record -f raw output")
    parser.add_argument("--under", default="train_", help="count stacks through this frame")
    parser.add_argument("--exclude", default="prepare", help="and not through this one")
    parser.add_argument("--top", type=int, default=25)
    args = parser.parse_args()
    total, own, inclusive = shares(args.raw, args.under, args.exclude)
    print(f"{total} samples")
    for title, counts in (("own", own), ("inclusive", inclusive)):
        print(f"\n{title}:")
        for frame, n in counts.most_common(args.top):
            print(f"{100 * n / max(total, 1):5.1f} %  {frame}")


if __name__ == "__main__":
    main()
