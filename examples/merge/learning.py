"""Flat FACL on the merge: each agent has its own actor and critic over four inputs.

Built on the project's public learning parts only: the shared flat trainer
(:func:`training.learners.flat_trainer.train_flat`, given the merge's :class:`FlatTask`), the
shared learner settings :class:`training.learners.settings.FACLSettings`,
:class:`training.learners.fuzzy.FuzzyGrid`, :class:`training.learners.trained.TrainedBatch` and
``fitness``, and the experiment sections of :mod:`training.config`.

A batch holds R independent runs (GA members or repeat seeds), laid out run-major: learner =
2 * run + agent. Each run draws its exploration noise and its training starts from its own
stream, so a run's result depends only on its genes and seed, never on its batch mates.

An agent that has crossed the finish line has left the game: that crossing is a terminal
transition for its learner (V(s') = 0), and it learns nothing more until the next episode
(the task's ``finished``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from altruism_mj.config import setting
from examples.merge.core import AGENTS, FORCE_LIMIT, MergeBatch, MergeConfig
from examples.merge.testset import MERGE_VERSION, merge_tests
from training.config import GAConfig, RepeatConfig, TrainConfig
from training.learners.flat_trainer import FlatGame, FlatRollout, FlatTask
from training.learners.fuzzy import FuzzyGrid
from training.learners.settings import FACLSettings
from training.learners.trained import fitness

GENES = ("gamma_ada", "gamma_bo", "w", "sigma")
N_INPUTS = 4


@dataclass(frozen=True)
class MergeLearner(FACLSettings):
    """Fuzzy inputs and output limit of each agent's FACL (the learning rates, ``gamma_step``
    and ``clip_exploration`` come with :class:`~training.learners.settings.FACLSettings`)."""

    mfs: int = setting(5, "membership functions per input (5^4 = 625 rules)", lo=2)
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


def learning_step(exp: MergeExperiment) -> float:
    """Seconds between two learning steps: each FACL updates every control period."""
    return exp.game.control_period


def finished(env: MergeBatch) -> np.ndarray:
    """(n_envs, 2) the agents that have crossed the finish line: they have left the game."""
    return env.finished


def task(exp: MergeExperiment) -> FlatTask[MergeBatch]:
    """The merge's part of the flat trainer: the core's observations are the grid's inputs,
    forces within +-force_limit, and an agent's crossing ends its own learner's episode."""
    limit = exp.learner.force_limit
    return FlatTask(
        exp=exp,
        core=MergeBatch,
        grid=make_grid(exp.learner),
        gamma_genes=("gamma_ada", "gamma_bo"),
        output_limits=(-limit, limit),
        learning_step=learning_step(exp),
        finished=finished,
    )


#: greedy test games of every run (``passed``: both finished, no collision;
#: ``outcome["collided"]``: the two collided)
MergeRollout = FlatRollout


_FLAT = FlatGame(task, merge_tests)
train = _FLAT.train
greedy_policy = _FLAT.greedy_policy
evaluate = _FLAT.evaluate
replay = _FLAT.replay


__all__ = [
    "AGENTS",
    "EXPERIMENT",
    "GENES",
    "MergeExperiment",
    "MergeLearner",
    "MergeRollout",
    "evaluate",
    "fitness",
    "greedy_policy",
    "learning_step",
    "replay",
    "task",
    "train",
]

#: the experiment type of this game (``GameLearning.from_module`` reads it)
EXPERIMENT = MergeExperiment
