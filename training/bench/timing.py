"""One timing loop for the bench and the scripts in ``benchmarks/``: call a step until enough
wall time has passed, so every throughput figure of the project is measured the same way."""

from __future__ import annotations

import time
from collections.abc import Callable


def time_calls(
    step: Callable[[int], object], seconds: float, warmup: int = 2, min_calls: int = 3
) -> tuple[int, float]:
    """Call ``step(k)`` for at least ``seconds`` and ``min_calls`` calls, after ``warmup``
    untimed calls; returns (calls, wall seconds)."""
    for k in range(warmup):
        step(k)
    calls, started = 0, time.perf_counter()
    while True:
        step(calls)
        calls += 1
        elapsed = time.perf_counter() - started
        if elapsed >= seconds and calls >= min_calls:
            return calls, elapsed
