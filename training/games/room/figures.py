"""Paper-style figures for Leaving a Room (SPEC 5): the robots' paths in the room and their
stop/go decisions over time."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from altruism_mj.games.room import AGENTS, DOOR, EXIT_Y, ROOM
from altruism_mj.scene import AGENT_COLORS
from training.run.plots import new_axes, new_figure, played, save_field_figure, save_figure


def _fate(rollout, run: int, test: int, robot: int) -> str:
    rank = int(rollout.exit_rank[run, test, robot])
    if rank >= 0:
        return f"exit #{rank + 1}"
    return "crash" if rollout.crash_step[run, test, robot] >= 0 else "stuck"


def _title(rollout, run: int, test: int) -> str:
    verdict = "passed" if rollout.passed[run, test] else "failed"
    return f"Room test {test}: {verdict}"


def plot_paths(exp, rollout, test: int, path: Path, run: int = 0) -> str:
    """Each robot's path in the room (start square, last in-room position cross), door marked."""
    position = rollout.position[run, test]
    go = rollout.go[run, test]
    half = exp.game.door_width / 2.0
    fig = new_figure((6.0, 6.6))
    ax = fig.add_subplot()
    wall: dict[str, Any] = {"color": "0.35", "linewidth": 4, "solid_capstyle": "butt"}
    ax.plot([0, 0, ROOM, ROOM], [ROOM, 0, 0, ROOM], **wall)
    ax.plot([0, DOOR[0] - half], [ROOM, ROOM], **wall)
    ax.plot([DOOR[0] + half, ROOM], [ROOM, ROOM], **wall)
    ax.plot([DOOR[0] - half, DOOR[0] + half], [ROOM, ROOM], color="tab:green", linewidth=4)
    ax.axhline(EXIT_Y, color="tab:green", linestyle=":", linewidth=1)
    ax.text(DOOR[0], ROOM + 0.6, "door", ha="center", color="tab:green", fontsize=9)
    for r, agent in enumerate(AGENTS):
        colour = AGENT_COLORS[r][:3]
        inside = ~np.isnan(go[:, r])  # the steps the robot was in the game
        xy = position[inside, r]
        if not len(xy):
            continue
        ax.plot(xy[:, 0], xy[:, 1], color=colour, linewidth=1.8,
                label=f"{agent}: {_fate(rollout, run, test, r)}")  # fmt: skip
        stopped = go[inside, r] == 0
        ax.plot(xy[stopped, 0], xy[stopped, 1], "o", color=colour, markersize=3, alpha=0.6)
        ax.plot(xy[0, 0], xy[0, 1], marker="s", color=colour, markersize=7)
        ax.annotate(agent, xy[0], textcoords="offset points", xytext=(5, -10), fontsize=8)
        ax.plot(xy[-1, 0], xy[-1, 1], marker="X", color=colour, markersize=8)
    ax.set_xlim(-0.5, ROOM + 0.5)
    ax.set_ylim(-0.5, ROOM + 1.2)
    ax.set_aspect("equal")
    legend = {"loc": "lower right", "fontsize": 7, "title": "dots: stopped", "title_fontsize": 7}
    return save_field_figure(fig, ax, path, _title(rollout, run, test), legend)


def plot_decisions(exp, rollout, test: int, path: Path, run: int = 0) -> str:
    """Stop/go of each robot against time (one lane per robot), until it leaves the game."""
    t, go = played(rollout, "go", run, test)
    dt = exp.game.control_period
    fig, ax = new_axes((6.4, 3.4))
    for r in range(len(AGENTS)):
        colour = AGENT_COLORS[r][:3]
        for value, alpha in ((1.0, 0.9), (0.0, 0.25)):
            on = go[:, r] == value
            spans = [(float(s), dt) for s in t[on]]
            ax.broken_barh(spans, (r - 0.4, 0.8), color=colour, alpha=alpha, linewidth=0)
        ax.text(t[-1] + dt, r, _fate(rollout, run, test, r), va="center", fontsize=7)
    for k in np.arange(0.0, t[-1] + dt, exp.game.decision_period):
        ax.axvline(k, color="0.8", linewidth=0.6, zorder=0)
    ax.set_yticks(range(len(AGENTS)), AGENTS)
    ax.set_ylim(-0.6, len(AGENTS) - 0.4)
    ax.set_xlim(0.0, max(float(t[-1]) * 1.18, exp.game.decision_period))
    ax.set_xlabel("time (s)  (dark: go, light: stop, grid: decisions)")
    ax.set_title(_title(rollout, run, test), fontsize=9)
    return save_figure(fig, path)


def plot_test_game(exp, rollout, test: int, out_dir: Path, run: int = 0) -> list[str]:
    """Write ``test_<K>_paths.png``, ``test_<K>_decisions.png`` and ``test_<K>_frames.png``."""
    from training.games.room.learning import replay
    from training.run.plots import frames_strip

    out_dir = Path(out_dir)
    model, times, qpos = replay(exp, rollout, test, run)
    return [
        plot_paths(exp, rollout, test, out_dir / f"test_{test}_paths.png", run),
        plot_decisions(exp, rollout, test, out_dir / f"test_{test}_decisions.png", run),
        frames_strip(model, times, qpos, out_dir / f"test_{test}_frames.png", count=5),
    ]
