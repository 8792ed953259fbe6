"""The contact room's HUD captions: stop/go with the impulse each robot takes, exits, and a
ring where each robot was first hit.

The shared machinery is :mod:`altruism_mj.captions`; the game's spec names this module's
:func:`captions` (``GameSpec.captions``).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from altruism_mj.captions import Caption, GameCaptions, Played, num, point, rind
from altruism_mj.hud import Mark

DOOR_RGB = (0.15, 0.6, 0.25)  # the door's material
HIT_RGB = (0.95, 0.45, 0.1)
#: impulse in one control step (N s) from which a robot is shown as being pushed
PUSHED = 0.05


def _state(go: float, impulse: float) -> str:
    word = "go" if go > 0.5 else "stop"
    return f"{word}, hit {num(impulse, 1):.1f} Ns" if impulse >= PUSHED else word


def caption(played: Played, config: Any, model: mujoco.MjModel, agents: tuple[str, ...]) -> Caption:
    """Go or stop (with the impulse received in the step when it is pushed) while in the room,
    then exited with its rank; a ring marks where each robot was first hit."""
    go, impulse = played.trace["go"], played.trace["impulse"]
    xy, rank = played.trace["position"], played.outcome["exit_rank"]
    states: list[list[str]] = []
    for k in range(played.frames):
        row = []
        for a in range(len(agents)):
            if np.isnan(go[k, a]):
                out = rank[a] >= 0 and (k == played.frames - 1 or np.isnan(go[k:, a]).all())
                row.append(
                    f"exited #{int(rank[a]) + 1}" if out else (states[-1][a] if states else "")
                )
            else:
                # the impulse recorded at frame k + 1 is the one taken during step k
                taken = impulse[k + 1, a] if k + 1 < played.frames else 0.0
                row.append(_state(go[k, a], float(np.nan_to_num(taken))))
        states.append(row)
    events = []
    hit = np.nan_to_num(impulse) >= PUSHED
    for a in (int(i) for i in np.flatnonzero(hit.any(axis=0))):
        k = int(np.argmax(hit[:, a]))
        where = xy[max(k - 1, 0), a]
        if np.isfinite(where).all():
            mark = Mark(f"hit: {agents[a]}", np.array([*where, 0.35]), HIT_RGB, ring=True)
            events.append((k * config.control_period, mark))
    evacuation = float(played.outcome["evacuation_time"])
    damage = float(played.outcome["damage"])
    n_out = int(played.outcome["robots_out"])
    if played.success:
        headline = f"PASSED: all out in {evacuation:.1f} s, damage {damage:.1f} Ns"
    elif n_out < len(agents):
        headline = f"FAILED: jam, {n_out} out in {evacuation:.0f} s, damage {damage:.0f} Ns"
    else:
        headline = f"FAILED: damage {damage:.1f} Ns (limit {config.damage_threshold:g})"
    door = point(model, "site", "door", lift=0.5)
    marks = [] if door is None else [Mark("DOOR", door, DOOR_RGB)]
    return Caption(
        states, (played.success, headline, rind(agents, played.individual)), events, marks
    )


def captions() -> GameCaptions:
    """One fixed framing of the whole game (the door and the jam close up); states go in the
    legend only; MuJoCo's contact points and forces are drawn on every frame."""
    return GameCaptions(caption, camera="frame", tags_show_state=False, show_contacts=True)
