"""Flat FACL on the merge: each agent has its own actor and critic over four inputs.

Built on the project's public learning parts only: :class:`training.learners.fuzzy.FuzzyGrid`,
the batched :class:`training.learners.facl.FACL`, :class:`training.learners.trained.TrainedBatch`,
:func:`training.learners.trained.genes_arrays` and ``fitness``, and the experiment sections of
:mod:`training.config`.

A batch holds R independent runs (GA members or repeat seeds), laid out run-major: learner =
2 * run + agent. Each run draws its exploration noise and its training starts from its own
stream, so a run's result depends only on its genes and seed, never on its batch mates.

An agent that has crossed the finish line has left the game: that crossing is a terminal
transition for its learner (V(s') = 0), and it learns nothing more until the next episode.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from altruism_mj.config import setting
from altruism_mj.contract import Policy
from altruism_mj.play import play
from examples.merge.core import AGENTS, FORCE_LIMIT, MergeBatch, MergeConfig
from examples.merge.testset import MERGE_VERSION, merge_tests
from training.config import GAConfig, RepeatConfig, TrainConfig
from training.learners.facl import FACL, check_finite
from training.learners.fuzzy import FuzzyGrid
from training.learners.trained import TrainedBatch, fitness, genes_arrays

GENES = ("gamma_ada", "gamma_bo", "w", "sigma")
NOISE_BLOCK = 512  # control steps of noise drawn per run at a time
N_INPUTS = 4


@dataclass(frozen=True)
class MergeLearner:
    """Fuzzy inputs and learning rates of each agent's FACL."""

    mfs: int = setting(5, "membership functions per input (5^4 = 625 rules)", lo=2)
    alpha: float = setting(0.1, "critic learning rate", lo=0.0)
    beta: float = setting(0.05, "actor learning rate", lo=0.0)
    position_range: tuple[float, float] = setting((0.0, 14.0), "own position input range, m")
    velocity_range: tuple[float, float] = setting(
        (-1.0, 9.0), "velocity input range (own and partner), m/s"
    )
    relative_range: tuple[float, float] = setting(
        (-3.0, 3.0), "partner-minus-own position input range, m"
    )
    force_limit: float = setting(FORCE_LIMIT, "actor output limit, N", lo=0.0, lo_open=True)

    def ranges(self) -> list[tuple[float, float]]:
        return [self.position_range, self.velocity_range, self.relative_range, self.velocity_range]


@dataclass(frozen=True)
class MergeHyper:
    """The tuned hyperparameters (GA genes)."""

    gamma_ada: float = setting(0.9, "ada's discount factor per control step", lo=0.0, hi=1.0)
    gamma_bo: float = setting(0.9, "bo's discount factor per control step", lo=0.0, hi=1.0)
    w: float = setting(0.5, "self-interest weight in the rewards", lo=0.0, hi=1.0)
    sigma: float = setting(1.0, "exploration noise std, N", lo=0.0)


@dataclass(frozen=True)
class MergeExperiment:
    """Everything one merge experiment needs; read from examples/merge/configs/*.toml."""

    game: MergeConfig = field(default_factory=MergeConfig)
    learner: MergeLearner = field(default_factory=MergeLearner)
    hyper: MergeHyper = field(default_factory=MergeHyper)
    train: TrainConfig = field(default_factory=lambda: TrainConfig(episodes=2000))
    ga: GAConfig = field(default_factory=lambda: GAConfig(genes={g: (0.0, 1.0) for g in GENES}))
    repeat: RepeatConfig = field(default_factory=RepeatConfig)
    test_version: int = setting(MERGE_VERSION, "version of the fixed test set", lo=1)


def make_grid(learner: MergeLearner) -> FuzzyGrid:
    return FuzzyGrid(learner.ranges(), learner.mfs)


