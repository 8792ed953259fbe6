"""The hallway's HUD captions (force and speed, the gap at the finish).

The shared machinery is :mod:`altruism_mj.captions`; the game's spec names this module's
:func:`captions` (``GameSpec.captions``).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from altruism_mj.captions import Caption, Framing, GameCaptions, Played, num, point, rind
from altruism_mj.hud import Mark

FINISH_RGB = (0.9, 0.1, 0.1)  # the finish banner's material


def caption(played: Played, config: Any, model: mujoco.MjModel, agents: tuple[str, ...]) -> Caption:
    """Force and speed per agent; the verdict states the gap when the first agent crossed,
    computed as the core computes it (linear inside the crossing control step)."""
    x, v, force = played.trace["position"], played.trace["velocity"], played.trace["force"]
    length = config.hall_length
    states = []
    for k in range(played.frames):
        row = []
        for a in range(len(agents)):
            if x[k, a] >= length:
                row.append(f"finished, v {num(v[k, a]):.1f} m/s")
            elif np.isnan(force[k, a]):
                row.append(f"v {num(v[k, a]):.1f} m/s")
            else:
                row.append(f"F {num(force[k, a]):+.1f} N, v {num(v[k, a]):.1f} m/s")
        states.append(row)
    last = played.frames - 1
    detail = rind(agents, played.individual)
    if last >= 1 and (x[last] >= length).any():
        x0, x1 = x[last - 1], x[last]
        crossed = (x1 >= length) & (x0 < length)
        dx = np.where(x1 > x0, x1 - x0, 1.0)
        frac = np.where(crossed, (length - x0) / dx, np.inf)
        at = x0 + min(float(frac.min()), 1.0) * (x1 - x0)
        gap = abs(float(at[0] - at[1]))
        first = agents[int(np.argmin(frac))]
        limit = config.together_distance
        if played.success:
            headline = f"PASSED: finished together (gap {gap:.2f} m <= {limit:g} m)"
        else:
            headline = f"FAILED: {first} crossed first, gap {gap:.2f} m > {limit:g} m"
    else:
        headline = "FAILED: nobody crossed the finish line in time"
    finish = point(model, "geom", "finish_line", lift=1.25)
    marks = [] if finish is None else [Mark("FINISH", finish, FINISH_RGB)]
    return Caption(states, (played.success, headline, detail), landmarks=marks)


def captions() -> GameCaptions:
    """Follow the pair along the hall; the finish line in view when it is near."""
    return GameCaptions(
        caption,
        camera="follow",
        framing=Framing(azimuth=72.0, elevation=-50.0, margin=1.5, min_distance=5.0, reach=4.0),
    )
