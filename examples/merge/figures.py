"""The merge's test-game figures: positions against time, and the gap against the safety gap."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from altruism_mj.scene import AGENT_COLORS
from examples.merge.core import AGENTS
from training.run.plots import new_figure, save_figure


def _figure() -> Figure:
    return new_figure()


def _save(fig: Figure, ax, title: str, ylabel: str, path: Path) -> str:
    """Label the axes, then write the PNG the project's way."""
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    return save_figure(fig, path)


def plot_test_game(exp, rollout, test: int, out_dir: Path, run: int = 0) -> list[str]:
    """Write ``test_<K>_position.png`` and ``test_<K>_gap.png`` for one recorded test game."""
    out_dir = Path(out_dir)
    t = rollout.time
    position = rollout.position[run, test]
    if rollout.passed[run, test]:
        outcome = "passed: merged cleanly"
    elif rollout.outcome["collided"][run, test]:
        outcome = "failed: collision"
    else:
        outcome = "failed: time ran out"
    written = []

    fig = _figure()
    ax = fig.add_subplot()
    for a, agent in enumerate(AGENTS):
        ax.plot(t, position[:, a], color=AGENT_COLORS[a][:3], label=agent, linewidth=2)
    ax.axhline(exp.game.merge_x, color="goldenrod", linestyle="--", linewidth=1, label="merge")
    ax.axhline(exp.game.finish_x, color="red", linestyle="--", linewidth=1, label="finish line")
    title = f"Merge test game {test} ({outcome})"
    path = out_dir / f"test_{test}_position.png"
    written.append(_save(fig, ax, title, "position along the track x (m)", path))

    fig = _figure()
    ax = fig.add_subplot()
    gap = position[:, 0] - position[:, 1]
    in_lane = (position >= exp.game.merge_x).all(axis=1) & (position <= exp.game.finish_x).all(
        axis=1
    )
    ax.plot(t, gap, color="black", linewidth=2, label=f"x_{AGENTS[0]} − x_{AGENTS[1]}")
    ax.plot(t, np.where(in_lane, gap, np.nan), color="tab:purple", linewidth=5, alpha=0.4,
            label="both in the merged lane")  # fmt: skip
    safe = exp.game.safety_gap
    ax.axhspan(-safe, safe, color="red", alpha=0.12, label="closer than the safety gap")
    path = out_dir / f"test_{test}_gap.png"
    written.append(_save(fig, ax, f"Merge test game {test}: the gap", "gap (m)", path))
    return written
