"""Discounts on one time scale: a gamma means nothing without the time step it refers to.

The reference study's hallway learns every 1 ms, so its gamma = 0.995 is per 1 ms; a learner
that updates every 0.2 s with the same number discounts 200 times less per second. A config may
therefore state the step its gamma genes refer to (``learner.gamma_step``, seconds); the
learner converts them to its own learning step:

    gamma_learn = gamma ** (learning_step / gamma_step)

which keeps the discount per second, and so the behaviour, the same. Without ``gamma_step``
(None) a gamma is per learning step, as every run folder written before this meant it.

The horizon is reported as the discount's time constant ``tau = -step / ln(gamma)`` (seconds),
the time over which a reward's weight falls by 1/e. It is the same whichever step the gamma is
stated on (for gamma near 1 it is close to the familiar ``step / (1 - gamma)``); gamma = 1 has an
infinite horizon and gamma = 0 a zero one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np


def per_learning_step(
    gamma: np.ndarray | float, gamma_step: float | None, learning_step: float
) -> np.ndarray:
    """The discount per learning step of a gamma stated per ``gamma_step`` seconds.

    ``gamma_step`` None means the gamma is already per learning step (returned unchanged, as
    the same float64 values, so results written before this conversion existed stay
    bit-identical).
    """
    values = np.asarray(gamma, dtype=np.float64)
    if gamma_step is None or gamma_step == learning_step:
        return values
    if gamma_step <= 0.0 or learning_step <= 0.0:
        raise ValueError("time steps must be positive")
    return np.power(values, learning_step / gamma_step)


def horizon_seconds(gamma: float, step: float) -> float:
    """The time constant ``-step / ln(gamma)`` of a discount ``gamma`` per ``step`` seconds."""
    if gamma >= 1.0:
        return math.inf
    if gamma <= 0.0:
        return 0.0
    return -step / math.log(gamma)


def describe(
    genes: Mapping[str, float], gamma_step: float | None, learning_step: float
) -> dict[str, dict[str, float | None]]:
    """For each ``gamma*`` gene: the value as stated, the step it is stated on, the value per
    learning step and the horizon in seconds (what summaries and reports print; None for no
    discount at all, gamma = 1, which JSON cannot write as infinity)."""
    out: dict[str, dict[str, float | None]] = {}
    for name, value in genes.items():
        if not name.startswith("gamma"):
            continue
        learn = float(per_learning_step(value, gamma_step, learning_step))
        out[name] = {
            "value": float(value),
            "per_seconds": learning_step if gamma_step is None else gamma_step,
            "per_learning_step": learn,
            "learning_step_seconds": learning_step,
            "horizon_seconds": None if learn >= 1.0 else horizon_seconds(learn, learning_step),
        }
    return out
