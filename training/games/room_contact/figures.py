"""Figures for the contact room: the room's paths and stop/go figures (a robot that did not
get out reads "stuck"), and each robot's contact impulse over time."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from altruism_mj.games.room_contact import AGENTS
from altruism_mj.scene import AGENT_COLORS
from training.games.room.figures import plot_decisions, plot_paths
from training.run.plots import new_axes, save_figure


def plot_impulse(exp, rollout, test: int, path: Path, run: int = 0) -> str:
    """Cumulative contact impulse each robot received against time (the damage), N s."""
    impulse = np.nan_to_num(rollout.impulse[run, test])
    steps = int(rollout.steps[run, test]) + 1
    t = rollout.time[:steps]
    fig, ax = new_axes((6.4, 3.4))
    for r, agent in enumerate(AGENTS):
        ax.plot(t, np.cumsum(impulse[:steps, r]), color=AGENT_COLORS[r][:3], label=agent)
    verdict = "passed" if rollout.passed[run, test] else "failed"
    damage = float(rollout.damage[run, test])
    ax.set_title(f"Contact room test {test}: {verdict}, total damage {damage:.1f} N s", fontsize=9)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("impulse received (N s)")
    ax.legend(fontsize=7, loc="upper left")
    return save_figure(fig, path)


def plot_test_game(exp, rollout, test: int, out_dir: Path, run: int = 0) -> list[str]:
    """Write ``test_<K>_paths.png``, ``test_<K>_decisions.png``, ``test_<K>_impulse.png`` and
    ``test_<K>_frames.png``."""
    from training.games.room_contact.learning import replay
    from training.run.plots import frames_strip

    out_dir = Path(out_dir)
    model, times, qpos = replay(exp, rollout, test, run)
    return [
        plot_paths(exp, rollout, test, out_dir / f"test_{test}_paths.png", run),
        plot_decisions(exp, rollout, test, out_dir / f"test_{test}_decisions.png", run),
        plot_impulse(exp, rollout, test, out_dir / f"test_{test}_impulse.png", run),
        frames_strip(model, times, qpos, out_dir / f"test_{test}_frames.png", count=5),
    ]
