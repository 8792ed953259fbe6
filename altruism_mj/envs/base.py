"""What every single-game PettingZoo wrapper shares: agent bookkeeping and offscreen frames.

A wrapper holds a batched core of one environment (the same class the learners use), so the
physics and the rules a PettingZoo user sees are exactly those the FACL trainers see.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from pettingzoo import ParallelEnv


class BatchOfOneEnv(ParallelEnv):
    """A ParallelEnv over a batched core with ``n_envs = 1``; subclasses set ``_batch``."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 30}
    _batch: Any

    def _setup_rendering(
        self, render_mode: str | None, camera: str, width: int, height: int
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self._camera, self._size = camera, (width, height)
        self._renderer: Any = None

    def render(self) -> np.ndarray | None:
        """The current frame as (H, W, 3) uint8, rendered offscreen (OSMesa or EGL)."""
        if self.render_mode is None:
            return None
        import mujoco

        model = self._batch.sim.model
        if self._renderer is None:
            width = min(self._size[0], model.vis.global_.offwidth)
            height = min(self._size[1], model.vis.global_.offheight)
            self._renderer = mujoco.Renderer(model, height=height, width=width)
        data = self._batch.sim.get_data(0)
        mujoco.mj_forward(model, data)
        self._renderer.update_scene(data, camera=self._camera)
        return self._renderer.render()

    def close(self) -> None:
        if getattr(self, "_renderer", None) is not None:
            self._renderer.close()
            self._renderer = None

    def _finish(self, terminated: bool, truncated: bool) -> tuple[dict[str, bool], dict[str, bool]]:
        """Termination and truncation dicts; a finished game has no agents left."""
        agents = list(self.possible_agents)
        if terminated or truncated:
            self.agents = []
        return {a: terminated for a in agents}, {a: truncated for a in agents}
