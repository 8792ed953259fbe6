"""Flat FACL on the Continuous Hallway: each agent has its own actor and critic (SPEC 2.1).

A batch holds R independent runs (GA members or repeat seeds). Learners are laid out
run-major, learner = 2 * run + agent. Each run draws its exploration noise and training starts
from its own random stream, so a run's result depends only on its genes and its seed, never
on which other runs share the batch.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from altruism_mj.config import setting
from altruism_mj.contract import Policy
from altruism_mj.games.hallway import HallwayBatch, HallwayConfig
from altruism_mj.games.hallway.testset import HALLWAY_VERSION, hallway_tests
from altruism_mj.play import play
from training.config import GAConfig, RepeatConfig, TrainConfig
from training.learners.discount import per_learning_step
from training.learners.facl import FACL, check_finite
from training.learners.fuzzy import FuzzyGrid
from training.learners.trained import TrainedBatch, genes_arrays

GENES = ("gamma_sharon", "gamma_diana", "w", "sigma")
NOISE_BLOCK = 512  # control steps of noise drawn per run at a time


@dataclass(frozen=True)
class HallwayLearner:
    """Fuzzy inputs and learning rates of each agent's FACL."""

    mfs: int = setting(7, "membership functions per input (SPEC: 7, so 7^4 = 2401 rules)", lo=2)
    alpha: float = setting(0.1, "critic learning rate (SPEC: 0.1)", lo=0.0)
    beta: float = setting(0.05, "actor learning rate (SPEC: 0.05)", lo=0.0)
    position_range: tuple[float, float] = setting((0.0, 15.0), "own position input range, m")
    velocity_range: tuple[float, float] = setting(
        (-1.0, 8.0), "velocity input range (own and partner), m/s"
    )
    relative_range: tuple[float, float] = setting(
        (-5.0, 5.0), "partner-minus-own position input range, m"
    )
    force_limit: float = setting(3.0, "actor output limit, N (SPEC: 3)", lo=0.0, lo_open=True)
    gamma_step: float | None = setting(
        None,
        "seconds the gamma genes are stated per (the reference's hallway: 0.001, one iteration);"
        " unset: per learning step. The learner uses gamma ** (learning step / gamma_step)",
        lo=0.0,
        lo_open=True,
    )

    clip_exploration: bool = setting(
        True,
        "the actor update's exploration term is the clipped u' - u (true), or the noise drawn"
        " (false; the reference's procedure does not say; the force is clipped either way)",
    )

    def ranges(self) -> list[tuple[float, float]]:
        return [self.position_range, self.velocity_range, self.relative_range, self.velocity_range]


@dataclass(frozen=True)
class HallwayHyper:
    """The tuned hyperparameters (GA genes)."""

    gamma_sharon: float = setting(0.95, "sharon's discount factor", lo=0.0, hi=1.0)
    gamma_diana: float = setting(0.95, "diana's discount factor", lo=0.0, hi=1.0)
    w: float = setting(0.5, "self-interest weight in the rewards", lo=0.0, hi=1.0)
    sigma: float = setting(0.5, "exploration noise std, N", lo=0.0)


@dataclass(frozen=True)
class HallwayExperiment:
    """Everything one hallway experiment needs; read from configs/hallway/*.toml."""

    game: HallwayConfig = field(default_factory=HallwayConfig)
    learner: HallwayLearner = field(default_factory=HallwayLearner)
    hyper: HallwayHyper = field(default_factory=HallwayHyper)
    train: TrainConfig = field(default_factory=TrainConfig)
    ga: GAConfig = field(default_factory=lambda: GAConfig(genes={g: (0.0, 1.0) for g in GENES}))
    repeat: RepeatConfig = field(default_factory=RepeatConfig)
    test_version: int = setting(HALLWAY_VERSION, "version of the fixed test set", lo=1)


class TrainedHallway(TrainedBatch):
    """The hallway: actor and critic (runs, 2, n_rules), one FACL per agent."""


def learning_step(exp: HallwayExperiment) -> float:
    """Seconds between two learning steps: each FACL updates every control period."""
    return exp.game.control_period


def make_grid(learner: HallwayLearner) -> FuzzyGrid:
    return FuzzyGrid(learner.ranges(), learner.mfs)


