"""What the HUD says about one played game: each agent's state per frame, the events to mark,
the landmarks to label, the verdict, and how a following camera frames the game.

Everything is read from what :func:`altruism_mj.play.play` records (``trace``, ``outcome``,
``success``, ``individual``), so a learned policy and its selfish counterfactual are captioned
by the same code. A game without an entry here gets names, the clock and the verdict only;
another package adds its game's captions with :func:`register`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from altruism_mj.hud import Mark

#: colours of the scene markers (the MJCF materials; the stag hunt's figures use the same)
FINISH_RGB = (0.9, 0.1, 0.1)
STAG_RGB = (0.55, 0.35, 0.17)
BERRIES_RGB = (0.7, 0.05, 0.35)
DOOR_RGB = (0.15, 0.6, 0.25)
CRASH_RGB = (0.9, 0.12, 0.12)


@dataclass
class Played:
    """One game of a batch played with ``record=True``: the slice of ``Episodes`` for one
    environment (traces ``(T, ...)``, NaN once the game is over) and its clock."""

    time: np.ndarray  # (T,)
    trace: dict[str, np.ndarray]
    outcome: dict[str, np.ndarray]
    success: bool
    individual: np.ndarray  # (A,) R_ind summed over the game
    steps: int  # control steps played

    @classmethod
    def of(cls, episodes: Any, env: int) -> Played:
        """Environment ``env`` of an ``Episodes`` recorded by :func:`~altruism_mj.play.play`."""
        return cls(
            time=np.asarray(episodes.time),
            trace={k: np.asarray(v[env]) for k, v in episodes.trace.items()},
            outcome={k: np.asarray(v[env]) for k, v in episodes.outcome.items()},
            success=bool(episodes.success[env]),
            individual=np.asarray(episodes.individual[env], dtype=np.float64),
            steps=int(episodes.steps[env]),
        )

    @property
    def frames(self) -> int:
        """Recorded frames of this game: one per control step, and the end state."""
        return self.steps + 1


@dataclass(frozen=True)
class Framing:
    """How the ``follow`` camera frames a game: a free camera at ``azimuth`` and ``elevation``
    (degrees) that keeps every agent in view, and every landmark nearer than ``reach`` metres to
    some agent (``inf``: always), with ``margin`` metres round them. ``azimuth`` None turns the
    camera so that the long axis of the play (agents and landmarks over the whole game) runs
    across the frame."""

    azimuth: float | None = 90.0
    elevation: float = -35.0
    margin: float = 1.5
    min_distance: float = 3.0
    reach: float = 0.0


@dataclass
class Caption:
    """The HUD's text for one played game."""

    states: list[list[str]]  # [frame][agent]
    verdict: tuple[bool | None, str, str]  # (passed, headline, detail)
    events: list[tuple[float, Mark]] = field(default_factory=list)  # (from time s, mark)
    landmarks: list[Mark] = field(default_factory=list)


@dataclass(frozen=True)
class GameCaptions:
    """A game's captions: ``caption(played, config, model, agents)`` and its camera choices."""

    caption: Callable[[Played, Any, mujoco.MjModel, tuple[str, ...]], Caption]
    camera: str = "angled"  # the default camera: a scene camera, "follow" or "frame"
    framing: Framing = Framing()
    tags_show_state: bool = True  # the name tags carry the state too (few agents)


def _point(model: mujoco.MjModel, kind: str, name: str, lift: float = 0.0) -> np.ndarray | None:
    """The world position of a named site or geom of the compiled model (static elements)."""
    obj = mujoco.mjtObj.mjOBJ_SITE if kind == "site" else mujoco.mjtObj.mjOBJ_GEOM
    i = mujoco.mj_name2id(model, obj, name)
    if i < 0:
        return None
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    pos = (data.site_xpos if kind == "site" else data.geom_xpos)[i].copy()
    pos[2] += lift
    return pos


def _num(value: float, digits: int = 1) -> float:
    """``value`` rounded for display, without a minus sign on a zero ("-0.0")."""
    return round(float(value), digits) + 0.0


