"""Whether numba's (the C library's) sin, cos, exp and arctan2 give numpy's numbers on this CPU.

Why: the planar commands and the hallway's proximity term leave these four to numpy, so that
the kernels match the numpy reference bit for bit on every CPU (numpy picks its own vector
code by the instruction set, e.g. on AVX-512). Where this prints zero differences, that
reference and the C library agree on this machine, and a kernel could take them too.

    python benchmarks/trig_identity.py [--n 3000000]

Prints, for each range of arguments, how many of n random ones differ for each function.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from altruism_mj.kernels import kernel

RANGES = ((-1e-3, 1e-3), (-1.0, 1.0), (-4 * math.pi, 4 * math.pi), (-50.0, 0.0), (-700, 700),
          (-1e4, 1e4))  # fmt: skip


@kernel
def _library(x: np.ndarray, y: np.ndarray, out: np.ndarray) -> None:
    """sin, cos, exp of ``x`` and arctan2(``y``, ``x``) into the rows of ``out``."""
    for i in range(x.shape[0]):
        out[0, i] = math.sin(x[i])
        out[1, i] = math.cos(x[i])
        out[2, i] = math.exp(x[i])
        out[3, i] = math.atan2(y[i], x[i])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=3_000_000, help="arguments per range")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    with np.errstate(over="ignore"):
        for lo, hi in RANGES:
            x, y = rng.uniform(lo, hi, args.n), rng.uniform(lo, hi, args.n)
            library = np.empty((4, args.n))
            _library(x, y, library)
            numpy = (np.sin(x), np.cos(x), np.exp(x), np.arctan2(y, x))
            counts = [int(np.count_nonzero(a != b)) for a, b in zip(numpy, library, strict=True)]
            print(f"[{lo:g}, {hi:g}]: differ sin {counts[0]}, cos {counts[1]}, exp {counts[2]}, "
                  f"arctan2 {counts[3]} of {args.n}")  # fmt: skip


if __name__ == "__main__":
    main()