def train(
    exp: HallwayExperiment,
    genes: Sequence[dict[str, float]],
    seeds: Sequence[np.random.SeedSequence],
    progress: Callable[[int], None] | None = None,
) -> TrainedHallway:
    """Train ``len(genes)`` runs in one batch, each for ``exp.train.episodes`` episodes.

    ``progress`` is called with the number of episodes finished since its last call.
    """
    start_time = time.perf_counter()
    runs = len(genes)
    episodes = exp.train.episodes
    g = genes_arrays(genes, GENES)
    env = HallwayBatch(runs, exp.game, nthread=exp.train.threads)
    env.w = g["w"].copy()
    grid = make_grid(exp.learner)
    limit = exp.learner.force_limit
    facl = FACL(
        grid,
        2 * runs,
        gamma=per_learning_step(
            np.stack([g["gamma_sharon"], g["gamma_diana"]], axis=1).ravel(),
            exp.learner.gamma_step,
            learning_step(exp),
        ),
        sigma=np.repeat(g["sigma"], 2),
        alpha=exp.learner.alpha,
        beta=exp.learner.beta,
        output_limits=(-limit, limit),
        clip_exploration=exp.learner.clip_exploration,
    )
    streams = [np.random.default_rng(s) for s in seeds]
    starts = np.stack([env.sample_starts(rng, episodes) for rng in streams])  # (runs, episodes, 2)
    noise = np.empty((NOISE_BLOCK, runs * 2))  # step-major: one step's noise is one row
    noise_pos = NOISE_BLOCK

    episode = np.zeros(runs, dtype=np.int64)
    success = np.zeros((runs, episodes), dtype=bool)
    episode_steps = np.zeros((runs, episodes), dtype=np.int64)
    active = np.ones(runs, dtype=bool)
    n_active = runs
    all_runs = np.arange(runs)
    substeps = env.sim.substeps
    env.reset(all_runs, starts[:, 0])
    offsets = grid.corner_offsets(facl.flat_index(np.zeros((2 * runs, 1), dtype=np.int64)))
    flat, strength = _fire(grid, offsets, env)
    env_steps = 0
    control_step = 0

    def describe(learners: np.ndarray) -> str:
        runs_hit = sorted({int(i) // 2 for i in learners})
        return "; ".join(
            f"run {r} (genes {dict(genes[r])}, episode {episode[r]})" for r in runs_hit
        )

    # The hot loop: one control step of every active run per pass, a few dozen numpy calls on
    # (runs, 2) arrays. While every run is active (all but the last episodes), the masks are
    # skipped (None): they would select everything.
    ids = learning = None
    while n_active:
        if noise_pos == NOISE_BLOCK:
            for r, rng in enumerate(streams):  # once per NOISE_BLOCK steps, not per step
                noise[:, 2 * r : 2 * r + 2] = rng.standard_normal((NOISE_BLOCK, 2))
            noise_pos = 0
        u, value, weights = facl.act(flat, strength)
        drawn = noise[noise_pos]
        noise_pos += 1
        u_taken = facl.explore(u, drawn)
        check_finite(u_taken, control_step, describe, "action")  # before MuJoCo sees it
        step = env.step(u_taken.reshape(runs, 2), ids)
        env_steps += n_active * substeps
        flat_next, strength_next = _fire(grid, offsets, env)
        value_next = facl.value(flat_next, strength_next)
        done = step.terminated | step.truncated
        any_done = np.count_nonzero(done) > 0
        if any_done:  # V(s') = 0 for terminal transitions
            value_next = np.where(np.repeat(step.terminated, 2), 0.0, value_next)
        delta = facl.learn(
            flat,
            strength,
            value,
            weights,
            step.reward.reshape(-1),
            value_next,
            facl.exploration(u, u_taken, drawn),
            learning,
        )
        check_finite(delta, control_step, describe, "TD error")
        control_step += 1

        if any_done:
            finished = np.flatnonzero(done)
            success[finished, episode[finished]] = step.success[finished]
            episode_steps[finished, episode[finished]] = env.steps[finished]
            episode[finished] += 1
            if progress is not None:
                progress(len(finished))
            active &= episode < episodes
            restart = finished[episode[finished] < episodes]
            if len(restart) < len(finished):  # some runs are done: mask them from now on
                n_active = int(active.sum())
                ids = all_runs[active]
                learning = np.repeat(active, 2)
            if len(restart):
                env.reset(restart, starts[restart, episode[restart]])
                rows = (2 * restart[:, None] + np.arange(2)).reshape(-1)
                index, strength_rows = grid.fire(env.observations()[restart].reshape(-1, 4))
                flat_next[rows] = index + rows[:, None] * grid.n_rules  # only they moved
                strength_next[rows] = strength_rows
        flat, strength = flat_next, strength_next

    return TrainedHallway(
        actor=facl.actor.reshape(runs, 2, -1).copy(),
        critic=facl.critic.reshape(runs, 2, -1).copy(),
        genes=[dict(m) for m in genes],
        success=success,
        episode_steps=episode_steps,
        env_steps=env_steps,
        wall_seconds=time.perf_counter() - start_time,
        substeps=env.sim.substeps,
    )


def _fire(grid: FuzzyGrid, offsets: np.ndarray, env: HallwayBatch) -> tuple[np.ndarray, np.ndarray]:
    """Fired rules of every agent as indices into the FACL's flat tables, and strengths."""
    return grid.fire(env.observations().reshape(-1, 4), offsets)


@dataclass
class HallwayRollout:
    """Greedy test games of every run: outcomes and, when recorded, per-step trajectories."""

    passed: np.ndarray  # (runs, n_tests) bool
    time: np.ndarray  # (T,) s
    position: np.ndarray  # (runs, n_tests, T, 2), NaN after the episode ended
    velocity: np.ndarray  # (runs, n_tests, T, 2)
    force: np.ndarray  # (runs, n_tests, T, 2)
    steps: np.ndarray  # (runs, n_tests) control steps taken


def greedy_policy(exp: HallwayExperiment, actor: np.ndarray) -> Policy:
    """The noise-free ``policy(env)`` of ``actor`` (n_envs, 2, n_rules), one row per env."""
    grid = make_grid(exp.learner)
    limit = exp.learner.force_limit
    flat_weights = np.ascontiguousarray(actor).reshape(-1)
    offsets = (np.arange(actor.shape[0] * 2) * grid.n_rules)[:, None]

    def policy(env: HallwayBatch) -> np.ndarray:
        index, strength = grid.fire(env.observations().reshape(-1, 4))
        u = (flat_weights[index + offsets] * strength).sum(axis=1)
        return np.clip(u, -limit, limit).reshape(-1, 2)

    return policy


def evaluate(
    exp: HallwayExperiment, actor: np.ndarray, record: bool = False, tests: np.ndarray | None = None
) -> HallwayRollout:
    """Play every test game greedily (no noise) for every run in ``actor`` (runs, 2, n_rules)."""
    starts = (
        hallway_tests(exp.test_version) if tests is None else np.asarray(tests, dtype=np.float64)
    )
    runs, n_tests = actor.shape[0], len(starts)
    policy = greedy_policy(exp, np.repeat(actor, n_tests, axis=0))
    played = play(
        HallwayBatch,
        exp.game,
        np.tile(starts, (runs, 1)),
        policy,
        record=record,
        nthread=exp.train.threads,
    )
    n_steps = len(played.time)
    shape = (runs, n_tests, n_steps, 2)
    empty = np.empty((runs * n_tests, 0, 2))
    names = ("position", "velocity", "force")
    trace = {k: played.trace.get(k, empty).reshape(shape) for k in names}
    return HallwayRollout(
        passed=played.success.reshape(runs, n_tests),
        time=played.time,
        steps=played.steps.reshape(runs, n_tests),
        **trace,
    )


def replay(exp: HallwayExperiment, rollout: HallwayRollout, test: int, run: int = 0):
    """The model and per-step qpos of one recorded test game, for rendering."""
    position = rollout.position[run, test]
    keep = ~np.isnan(position[:, 0])
    env = HallwayBatch(1, exp.game)
    qpos = np.tile(env.sim.model.qpos0, (int(keep.sum()), 1))
    qpos[:, env.x_address] = position[keep]
    return env.sim.model, rollout.time[keep], qpos


#: the experiment type of this game (``GameLearning.from_module`` reads it)
EXPERIMENT = HallwayExperiment
