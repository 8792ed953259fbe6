"""Flat FACL on the Continuous Hallway: each agent has its own actor and critic (SPEC 2.1).

Training is the shared flat trainer (:func:`training.learners.flat_trainer.train_flat`) on the
hallway's :func:`task`: a batch holds R independent runs (GA members or repeat seeds), learners
laid out run-major, learner = 2 * run + agent, each run drawing its exploration noise and
training starts from its own random stream, so a run's result depends only on its genes and its
seed, never on which other runs share the batch. This module adds the experiment, the greedy
policy, the test games and their replay.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from altruism_mj.config import setting
from altruism_mj.contract import Policy
from altruism_mj.games.hallway import HallwayBatch, HallwayConfig
from altruism_mj.games.hallway.testset import HALLWAY_VERSION, hallway_tests
from altruism_mj.play import play
from training.config import GAConfig, RepeatConfig, TrainConfig
from training.learners.flat_trainer import FlatTask, train_flat
from training.learners.fuzzy import FuzzyGrid
from training.learners.settings import FACLSettings
from training.learners.trained import TrainedBatch

GENES = ("gamma_sharon", "gamma_diana", "w", "sigma")


@dataclass(frozen=True)
class HallwayLearner(FACLSettings):
    """Fuzzy inputs and output limit of each agent's FACL; the learning rates, ``gamma_step``
    and ``clip_exploration`` are every FACL's (:class:`training.learners.settings.FACLSettings`).
    """

    mfs: int = setting(7, "membership functions per input (SPEC: 7, so 7^4 = 2401 rules)", lo=2)
    position_range: tuple[float, float] = setting((0.0, 15.0), "own position input range, m")
    velocity_range: tuple[float, float] = setting(
        (-1.0, 8.0), "velocity input range (own and partner), m/s"
    )
    relative_range: tuple[float, float] = setting(
        (-5.0, 5.0), "partner-minus-own position input range, m"
    )
    force_limit: float = setting(3.0, "actor output limit, N (SPEC: 3)", lo=0.0, lo_open=True)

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


def learning_step(exp: HallwayExperiment) -> float:
    """Seconds between two learning steps: each FACL updates every control period."""
    return exp.game.control_period


def make_grid(learner: HallwayLearner) -> FuzzyGrid:
    return FuzzyGrid(learner.ranges(), learner.mfs)


def task(exp: HallwayExperiment) -> FlatTask[HallwayBatch]:
    """The hallway's part of the flat trainer: the core's observations are the grid's inputs
    (own x, own v, partner x - own x, partner v), forces within +-force_limit, and only the
    crossing of the line ends an agent's episode."""
    limit = exp.learner.force_limit
    return FlatTask(
        exp=exp,
        core=HallwayBatch,
        grid=make_grid(exp.learner),
        gamma_genes=("gamma_sharon", "gamma_diana"),
        output_limits=(-limit, limit),
        learning_step=learning_step(exp),
    )


def train(
    exp: HallwayExperiment,
    genes: Sequence[dict[str, float]],
    seeds: Sequence[np.random.SeedSequence],
    progress: Callable[[int], None] | None = None,
) -> TrainedBatch:
    """Train ``len(genes)`` runs in one batch, each for ``exp.train.episodes`` episodes.

    ``progress`` is called with the number of episodes finished since its last call.
    """
    return train_flat(task(exp), genes, seeds, progress)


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
