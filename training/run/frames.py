"""A strip of rendered frames from a recorded test game, for papers (SPEC 5: "frames")."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def frames_strip(
    model, times: np.ndarray, qpos: np.ndarray, path: Path, count: int = 4, camera: str = "top"
) -> str:
    """Render ``count`` frames evenly spaced over the game and lay them out with their times."""
    from altruism_mj.render import render_frames

    picks = np.unique(np.linspace(0, len(times) - 1, count).round().astype(int))
    frames = render_frames(model, qpos[picks], camera=camera, width=480, height=360)
    fig, axes = plt.subplots(1, len(picks), figsize=(3.2 * len(picks), 2.6), dpi=120)
    for ax, frame, t in zip(np.atleast_1d(axes), frames, times[picks], strict=True):
        ax.imshow(frame)
        ax.set_title(f"t = {t:.1f} s", fontsize=9)
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return str(path)
