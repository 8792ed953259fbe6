"""The stag hunt's HUD captions (each hunter's goal, who took what).

The shared machinery is :mod:`altruism_mj.captions`; the game's spec names this module's
:func:`captions` (``GameSpec.captions``).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from altruism_mj.captions import Caption, Framing, GameCaptions, Played, point, rind
from altruism_mj.hud import Mark

STAG_RGB = (0.55, 0.35, 0.17)  # the scene markers' materials (the figures use the same)
BERRIES_RGB = (0.7, 0.05, 0.35)


_GOAL_NAMES = {1: "stag", 2: "berries"}


def goals(played: Played, config: Any) -> np.ndarray:
    """(T, A) goal codes (1 stag, 2 berries, 0 none) each agent is headed for at each frame.

    After its commitment an agent's goal is its commitment (``outcome``). Before, it is the
    ``goal`` trace where the caller computed one (the learning side knows its policies'
    steering, :mod:`training.run.video`), else the goal whose bearing is nearest to the
    heading the policy gave (exact for straight-line scripts; a learned path may bend more).
    """
    if "goal" in played.trace:
        codes = np.asarray(played.trace["goal"], dtype=np.int64).copy()
    else:
        xy, heading = played.trace["position"], played.trace["heading"]
        goals = np.asarray(config.goals(), dtype=np.float64)  # (2, 2): stag, berries
        bearing = goals[None, None] - xy[:, :, None]  # (T, A, goal, 2)
        angle = np.arctan2(bearing[..., 1], bearing[..., 0])
        off = np.abs(np.angle(np.exp(1j * (angle - heading[..., None]))))
        best = np.argmin(np.nan_to_num(off, nan=9.0), axis=2) + 1
        codes = np.where(np.isnan(heading), 0, best)
    committed = played.outcome["committed"]
    arrival = played.outcome["arrival_step"]
    clock = np.arange(len(codes))[:, None]
    done = (arrival[None] >= 0) & (clock >= arrival[None])  # frame k follows step k - 1
    codes = np.where(done, committed[None], codes)
    for k in range(1, len(codes)):  # the end frame has no heading: hold the last goal
        codes[k] = np.where(codes[k] == 0, codes[k - 1], codes[k])
    return codes


def caption(played: Played, config: Any, model: mujoco.MjModel, agents: tuple[str, ...]) -> Caption:
    """Each agent's current goal (or its commitment); the verdict lists who took what."""
    codes = goals(played, config)[: played.frames]
    arrival = played.outcome["arrival_step"]
    states = []
    for k, row in enumerate(codes):
        states.append(
            [
                (f"at the {_GOAL_NAMES[int(c)]}" if 0 <= arrival[a] <= k else "")
                or (f"→ {_GOAL_NAMES[int(c)]}" if c else "")
                for a, c in enumerate(row)
            ]
        )
    committed = played.outcome["committed"]
    picks = ", ".join(
        f"{a}: {_GOAL_NAMES.get(int(c), 'none')}" for a, c in zip(agents, committed, strict=True)
    )
    headline = (
        "PASSED: two on the stag, one on the berries"
        if played.success
        else "FAILED: not two on the stag and one on the berries"
    )
    detail = f"{picks}; {rind(agents, played.individual)}"
    marks = []
    for name, text, colour, lift in (
        ("stag", "STAG", STAG_RGB, 3.4),
        ("berries", "BERRIES", BERRIES_RGB, 2.4),
    ):
        pos = point(model, "site", name, lift)
        if pos is not None:
            marks.append(Mark(text, pos, colour))
    return Caption(states, (played.success, headline, detail), landmarks=marks)


def captions() -> GameCaptions:
    """Follow the hunters, the stag and the berries always in view (the field is 50 m)."""
    return GameCaptions(
        caption,
        camera="follow",
        framing=Framing(azimuth=None, elevation=-58.0, margin=3.0, min_distance=12.0, reach=np.inf),
    )