def train(
    exp: MergeExperiment,
    genes: Sequence[dict[str, float]],
    seeds: Sequence[np.random.SeedSequence],
    progress: Callable[[int], None] | None = None,
) -> TrainedBatch:
    """Train ``len(genes)`` runs in one batch, each for ``exp.train.episodes`` episodes.

    ``progress`` is called with the number of episodes finished since its last call.
    """
    start_time = time.perf_counter()
    runs, episodes = len(genes), exp.train.episodes
    g = genes_arrays(genes, GENES)
    env = MergeBatch(runs, exp.game, nthread=exp.train.threads)
    env.w = g["w"].copy()
    grid = make_grid(exp.learner)
    limit = exp.learner.force_limit
    facl = FACL(
        grid,
        2 * runs,
        gamma=np.stack([g["gamma_ada"], g["gamma_bo"]], axis=1).ravel(),
        sigma=np.repeat(g["sigma"], 2),
        alpha=exp.learner.alpha,
        beta=exp.learner.beta,
        output_limits=(-limit, limit),
    )
    streams = [np.random.default_rng(s) for s in seeds]
    starts = np.stack([env.sample_starts(rng, episodes) for rng in streams])  # (runs, ep, 2)
    noise = np.empty((NOISE_BLOCK, 2 * runs))  # step-major: one step's noise is one row
    noise_pos = NOISE_BLOCK

    episode = np.zeros(runs, dtype=np.int64)
    success = np.zeros((runs, episodes), dtype=bool)
    episode_steps = np.zeros((runs, episodes), dtype=np.int64)
    active = np.ones(runs, dtype=bool)
    all_runs = np.arange(runs)
    ids: np.ndarray | None = None  # None while every run is active: the core skips the masks
    substeps = env.sim.substeps
    env.reset(all_runs, starts[:, 0])
    offsets = grid.corner_offsets(facl.flat_index(np.zeros((2 * runs, 1), dtype=np.int64)))
    flat, strength = grid.fire(env.observations().reshape(-1, N_INPUTS), offsets)
    env_steps = control_step = 0

    def describe(learners: np.ndarray) -> str:
        hit = sorted({int(i) // 2 for i in learners})
        return "; ".join(f"run {r} (genes {dict(genes[r])}, episode {episode[r]})" for r in hit)

    while active.any():
        if noise_pos == NOISE_BLOCK:
            for r, rng in enumerate(streams):  # once per NOISE_BLOCK steps, not per step
                noise[:, 2 * r : 2 * r + 2] = rng.standard_normal((NOISE_BLOCK, 2))
            noise_pos = 0
        # an agent learns from this step if its run is still training and it has not finished
        learning = (~env.finished & active[:, None]).reshape(-1)
        u, value, weights = facl.act(flat, strength)
        u_taken = facl.explore(u, noise[noise_pos])
        noise_pos += 1
        check_finite(u_taken, control_step, describe, "action")  # before MuJoCo sees it
        step = env.step(u_taken.reshape(runs, 2), ids)
        env_steps += (runs if ids is None else len(ids)) * substeps
        flat_next, strength_next = grid.fire(env.observations().reshape(-1, N_INPUTS), offsets)
        value_next = facl.value(flat_next, strength_next)
        terminal = (env.finished | step.terminated[:, None]).reshape(-1)  # V(s') = 0 there
        value_next = np.where(terminal, 0.0, value_next)
        delta = facl.learn(
            flat,
            strength,
            value,
            weights,
            step.reward.reshape(-1),
            value_next,
            u_taken - u,
            learning,
        )
        check_finite(delta, control_step, describe, "TD error")
        control_step += 1

        done = np.flatnonzero(step.terminated | step.truncated)
        if len(done):
            success[done, episode[done]] = step.success[done]
            episode_steps[done, episode[done]] = env.steps[done]
            episode[done] += 1
            if progress is not None:
                progress(len(done))
            restart = done[episode[done] < episodes]
            if len(restart) < len(done):  # some runs are done: mask them from now on
                active &= episode < episodes
                ids = all_runs[active]
            if len(restart):
                env.reset(restart, starts[restart, episode[restart]])
                rows = (2 * restart[:, None] + np.arange(2)).reshape(-1)
                obs = env.observations()[restart].reshape(-1, N_INPUTS)
                index, strength_rows = grid.fire(obs)
                flat_next[rows] = index + rows[:, None] * grid.n_rules  # only they moved
                strength_next[rows] = strength_rows
        flat, strength = flat_next, strength_next

    return TrainedBatch(
        actor=facl.actor.reshape(runs, 2, -1).copy(),
        critic=facl.critic.reshape(runs, 2, -1).copy(),
        genes=[dict(m) for m in genes],
        success=success,
        episode_steps=episode_steps,
        env_steps=env_steps,
        wall_seconds=time.perf_counter() - start_time,
        substeps=substeps,
    )


@dataclass
class MergeRollout:
    """Greedy test games of every run: outcomes and, when recorded, per-step trajectories."""

    passed: np.ndarray  # (runs, n_tests) bool: both finished, no collision
    collided: np.ndarray  # (runs, n_tests) bool
    time: np.ndarray  # (T,) s
    position: np.ndarray  # (runs, n_tests, T, 2), NaN after the game ended
    velocity: np.ndarray  # (runs, n_tests, T, 2)
    force: np.ndarray  # (runs, n_tests, T, 2)
    steps: np.ndarray  # (runs, n_tests) control steps played


def greedy_policy(exp: MergeExperiment, actor: np.ndarray) -> Policy:
    """The noise-free ``policy(env)`` of ``actor`` (n_envs, 2, n_rules), one row per env."""
    grid = make_grid(exp.learner)
    limit = exp.learner.force_limit
    flat_weights = np.ascontiguousarray(actor).reshape(-1)
    offsets = (np.arange(actor.shape[0] * 2) * grid.n_rules)[:, None]

    def policy(env: MergeBatch) -> np.ndarray:
        index, strength = grid.fire(env.observations().reshape(-1, N_INPUTS))
        u = (flat_weights[index + offsets] * strength).sum(axis=1)
        return np.clip(u, -limit, limit).reshape(-1, 2)

    return policy


def evaluate(
    exp: MergeExperiment, actor: np.ndarray, record: bool = False, tests: np.ndarray | None = None
) -> MergeRollout:
    """Play every test game greedily (no noise) for every run in ``actor`` (runs, 2, n_rules)."""
    starts = merge_tests(exp.test_version) if tests is None else np.asarray(tests, dtype=float)
    runs, n_tests = actor.shape[0], len(starts)
    policy = greedy_policy(exp, np.repeat(actor, n_tests, axis=0))
    played = play(
        MergeBatch,
        exp.game,
        np.tile(starts, (runs, 1)),
        policy,
        record=record,
        nthread=exp.train.threads,
    )
    frames = len(played.time)
    traces = {
        k: played.trace.get(k, np.empty((runs * n_tests, 0, 2))).reshape(runs, n_tests, frames, 2)
        for k in ("position", "velocity", "force")
    }
    return MergeRollout(
        passed=played.success.reshape(runs, n_tests),
        collided=played.outcome["collided"].reshape(runs, n_tests),
        time=played.time,
        steps=played.steps.reshape(runs, n_tests),
        **traces,
    )


def replay(exp: MergeExperiment, rollout: MergeRollout, test: int, run: int = 0):
    """The model, frame times and per-frame qpos of one recorded test game, for rendering."""
    position = rollout.position[run, test]
    keep = ~np.isnan(position[:, 0])
    env = MergeBatch(1, exp.game)
    qpos = np.tile(env.sim.model.qpos0, (int(keep.sum()), 1))
    qpos[:, env.x_address] = position[keep]
    return env.sim.model, rollout.time[keep], qpos


__all__ = [
    "AGENTS",
    "GENES",
    "MergeExperiment",
    "MergeRollout",
    "evaluate",
    "fitness",
    "replay",
    "train",
]

#: the experiment type of this game (``GameLearning.from_module`` reads it)
EXPERIMENT = MergeExperiment
