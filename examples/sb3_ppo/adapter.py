"""Stable-Baselines3's ``VecEnv`` over :class:`altruism_mj.envs.vector.GameVectorEnv`.

The vector env speaks Gymnasium's conventions (infos as a dict of arrays, ``final_obs``);
SB3 wants its own (one info dict per sub-env, ``terminal_observation`` and
``TimeLimit.truncated`` in the dicts of the sub-envs that just finished). This adapter
translates, and nothing else: the games still step in one MuJoCo batch. Building SB3's list of
info dicts is the one loop over sub-envs left per step, and SB3's API asks for it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices

from altruism_mj.envs.vector import GameVectorEnv


class SB3VecEnv(VecEnv):
    """``venv``'s sub-envs (every agent of every game) as SB3 sub-envs.

    ``seed(s)`` then ``reset()`` seeds game g with ``s + g`` (SB3 hands out one seed per
    sub-env; the games take the first and count on from it, as the vector env does).
    """

    def __init__(self, venv: GameVectorEnv):
        self.venv = venv
        self.render_mode = None
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        seed = self._seeds[0]
        obs, _ = self.venv.reset(seed=seed)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        dones = terminated | truncated
        out: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        if dones.any():
            final = infos["final_obs"]
            for i in np.flatnonzero(dones):  # only the sub-envs that just finished
                out[i] = {
                    "terminal_observation": final[i],
                    "TimeLimit.truncated": bool(truncated[i] and not terminated[i]),
                }
        return obs, rewards.astype(np.float32), dones, out

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        value = getattr(self.venv, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **kwargs: Any
    ) -> list[Any]:
        result = getattr(self.venv, method_name)(*method_args, **kwargs)
        return [result for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]
