"""Flat FACL on the Continuous Hallway: each agent has its own actor and critic (SPEC 2.1).

Training is the shared flat trainer (:func:`training.learners.flat_trainer.train_flat`) on the
hallway's :func:`task`: a batch holds R independent runs (GA members or repeat seeds), learners
laid out run-major, learner = 2 * run + agent, each run drawing its exploration noise and
training starts from its own random stream, so a run's result depends only on its genes and its
seed, never on which other runs share the batch. This module adds the experiment, the greedy
policy, the test games and their replay.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from altruism_mj.config import setting
from altruism_mj.games.hallway import HallwayBatch, HallwayConfig
from altruism_mj.games.hallway.testset import HALLWAY_VERSION, hallway_tests
from training.config import GAConfig, RepeatConfig, TrainConfig
from training.learners.flat_trainer import FlatGame, FlatRollout, FlatTask
from training.learners.fuzzy import FuzzyGrid
from training.learners.settings import FACLSettings

if TYPE_CHECKING:
    from training.learners.facl import FACL
    from training.learners.flat_trainer import FlatLoop, FusedFlatControl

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
        fused=fused_step,
    )


def fused_step(env: HallwayBatch, facl: FACL, loop: FlatLoop) -> FusedFlatControl:
    """The whole control step in one kernel after the physics
    (:mod:`training.games.hallway.control`, imported here: it compiles or loads its kernels)."""
    from training.games.hallway.control import HallwayControl

    return HallwayControl.of(env, facl, loop)


#: greedy test games of every run (``passed``: finished together)
HallwayRollout = FlatRollout


_FLAT = FlatGame(task, hallway_tests)
train = _FLAT.train
greedy_policy = _FLAT.greedy_policy
evaluate = _FLAT.evaluate
replay = _FLAT.replay


#: the experiment type of this game (``GameLearning.from_module`` reads it)
EXPERIMENT = HallwayExperiment
