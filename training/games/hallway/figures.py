"""Paper-style figures for the hallway (SPEC 5): position and velocity against time."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from altruism_mj.games.hallway import AGENTS
from altruism_mj.scene import AGENT_COLORS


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
        fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=120)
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
        fig.tight_layout()
        path = out_dir / f"test_{test}_{name}.png"
        fig.savefig(path)
        plt.close(fig)
        written.append(str(path))
    return written


def plot_training_curve(
    together: np.ndarray, out_path: Path, window: int = 100, outcome: str = "finished together"
) -> str:
    """Rate of the game's good outcome during training (moving average), one line per run."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=120)
    window = max(1, min(window, together.shape[1]))
    kernel = np.ones(window) / window
    for r, row in enumerate(together.astype(float)):
        smooth = np.convolve(row, kernel, mode="valid")
        ax.plot(
            np.arange(window, len(row) + 1),
            smooth,
            linewidth=1,
            label=f"run {r}" if r < 8 else None,
        )
    ax.set_xlabel("training episode")
    ax.set_ylabel(f"{outcome} (moving mean over {window})")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    if together.shape[0] <= 8:
        ax.legend()
    fig.tight_layout()
    fig.savefig(out_path)
    plt.close(fig)
    return str(out_path)
