"""Paper-style figures for the stag hunt (SPEC 5): each agent's path in the x-y plane and each
agent's HLP output over time."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.patches import Circle, Rectangle

from altruism_mj.games.stag_hunt import AGENTS, BERRIES, GOALS, STAG
from altruism_mj.scene import AGENT_COLORS
from training.run.plots import new_axes, new_figure, played, save_field_figure, save_figure

_GOAL_STYLE = {"stag": ("#8c5a2b", "^"), "berries": ("#b3105a", "o")}
_COMMIT_NAME = {STAG: "stag", BERRIES: "berries"}
_WIDTHS = (5.0, 3.0, 1.5)
_DASHES = ("-", "--", "-")


def _outcome(rollout, run: int, test: int) -> str:
    committed = rollout.committed[run, test]
    picks = ", ".join(
        f"{a}: {_COMMIT_NAME.get(int(c), 'none')}" for a, c in zip(AGENTS, committed, strict=True)
    )
    verdict = "passed" if rollout.passed[run, test] else "failed"
    return f"{verdict} ({picks})"


def plot_paths(exp, rollout, test: int, path: Path, run: int = 0) -> str:
    """Each agent's path on the field, stag and berries marked with their capture discs."""
    game = exp.game
    position = rollout.position[run, test]
    fig = new_figure((6.0, 6.0))
    ax = fig.add_subplot()
    ax.add_patch(Rectangle((0, 0), game.field_size, game.field_size, fill=False, color="0.5", lw=1))
    for goal in GOALS:
        colour, marker = _GOAL_STYLE[goal]
        x, y = getattr(game, goal)
        ax.add_patch(Circle((x, y), game.capture_radius, color=colour, alpha=0.25))
        ax.plot(x, y, marker=marker, color=colour, markersize=12, linestyle="none", label=goal)
    for a, agent in enumerate(AGENTS):
        rgb = AGENT_COLORS[a][:3]
        xy = position[:, a]
        xy = xy[~np.isnan(xy[:, 0])]
        # agents often share a start and a path: thinner lines on top keep all three visible
        ax.plot(
            xy[:, 0], xy[:, 1], color=rgb, linewidth=_WIDTHS[a], linestyle=_DASHES[a],
            label=agent,
        )  # fmt: skip
        ax.plot(xy[0, 0], xy[0, 1], marker="s", color=rgb, markersize=7)
        ax.plot(xy[-1, 0], xy[-1, 1], marker="X", color=rgb, markersize=9)
    margin = 0.04 * game.field_size
    ax.set_xlim(-margin, game.field_size + margin)
    ax.set_ylim(-margin, game.field_size + margin)
    ax.set_aspect("equal")
    legend = {"fontsize": 8, "title": "square: start, cross: end", "title_fontsize": 7}
    title = f"Stag hunt test {test}: {_outcome(rollout, run, test)}"
    return save_field_figure(fig, ax, path, title, legend)


def plot_hlp_output(exp, rollout, test: int, path: Path, run: int = 0) -> str:
    """Each agent's HLP output against time (held between decisions) until it commits."""
    t, output = played(rollout, "hlp_output", run, test)
    limit = exp.learner.output_limit
    fig, ax = new_axes((6.4, 4.0))
    ax.axhspan(0, limit * 1.05, color=_GOAL_STYLE["berries"][0], alpha=0.07)
    ax.axhspan(-limit * 1.05, 0, color=_GOAL_STYLE["stag"][0], alpha=0.07)
    ax.axhline(0.0, color="0.3", linewidth=1)
    for a, agent in enumerate(AGENTS):
        ax.step(
            t, output[:, a], where="post", color=AGENT_COLORS[a][:3], linewidth=_WIDTHS[a],
            linestyle=_DASHES[a], label=agent,
        )  # fmt: skip
    ax.text(0.01, 0.97, "> 0: berries", transform=ax.transAxes, va="top", fontsize=8)
    ax.text(0.01, 0.03, "<= 0: stag", transform=ax.transAxes, va="bottom", fontsize=8)
    ax.set_ylim(-limit * 1.05, limit * 1.05)
    ax.set_xlim(0, max(float(t[-1]) if len(t) else 1.0, exp.game.decision_period))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("HLP output")
    ax.set_title(f"Stag hunt test {test}: {_outcome(rollout, run, test)}", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend()
    return save_figure(fig, path)


def plot_test_game(exp, rollout, test: int, out_dir: Path, run: int = 0) -> list[str]:
    """Write ``test_<K>_paths.png`` and ``test_<K>_hlp.png`` for one recorded test game.

    The mean-actor-weight table is written by :mod:`training.run.report` for every game.
    """
    out_dir = Path(out_dir)
    return [
        plot_paths(exp, rollout, test, out_dir / f"test_{test}_paths.png", run),
        plot_hlp_output(exp, rollout, test, out_dir / f"test_{test}_hlp.png", run),
    ]
