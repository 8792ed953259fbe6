"""Paper-style figures for the hallway (SPEC 5): position and velocity against time."""

from __future__ import annotations

from pathlib import Path

from altruism_mj.games.hallway import AGENTS
from altruism_mj.scene import AGENT_COLORS
from training.run.plots import new_figure, save_figure


def plot_test_game(exp, rollout, test: int, out_dir: Path, run: int = 0) -> list[str]:
    """Write ``test_<K>_position.png`` and ``test_<K>_velocity.png`` for one recorded test game."""
    out_dir = Path(out_dir)
    t = rollout.time
    position = rollout.position[run, test]
    velocity = rollout.velocity[run, test]
    outcome = "passed: finished together" if rollout.passed[run, test] else "failed"
    written = []
    for name, values, label in (
        ("position", position, "position along the hall x (m)"),
        ("velocity", velocity, "velocity (m/s)"),
    ):
        fig = new_figure((6.4, 4.0))
        ax = fig.add_subplot()
        for a, agent in enumerate(AGENTS):
            ax.plot(t, values[:, a], color=AGENT_COLORS[a][:3], label=agent, linewidth=2)
        if name == "position":
            ax.axhline(
                exp.game.hall_length, color="red", linestyle="--", linewidth=1, label="finish line"
            )
        ax.set_xlabel("time (s)")
        ax.set_ylabel(label)
        ax.set_title(f"Hallway test game {test} ({outcome})")
        ax.grid(alpha=0.3)
        ax.legend()
        written.append(save_figure(fig, out_dir / f"test_{test}_{name}.png"))
    return written
