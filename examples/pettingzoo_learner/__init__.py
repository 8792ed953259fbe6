"""An off-the-shelf learner that sees the games only through the PettingZoo API.

The learner is augmented random search (ARS, Mania, Guy and Recht 2018, variant V2-t) on a
linear policy whose parameters all agents share. It is written against nothing but
``altruism_mj.envs.make(...)`` and the ``ParallelEnv`` methods ``reset``, ``step``,
``observation_space``, ``action_space`` and ``agents``; it imports neither ``training`` (the
fuzzy actor-critic code) nor the games' internals. It is the proof that a learner of your own
needs no more than that.

Why ARS: it needs no gradients of the policy, only episode returns, so the same twenty lines
serve Box and Discrete actions; antithetic pairs played from the same starts cancel most of
the noise of random starts, which is what makes it improve within a few dozen iterations.

>>> from altruism_mj import envs
>>> from examples.pettingzoo_learner import ARSConfig, train
>>> env = envs.make("hallway", max_episode_seconds=20.0)
>>> result = train(env, ARSConfig(iterations=3, seed=0))
>>> len(result.history)
3

``result.history[i]`` is the mean, over the ``2 × directions × episodes`` rollouts of
iteration ``i``, of the episode return **summed over all agents** (the team return).

Run it: ``python -m examples.pettingzoo_learner --env hallway --iterations 20``.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from gymnasium import spaces


@dataclass(frozen=True)
class ARSConfig:
    """ARS hyperparameters; the defaults learn the hallway in a few seconds."""

    iterations: int = 20
    #: random directions tried per iteration; each is played as +δ and −δ
    directions: int = 8
    #: the best directions (by max of the ± returns) that enter the update
    top: int = 4
    step_size: float = 0.02
    #: scale of the parameter perturbation, in units of normalised observations
    noise: float = 0.1
    #: starts per rollout; every direction of an iteration plays the same starts
    episodes: int = 1
    seed: int = 0

    def __post_init__(self) -> None:
        if not 1 <= self.top <= self.directions:
            raise ValueError(f"top ({self.top}) must lie in 1..directions ({self.directions})")
        if self.iterations < 1 or self.episodes < 1:
            raise ValueError("iterations and episodes must be at least 1")


class Normaliser:
    """Maps an observation to roughly unit scale, one rule per dimension.

    A dimension with finite Box bounds is mapped linearly onto [-1, 1]: the space says its
    range, so nothing has to be learned. An unbounded dimension uses the running mean and
    standard deviation of every observation seen so far (ARS "V2"); the statistics are
    frozen during an iteration and refreshed after it, so the ± rollouts of one direction
    see the same policy.
    """

    def __init__(self, space: spaces.Box):
        low = np.asarray(space.low, dtype=np.float64).reshape(-1)
        high = np.asarray(space.high, dtype=np.float64).reshape(-1)
        self.fixed = np.isfinite(low) & np.isfinite(high) & (high > low)
        self.mean = np.zeros_like(low)
        self.std = np.ones_like(low)
        self.mean[self.fixed] = (low[self.fixed] + high[self.fixed]) / 2
        self.std[self.fixed] = (high[self.fixed] - low[self.fixed]) / 2
        self._count = 0
        self._sum = np.zeros_like(self.mean)
        self._sumsq = np.zeros_like(self.mean)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return (obs - self.mean) / self.std

    def record(self, obs: np.ndarray) -> None:
        """Accumulate a batch of observations (agents, dim) for the next refresh."""
        self._count += obs.shape[0]
        self._sum += obs.sum(axis=0)
        self._sumsq += (obs**2).sum(axis=0)

    def refresh(self) -> None:
        if self._count < 2:
            return
        mean = self._sum / self._count
        std = np.sqrt(np.maximum(self._sumsq / self._count - mean**2, 0.0))
        free = ~self.fixed
        self.mean[free] = mean[free]
        self.std[free] = np.where(std[free] > 1e-8, std[free], 1.0)


class LinearPolicy:
    """One linear map ``z = W s + b`` shared by every agent, read as that agent's action.

    Box actions: ``z`` is squashed with tanh onto the action bounds (or used as is where a
    bound is infinite). Discrete actions: ``z`` holds one score per action and the agent takes
    the best one; exploration comes from ARS's parameter noise, not from the policy.
    """

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Space):
        if not isinstance(observation_space, spaces.Box):
            raise TypeError(f"observations must be a Box, got {observation_space}")
        self.obs_dim = int(np.prod(observation_space.shape))
        self.discrete = isinstance(action_space, spaces.Discrete)
        if isinstance(action_space, spaces.Discrete):
            self.out_dim = int(action_space.n)
            self.start = int(action_space.start)
        elif isinstance(action_space, spaces.Box):
            self.out_dim = int(np.prod(action_space.shape))
            self.shape = action_space.shape
            self.low = np.asarray(action_space.low, dtype=np.float64).reshape(-1)
            self.high = np.asarray(action_space.high, dtype=np.float64).reshape(-1)
            self.bounded = np.isfinite(self.low) & np.isfinite(self.high)
        else:
            raise TypeError(f"actions must be Box or Discrete, got {action_space}")
        self.n_params = self.out_dim * (self.obs_dim + 1)

    def actions(self, theta: np.ndarray, s: np.ndarray) -> list[Any]:
        """Actions for a batch of normalised observations ``s`` (agents, obs_dim)."""
        weights = theta.reshape(self.out_dim, self.obs_dim + 1)
        z = s @ weights[:, :-1].T + weights[:, -1]
        if self.discrete:
            return [self.start + int(k) for k in np.argmax(z, axis=1)]
        mid, half = (self.high + self.low) / 2, (self.high - self.low) / 2
        a = np.where(self.bounded, mid + half * np.tanh(z), z)
        return [row.reshape(self.shape) for row in a]


@dataclass
class TrainResult:
    """What :func:`train` returns. ``history`` is per iteration, summed over agents."""

    history: list[float]
    theta: np.ndarray
    theta0: np.ndarray
    policy: LinearPolicy
    normaliser: Normaliser
    episodes: int = 0
    env_steps: int = 0
    seconds: float = 0.0
    agents: list[str] = field(default_factory=list)


def make_policy(env: Any) -> tuple[LinearPolicy, Normaliser]:
    """The shared policy and normaliser for ``env``; every agent must have the same spaces."""
    agents = list(env.possible_agents)
    obs_space, act_space = env.observation_space(agents[0]), env.action_space(agents[0])
    for agent in agents[1:]:
        if env.observation_space(agent) != obs_space or env.action_space(agent) != act_space:
            raise ValueError("parameter sharing needs the same spaces for every agent")
    return LinearPolicy(obs_space, act_space), Normaliser(obs_space)


def rollout(
    env: Any,
    policy: LinearPolicy,
    normaliser: Normaliser,
    theta: np.ndarray,
    seed: int,
    record: bool = False,
) -> tuple[float, int]:
    """Play one episode from ``reset(seed=seed)``; the return summed over agents, and steps."""
    observations, _ = env.reset(seed=seed)
    total, steps = 0.0, 0
    while env.agents:
        agents = list(env.agents)
        obs = np.stack([np.asarray(observations[a], dtype=np.float64).reshape(-1) for a in agents])
        if record:
            normaliser.record(obs)
        actions = dict(zip(agents, policy.actions(theta, normaliser(obs)), strict=True))
        observations, rewards, _, _, _ = env.step(actions)
        total += float(sum(rewards.values()))
        steps += 1
    return total, steps


def evaluate(env: Any, result: TrainResult, seeds: list[int], initial: bool = False) -> float:
    """Mean team return of the learned (or, with ``initial``, the starting) parameters."""
    theta = result.theta0 if initial else result.theta
    returns = [rollout(env, result.policy, result.normaliser, theta, s)[0] for s in seeds]
    return float(np.mean(returns))


def train(
    env: Any,
    config: ARSConfig = ARSConfig(),  # frozen, so sharing the default is safe
    progress: Callable[[int, float], None] | None = None,
) -> TrainResult:
    """Train a shared linear policy on ``env`` with ARS V2-t; seeded by ``config.seed``.

    Each iteration draws ``directions`` perturbations δ and ``episodes`` start seeds, plays
    θ + νδ and θ − νδ from those starts, and moves θ along the ``top`` directions weighted by
    their return differences, divided by the spread of those returns so that the step does
    not depend on the scale of the game's rewards.
    """
    rng = np.random.default_rng(config.seed)
    policy, normaliser = make_policy(env)
    theta = np.zeros(policy.n_params)
    result = TrainResult([], theta, theta.copy(), policy, normaliser, agents=env.possible_agents)
    started = time.perf_counter()
    for iteration in range(config.iterations):
        deltas = rng.standard_normal((config.directions, policy.n_params))
        seeds = [int(s) for s in rng.integers(0, 2**31 - 1, size=config.episodes)]
        returns = np.zeros((config.directions, 2))
        for d, delta in enumerate(deltas):
            for side, sign in enumerate((1.0, -1.0)):
                candidate = theta + sign * config.noise * delta
                for seed in seeds:
                    ret, steps = rollout(env, policy, normaliser, candidate, seed, record=True)
                    returns[d, side] += ret / config.episodes
                    result.env_steps += steps
                    result.episodes += 1
        best = np.argsort(-returns.max(axis=1))[: config.top]
        spread = returns[best].std()
        if spread > 1e-12:
            diff = returns[best, 0] - returns[best, 1]
            theta = theta + config.step_size / (config.top * spread) * (diff @ deltas[best])
        normaliser.refresh()
        result.history.append(float(returns.mean()))
        if progress is not None:
            progress(iteration, result.history[-1])
    result.theta = theta
    result.seconds = time.perf_counter() - started
    return result


def env_kwarg(text: str) -> tuple[str, Any]:
    """An env keyword from the command line, ``key=value``: the value is read as JSON where
    it parses (numbers, lists), else as text."""
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got '{text}'")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        return key, value