def _rind(agents: tuple[str, ...], individual: np.ndarray) -> str:
    """Each agent's R_ind over the game (empty when the caller could not measure it)."""
    if not np.isfinite(individual).all():
        return ""
    parts = (f"{a} {_num(v, 2):+.2f}" for a, v in zip(agents, individual, strict=True))
    return "R_ind " + ", ".join(parts)


def generic(played: Played, config: Any, model: mujoco.MjModel, agents: tuple[str, ...]) -> Caption:
    """Names, clock and verdict only: a game this module knows nothing about."""
    states = [[""] * len(agents) for _ in range(played.frames)]
    headline = "PASSED" if played.success else "FAILED"
    return Caption(states, (played.success, headline, _rind(agents, played.individual)))


# --- the hallway ---------------------------------------------------------------------------------
def hallway(played: Played, config: Any, model: mujoco.MjModel, agents: tuple[str, ...]) -> Caption:
    """Force and speed per agent; the verdict states the gap when the first agent crossed,
    computed as the core computes it (linear inside the crossing control step)."""
    x, v, force = played.trace["position"], played.trace["velocity"], played.trace["force"]
    length = config.hall_length
    states = []
    for k in range(played.frames):
        row = []
        for a in range(len(agents)):
            if x[k, a] >= length:
                row.append(f"finished, v {_num(v[k, a]):.1f} m/s")
            elif np.isnan(force[k, a]):
                row.append(f"v {_num(v[k, a]):.1f} m/s")
            else:
                row.append(f"F {_num(force[k, a]):+.1f} N, v {_num(v[k, a]):.1f} m/s")
        states.append(row)
    last = played.frames - 1
    detail = _rind(agents, played.individual)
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
    finish = _point(model, "geom", "finish_line", lift=1.25)
    marks = [] if finish is None else [Mark("FINISH", finish, FINISH_RGB)]
    return Caption(states, (played.success, headline, detail), landmarks=marks)


# --- the stag hunt -------------------------------------------------------------------------------
_GOAL_NAMES = {1: "stag", 2: "berries"}


def stag_hunt_goals(played: Played, config: Any) -> np.ndarray:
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


def stag_hunt(
    played: Played, config: Any, model: mujoco.MjModel, agents: tuple[str, ...]
) -> Caption:
    """Each agent's current goal (or its commitment); the verdict lists who took what."""
    codes = stag_hunt_goals(played, config)[: played.frames]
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
    detail = f"{picks}; {_rind(agents, played.individual)}"
    marks = []
    for name, text, colour, lift in (
        ("stag", "STAG", STAG_RGB, 3.4),
        ("berries", "BERRIES", BERRIES_RGB, 2.4),
    ):
        pos = _point(model, "site", name, lift)
        if pos is not None:
            marks.append(Mark(text, pos, colour))
    return Caption(states, (played.success, headline, detail), landmarks=marks)


# --- the room ------------------------------------------------------------------------------------
def room(played: Played, config: Any, model: mujoco.MjModel, agents: tuple[str, ...]) -> Caption:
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
    door = _point(model, "site", "door", lift=0.5)
    marks = [] if door is None else [Mark("DOOR", door, DOOR_RGB)]
    return Caption(
        states, (played.success, headline, _rind(agents, played.individual)), events, marks
    )


CAPTIONS: dict[str, GameCaptions] = {
    "hallway": GameCaptions(
        hallway,
        camera="follow",
        framing=Framing(azimuth=72.0, elevation=-50.0, margin=1.5, min_distance=5.0, reach=4.0),
    ),
    "stag_hunt": GameCaptions(
        stag_hunt,
        camera="follow",
        framing=Framing(azimuth=None, elevation=-58.0, margin=3.0, min_distance=12.0, reach=np.inf),
    ),
    "room": GameCaptions(room, camera="angled", tags_show_state=False),
}
GENERIC = GameCaptions(generic)


def register(game: str, captions: GameCaptions) -> None:
    """Add (or replace) a game's captions."""
    CAPTIONS[game] = captions


def captions_of(game: str) -> GameCaptions:
    """The captions of ``game``; a game without its own gets :data:`GENERIC`."""
    return CAPTIONS.get(game, GENERIC)
