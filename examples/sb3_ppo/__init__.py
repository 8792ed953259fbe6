"""PPO with parameter sharing on the games, through Stable-Baselines3 (docs/rl_libraries.md).

One trainer, two ways in:

- ``path="supersuit"``, the tutorial path PettingZoo documents for a ParallelEnv:
  ``envs.make`` → ``supersuit.pettingzoo_env_to_vec_env_v1`` →
  ``supersuit.concat_vec_envs_v1(env, games, num_cpus=0, base_class="stable_baselines3")``:
  ``games`` batch-of-one envs, each a cloudpickled copy of the first;
- ``path="vector"``: ``envs.make_vector(name, games)`` → :class:`SB3VecEnv`: ``games`` games
  in one MuJoCo batch, stepped without a Python loop over games.

Either way every agent of every game is one SB3 sub-env of one ``MlpPolicy``: the agents share
their parameters, and each acts on its own observation. The team return is an episode's return
summed over the agents; :func:`team_return` plays ``eval_games`` fixed starts (game g is the
PettingZoo env reset with ``seed=EVAL_SEED + g``) with the deterministic policy.

Run it: ``python -m examples.sb3_ppo --env hallway --path vector`` (``make sb3-example``);
it needs the ``sb3`` extra (stable-baselines3 and torch; ``pip install torch==2.13.0`` first
on a machine where that is the CPU build).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from altruism_mj import envs
from examples.sb3_ppo.adapter import SB3VecEnv

#: Seeds of the fixed evaluation starts, apart from the training streams (seed + g).
EVAL_SEED = 1_000_000
PATHS = ("supersuit", "vector")


@dataclass(frozen=True)
class PPOConfig:
    """What to train and how; the defaults learn the hallway in about a minute on 2 cores."""

    env: str = "hallway"
    #: "supersuit" (batch-of-one envs through SuperSuit) or "vector" (one MuJoCo batch)
    path: str = "vector"
    #: SB3 timesteps: steps of one sub-env (one agent), so a game step counts n_agents times
    timesteps: int = 300_000
    #: games stepped side by side (SuperSuit's copies on the supersuit path)
    games: int = 8
    seed: int = 0
    n_steps: int = 256
    batch_size: int = 512
    n_epochs: int = 10
    learning_rate: float = 3e-4
    gamma: float = 0.99
    eval_games: int = 10
    #: torch's threads; one is fastest for this small MLP beside MuJoCo on a small machine
    torch_threads: int = 1
    #: keyword arguments of envs.make (config fields), e.g. {"max_episode_seconds": 20.0}
    env_kwargs: dict[str, Any] = field(default_factory=lambda: {"max_episode_seconds": 20.0})

    def __post_init__(self) -> None:
        if self.path not in PATHS:
            raise ValueError(f"path must be one of {PATHS}, got '{self.path}'")
        if self.games < 1 or self.eval_games < 1 or self.timesteps < 1:
            raise ValueError("games, eval_games and timesteps must be at least 1")


@dataclass
class PPOResult:
    """``before``/``after``: mean team return on the fixed starts; ``curve``: (timesteps, mean
    team return of the last training episodes) after every rollout."""

    config: PPOConfig
    before: float
    after: float
    seconds: float
    curve: list[tuple[int, float]]
    model: Any = None


def make_vec_env(config: PPOConfig) -> Any:
    """The SB3 VecEnv of ``config.path``, seeded: game (or copy) g starts from seed + g."""
    from stable_baselines3.common.vec_env import VecMonitor

    if config.path == "supersuit":
        import supersuit as ss

        env = envs.make(config.env, **config.env_kwargs)
        markov = ss.pettingzoo_env_to_vec_env_v1(env)
        vec = ss.concat_vec_envs_v1(
            markov, config.games, num_cpus=0, base_class="stable_baselines3"
        )
        # SuperSuit's SB3 wrapper drops reset seeds; its gymnasium base seeds copy g with seed + g
        vec.venv.reset(seed=config.seed)
    else:
        vec = SB3VecEnv(envs.make_vector(config.env, config.games, **config.env_kwargs))
        vec.seed(config.seed)
    return VecMonitor(vec)


def team_return(model: Any, config: PPOConfig) -> float:
    """Mean team return of ``model``'s deterministic policy over ``eval_games`` fixed starts,
    all played at once in one vector env (each game's first episode counts)."""
    vec = envs.make_vector(config.env, config.eval_games, nthread=1, **config.env_kwargs)
    obs, _ = vec.reset(seed=EVAL_SEED)
    total = np.zeros(vec.num_envs)
    running = np.ones(vec.num_envs, dtype=bool)
    while running.any():
        actions, _ = model.predict(obs, deterministic=True)
        obs, rewards, terminated, truncated, _ = vec.step(actions)
        total += np.where(running, rewards, 0.0)
        running &= ~(terminated | truncated)
    return float(total.reshape(config.eval_games, vec.n_agents).sum(axis=1).mean())


def train(config: PPOConfig, progress: Callable[[int, float], None] | None = None) -> PPOResult:
    """Train one shared MlpPolicy with PPO; the before/after team returns and the curve."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.utils import set_random_seed

    torch.set_num_threads(config.torch_threads)
    vec = make_vec_env(config)
    n_agents = len(envs.make(config.env, **config.env_kwargs).possible_agents)
    set_random_seed(config.seed)  # not PPO(seed=): it calls env.seed, which SuperSuit lacks
    model = PPO(
        "MlpPolicy",
        vec,
        n_steps=config.n_steps,
        batch_size=config.batch_size,
        n_epochs=config.n_epochs,
        learning_rate=config.learning_rate,
        gamma=config.gamma,
        device="cpu",
        verbose=0,
    )
    before = team_return(model, config)
    curve: list[tuple[int, float]] = []

    class Curve(BaseCallback):
        """After every rollout: the mean team return of the last finished training episodes."""

        def _on_step(self) -> bool:
            return True

        def _on_rollout_end(self) -> None:
            episodes = self.model.ep_info_buffer
            if episodes:
                mean = float(np.mean([e["r"] for e in episodes])) * n_agents
                curve.append((self.num_timesteps, mean))
                if progress is not None:
                    progress(self.num_timesteps, mean)

    started = time.perf_counter()
    model.learn(total_timesteps=config.timesteps, callback=Curve())
    seconds = time.perf_counter() - started
    return PPOResult(config, before, team_return(model, config), seconds, curve, model)
