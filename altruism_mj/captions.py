"""What the HUD says about one played game: each agent's state per frame, the events to mark,
the landmarks to label, the verdict, and how a following camera frames the game.

Everything is read from what :func:`altruism_mj.play.play` records (``trace``, ``outcome``,
``success``, ``individual``), so a learned policy and its selfish counterfactual are captioned
by the same code. A game's own captions live beside its core
(``altruism_mj/games/<game>/captions.py``) and its spec names them (``GameSpec.captions``); a
game without them gets names, the clock and the verdict only.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from altruism_mj.hud import Mark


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
    #: draw MuJoCo's contact points and forces (mjVIS_CONTACTPOINT, mjVIS_CONTACTFORCE) of
    #: each replayed frame: a game whose contacts are its physics (room_contact)
    show_contacts: bool = False


def point(model: mujoco.MjModel, kind: str, name: str, lift: float = 0.0) -> np.ndarray | None:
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


def num(value: float, digits: int = 1) -> float:
    """``value`` rounded for display, without a minus sign on a zero ("-0.0")."""
    return round(float(value), digits) + 0.0


def rind(agents: tuple[str, ...], individual: np.ndarray) -> str:
    """Each agent's R_ind over the game (empty when the caller could not measure it)."""
    if not np.isfinite(individual).all():
        return ""
    parts = (f"{a} {num(v, 2):+.2f}" for a, v in zip(agents, individual, strict=True))
    return "R_ind " + ", ".join(parts)


def generic(played: Played, config: Any, model: mujoco.MjModel, agents: tuple[str, ...]) -> Caption:
    """Names, clock and verdict only: a game this module knows nothing about."""
    states = [[""] * len(agents) for _ in range(played.frames)]
    headline = "PASSED" if played.success else "FAILED"
    return Caption(states, (played.success, headline, rind(agents, played.individual)))


GENERIC = GameCaptions(generic)


def captions_of(spec: Any) -> GameCaptions:
    """The captions a game's spec names (``GameSpec.captions``), else :data:`GENERIC`."""
    make = getattr(spec, "captions", None)
    return GENERIC if make is None else make()
