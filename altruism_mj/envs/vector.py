"""A Gymnasium ``VectorEnv`` over a batched core: N games in one ``mujoco.batch.Batch``.

>>> from altruism_mj import envs
>>> vec = envs.make_vector("room-v0", num_games=64)
>>> obs, infos = vec.reset(seed=0)  # (64 * 5, 5) float32: one row per agent of each game
>>> obs, rewards, terminations, truncations, infos = vec.step(vec.action_space.sample())

Why this shape: RL libraries consume single-agent vector envs, and parameter sharing, the usual
way to train a team with them, is exactly "every agent of every game is one sub-env" (what
SuperSuit's ``pettingzoo_env_to_vec_env_v1`` makes of a ParallelEnv, one game at a time). Here
the N games step together in the batched core the FACL trainers use, with no Python loop over
games or agents, so ``num_envs = num_games * n_agents`` and sub-env ``g * n_agents + a`` is
agent ``a`` of game ``g``.

Conventions (docs/rl_libraries.md):

- observations are float32 (the per-agent observation of the PettingZoo env, cast); Box actions
  are float32, Discrete ones stay integers; rewards are float64, exactly the PettingZoo env's;
- a finished game resets in the same step (``metadata["autoreset_mode"]`` is
  ``AutoresetMode.SAME_STEP``): the returned observation is the new episode's first one, and
  ``infos["final_obs"]`` (num_envs, obs) holds the last one of the finished episode, where
  ``infos["_final_obs"]`` is True (rows of games still running repeat the returned row);
- ``infos`` holds every reward term, ``individual`` (R_ind) and ``success``, as (num_envs,)
  arrays with their all-True ``_key`` masks;
- ``reset(seed=s)`` seeds game ``g`` with ``s + g``, and each game draws its next starts from its
  own stream, so game ``g`` plays what a PettingZoo env reset with ``seed=s + g`` plays under the
  same actions, bit for bit (tests/test_vector_env.py). Drawing per game loops over the games
  that just finished, once per episode, never per step.

The env pickles and deep-copies as the PettingZoo envs do (:mod:`altruism_mj.envs.base`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from altruism_mj.envs.base import BatchOfOneEnv, core_state, restore_core


def float32_space(space: spaces.Space) -> spaces.Space:
    """``space`` with float32 in place of any float64 Box (bounds cast; casting is monotonic,
    so a cast observation stays inside the cast bounds); other spaces as they are."""
    if isinstance(space, spaces.Box) and space.dtype != np.float32:
        low, high = space.low.astype(np.float32), space.high.astype(np.float32)
        return spaces.Box(low, high, shape=space.shape, dtype=np.float32)
    return space


class GameVectorEnv(VectorEnv):
    """``num_games`` games of one registered env stepped in one batch, each agent a sub-env.

    Built from a PettingZoo env of this package (any :class:`BatchOfOneEnv`): its config, ``w``
    and spaces are taken, and its class's :meth:`~BatchOfOneEnv.batch_action` and
    :meth:`~BatchOfOneEnv.batch_observations` map actions and observations for all games at
    once. ``nthread`` is MuJoCo's batch threads (0: all cores, at most ``num_games``); results
    do not depend on it.
    """

    def __init__(self, env: BatchOfOneEnv, num_games: int, nthread: int = 0):
        if not isinstance(env, BatchOfOneEnv):
            raise TypeError(
                f"GameVectorEnv needs an env on a batched core (BatchOfOneEnv), "
                f"got {type(env).__name__}"
            )
        if int(num_games) < 1:
            raise ValueError(f"num_games must be at least 1, got {num_games}")
        agents = tuple(env.possible_agents)
        obs_space, act_space = env.observation_space(agents[0]), env.action_space(agents[0])
        for agent in agents[1:]:
            if env.observation_space(agent) != obs_space or env.action_space(agent) != act_space:
                raise ValueError(
                    f"{env.env_id}: agents' spaces differ; one sub-env per agent "
                    "needs the same spaces for all"
                )
        self.env_id: str = env.env_id
        self.game: str = env.game
        self.config: Any = env.config
        self.agents: tuple[str, ...] = agents
        self.reward_terms: tuple[str, ...] = tuple(env.reward_terms)
        self.num_games = int(num_games)
        self.n_agents = len(agents)
        self.num_envs = self.num_games * self.n_agents
        self.render_mode = None
        self.metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}
        self._env_type = type(env)
        self._nthread = nthread
        self._start_shape = tuple(env.spec.start_shape)
        self.single_observation_space = float32_space(obs_space)
        self.single_action_space = float32_space(act_space)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._action_shape: tuple[int, ...] = tuple(self.single_action_space.shape or ())
        self._core = env.spec.make_core(self.num_games, self.config, nthread=nthread)
        self._core.w[:] = env._batch.w[0]
        children = np.random.SeedSequence().spawn(self.num_games)
        self._rngs = [np.random.default_rng(child) for child in children]
        self._everyone = np.ones(self.num_envs, dtype=bool)
        self._everyone.flags.writeable = False
        self._started = False

    # the episode ------------------------------------------------------------------------------
    def reset(
        self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every game. ``seed``: an int (game g gets ``seed + g``) or one per game.

        Options: ``{"starts": (num_games, *start_shape)}``, ``{"test": k}`` (test game k in every
        game, or one k per game); otherwise each game's starts come from its own stream.
        """
        if seed is not None:
            if isinstance(seed, int | np.integer):
                seeds = [int(seed) + g for g in range(self.num_games)]
            else:
                seeds = [int(s) for s in seed]
            if len(seeds) != self.num_games:
                raise ValueError(f"got {len(seeds)} seeds for {self.num_games} games")
            super().reset(seed=seeds[0])
            self._rngs = [np.random.default_rng(s) for s in seeds]
        options = options or {}
        every = np.arange(self.num_games)
        if "starts" in options:
            starts = np.asarray(options["starts"], dtype=np.float64)
            if starts.shape != (self.num_games, *self._start_shape):
                raise ValueError(
                    f"starts of shape {starts.shape}, expected "
                    f"{(self.num_games, *self._start_shape)}"
                )
        elif "test" in options:
            from altruism_mj.games import game_spec

            spec = game_spec(self.game)
            tests = np.broadcast_to(np.asarray(options["test"], dtype=np.int64), every.shape)
            starts = spec.test_starts(spec.test_version)[tests]
        else:
            starts = self._draw(every)
        self._core.reset(every, starts)
        self._started = True
        return self._observations(), {}

    def _draw(self, games: np.ndarray) -> np.ndarray:
        """(len(games), *start_shape) starts, each game from its own stream (once an episode)."""
        return np.concatenate([self._core.sample_starts(self._rngs[g], 1) for g in games])

    def _observations(self) -> np.ndarray:
        obs = self._env_type.batch_observations(self._core)
        return obs.reshape(self.num_envs, -1).astype(np.float32)

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One control step of every game; finished games reset at once (SAME_STEP)."""
        if not self._started:
            raise RuntimeError("step() called before reset()")
        actions = np.asarray(actions)
        if actions.shape[:1] != (self.num_envs,):
            raise ValueError(
                f"actions of shape {actions.shape}: expected {self.num_envs} rows "
                f"({self.num_games} games x {self.n_agents} agents)"
            )
        shaped = actions.reshape(self.num_games, self.n_agents, *self._action_shape)
        result = self._core.step(self._env_type.batch_action(self._core, shaped))
        a = self.n_agents
        infos: dict[str, Any] = {}
        for name in self.reward_terms:
            infos[name], infos["_" + name] = result.terms[name].reshape(-1), self._everyone
        infos["individual"], infos["_individual"] = result.individual.reshape(-1), self._everyone
        infos["success"], infos["_success"] = np.repeat(result.success, a), self._everyone
        rewards = np.array(result.reward, dtype=np.float64).reshape(-1)
        terminations = np.repeat(result.terminated, a)
        truncations = np.repeat(result.truncated, a)
        observations = self._observations()
        done = result.terminated | result.truncated
        if done.any():
            infos["final_obs"], infos["_final_obs"] = observations, np.repeat(done, a)
            games = np.flatnonzero(done)
            self._core.reset(games, self._draw(games))
            observations = self._observations()
        return observations, rewards, terminations, truncations, infos

    # copies ----------------------------------------------------------------------------------
    def __getstate__(self) -> dict[str, Any]:
        state = {k: v for k, v in self.__dict__.items() if k != "_core"}
        state["_core_state"] = core_state(self._core)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        from altruism_mj.games import game_spec

        state = dict(state)
        saved = state.pop("_core_state")
        self.__dict__.update(state)
        spec = game_spec(self.game)
        self._core = spec.make_core(self.num_games, self.config, nthread=self._nthread)
        restore_core(self._core, saved)

    def close(self, **kwargs: Any) -> None:
        self.closed = True

    def __repr__(self) -> str:
        return f"GameVectorEnv({self.env_id}, num_games={self.num_games}, agents={self.n_agents})"
