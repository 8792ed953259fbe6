"""Offscreen rendering of recorded states to MP4.

Rendering happens after a rollout, from recorded qpos, never inside training. The renderer is
always closed (context manager), which OSMesa needs to exit cleanly.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from altruism_mj.errors import AltruismError
from altruism_mj.gl import offscreen_renderer


def render_frames(
    model: mujoco.MjModel,
    qpos: np.ndarray,
    camera: str = "angled",
    width: int = 640,
    height: int = 480,
) -> np.ndarray:
    """RGB frames (T, H, W, 3) uint8, one per row of ``qpos`` (T, nq)."""
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
        cameras = [
            mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(model.ncam)
        ]
        raise AltruismError(f"unknown camera '{camera}' (available: {', '.join(cameras)})")
    width = min(width, model.vis.global_.offwidth)
    height = min(height, model.vis.global_.offheight)
    data = mujoco.MjData(model)
    frames = np.empty((len(qpos), height, width, 3), dtype=np.uint8)
    with offscreen_renderer(model, height, width) as renderer:
        for i, q in enumerate(qpos):
            data.qpos[:] = q
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=camera)
            frames[i] = renderer.render()
    return frames


def resample(times: np.ndarray, values: np.ndarray, fps: float) -> np.ndarray:
    """Linear interpolation of per-step values (T, ...) onto a video clock at ``fps``."""
    clock = np.arange(0.0, times[-1] + 1e-9, 1.0 / fps)
    flat = values.reshape(len(times), -1)
    out = np.stack([np.interp(clock, times, flat[:, j]) for j in range(flat.shape[1])], axis=1)
    return out.reshape(len(clock), *values.shape[1:])


def write_mp4(frames: np.ndarray, path: str | Path, fps: int = 30) -> Path:
    import imageio.v2 as imageio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp.mp4")
    with imageio.get_writer(tmp, fps=fps, codec="libx264", quality=7, macro_block_size=8) as writer:
        for frame in frames:
            writer.append_data(frame)  # type: ignore[attr-defined]  # imageio's v2 writer
    tmp.replace(path)
    return path
