"""Offscreen rendering of recorded states: plain frames, and MP4 in H.264 / yuv420p.

Rendering happens after a rollout, from recorded qpos, never inside training. The renderer is
always closed (context manager), which OSMesa needs to exit cleanly. Labelled videos (the HUD,
panels side by side, GIFs and key frames) are :mod:`altruism_mj.video`; this module keeps the
plain building blocks that figures and scripts use.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import mujoco
import numpy as np

from altruism_mj.errors import AltruismError
from altruism_mj.gl import offscreen_renderer
from altruism_mj.video import _tmp, cameras, check_size, mp4_writer
from altruism_mj.video import resample as resample

__all__ = ["render_frames", "resample", "write_mp4"]


def render_frames(
    model: mujoco.MjModel,
    qpos: np.ndarray,
    camera: str = "angled",
    width: int = 640,
    height: int = 480,
) -> np.ndarray:
    """RGB frames (T, H, W, 3) uint8, one per row of ``qpos`` (T, nq), from a scene camera.

    The offscreen buffer is enlarged to the frame when the scene's is smaller (a render-only
    setting of the model, never its physics).
    """
    names = cameras(model)[:-1]  # the scene's own (a following camera needs a whole video)
    if camera not in names:
        raise AltruismError(f"unknown camera '{camera}' (available: {', '.join(names)})")
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    data = mujoco.MjData(model)
    frames = np.empty((len(qpos), height, width, 3), dtype=np.uint8)
    with offscreen_renderer(model, height, width) as renderer:
        for i, q in enumerate(qpos):
            data.qpos[:] = q
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=camera)
            frames[i] = renderer.render()
    return frames


def write_mp4(frames: Iterable[np.ndarray], path: str | Path, fps: int = 30) -> Path:
    """Write frames (H, W, 3) uint8 as H.264 in yuv420p (browsers and slide software play it);
    the file appears only when complete. Sides must be even."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _tmp(path)
    with mp4_writer(tmp, fps) as writer:
        for frame in frames:
            check_size(frame.shape[1], frame.shape[0])
            writer.append_data(frame)
    tmp.replace(path)
    return path
