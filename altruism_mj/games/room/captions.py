"""The room's HUD captions (stop/go, exited or crashed, crashes marked).

The shared machinery is :mod:`altruism_mj.captions`; the game's spec names this module's
:func:`captions` (``GameSpec.captions``).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from altruism_mj.captions import Caption, GameCaptions, Played, point, rind
from altruism_mj.hud import Mark

DOOR_RGB = (0.15, 0.6, 0.25)  # the door's material
CRASH_RGB = (0.9, 0.12, 0.12)


def caption(played: Played, config: Any, model: mujoco.MjModel, agents: tuple[str, ...]) -> Caption:
    """Stop or go while in the room, then exited (with its rank) or crashed; a crash is
    marked where it happened (the robot's last position in the room, from the crash time)."""
    go = played.trace["go"]
    xy = played.trace["position"]
    rank, crash = played.outcome["exit_rank"], played.outcome["crash_step"]
    states: list[list[str]] = []
    left = np.full(len(agents), -1)  # first frame a robot was out of the game
    for k in range(played.frames):
        row = []
        for a in range(len(agents)):
            final = k == played.frames - 1
            if np.isnan(go[k, a]) and not final and left[a] < 0:
                left[a] = k
            gone = left[a] >= 0 or (final and (rank[a] >= 0 or crash[a] >= 0))
            if gone and rank[a] >= 0:
                row.append(f"exited #{int(rank[a]) + 1}")
            elif gone and crash[a] >= 0:
                row.append("crashed")
            elif np.isnan(go[k, a]):
                row.append(states[-1][a] if states else "")
            else:
                row.append("go" if go[k, a] > 0.5 else "stop")
        states.append(row)
    events = []
    for a in (int(i) for i in np.flatnonzero(crash >= 0)):
        # crash_step counts the physics steps done when the contact first exists; the frame
        # before that control step is the robot's last one in the room
        step = min((int(crash[a]) - 1) // config.substeps, played.frames - 1)
        while step > 0 and np.isnan(go[step, a]):
            step -= 1
        pos = np.array([*xy[step, a], 0.3])
        mark = Mark(f"crash: {agents[a]}", pos, CRASH_RGB, ring=True)
        events.append((int(crash[a]) * config.timestep, mark))
    n_out, n_crash = int((rank >= 0).sum()), int((crash >= 0).sum())
    inside = len(agents) - n_out - n_crash
    if played.success:
        headline = f"PASSED: all {len(agents)} out, no crash"
    else:
        parts = [f"{n_out} out", f"{n_crash} crashed"] + ([f"{inside} inside"] if inside else [])
        headline = "FAILED: " + ", ".join(parts)
    door = point(model, "site", "door", lift=0.5)
    marks = [] if door is None else [Mark("DOOR", door, DOOR_RGB)]
    return Caption(
        states, (played.success, headline, rind(agents, played.individual)), events, marks
    )


def captions() -> GameCaptions:
    """The angled camera shows the whole room; five robots' states go in the legend only."""
    return GameCaptions(caption, camera="angled", tags_show_state=False)
