"""The time grid every game shares: physics steps inside control steps inside decisions.

Game configs mix in :class:`GameClock` for the derived step counts and the checks that each
period is a whole number of the finer one, so no game rounds a period silently.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from altruism_mj.config import setting


def seconds(default: float, doc: str) -> Any:
    """A config field holding a positive duration in seconds."""
    return setting(default, doc, lo=0.0, lo_open=True)


def decision_period_setting(default: float = 3.0) -> Any:
    """The hierarchical games' decision period (SPEC: every 3 s)."""
    return seconds(
        default, "seconds between high-level decisions (SPEC: 3; a multiple of control_period)"
    )


def is_multiple(value: float, unit: float) -> bool:
    """Whether ``value`` is a positive whole multiple of ``unit`` (to 1e-6 of a unit)."""
    ratio = value / unit
    return abs(ratio - round(ratio)) < 1e-6 and round(ratio) >= 1


class GameClock:
    """Mixin for frozen configs with ``timestep``, ``control_period``, ``max_episode_seconds``
    (and, for hierarchical games, ``decision_period``)."""

    timestep: float
    control_period: float
    max_episode_seconds: float
    decision_period: float

    @property
    def substeps(self) -> int:
        """Physics steps per control step."""
        return round(self.control_period / self.timestep)

    @property
    def max_steps(self) -> int:
        """Control steps in a full-length episode."""
        return round(self.max_episode_seconds / self.control_period)

    @property
    def decision_steps(self) -> int:
        """Control steps per high-level decision."""
        return round(self.decision_period / self.control_period)

    def check_control_period(self) -> None:
        if not is_multiple(self.control_period, self.timestep):
            raise ValueError(
                f"control_period ({self.control_period}) must be a positive multiple of "
                f"timestep ({self.timestep})"
            )

    def check_hierarchical_clock(self) -> None:
        """The checks of a game that decides on a coarser grid than it controls: control in
        physics steps, decisions in control steps, the episode in control steps."""
        self.check_control_period()
        self.check_decision_period()
        self.check_episode_length()

    def check_decision_period(self) -> None:
        if not is_multiple(self.decision_period, self.control_period):
            raise ValueError(
                f"decision_period ({self.decision_period}) must be a positive multiple of "
                f"control_period ({self.control_period})"
            )

    def check_episode_length(self) -> None:
        if not is_multiple(self.max_episode_seconds, self.control_period):
            raise ValueError(
                f"max_episode_seconds ({self.max_episode_seconds}) must be a multiple of "
                f"control_period ({self.control_period})"
            )


@dataclass(frozen=True)
class HierarchicalClock(GameClock):
    """The clock of a game whose high-level policies decide on a coarser grid than they
    control, at the SPEC's pace: ``decision_period`` declared once for the games that keep it."""

    decision_period: float = decision_period_setting()
