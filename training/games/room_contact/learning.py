"""Hierarchical FACL on the contact room (issue 18): the room's learner, one stop/go HLP shared
by the five wheeled robots, over the game's go path.

- **HLP**: as the room's (:mod:`training.games.room.learning`): one FACL per run shared by the
  run's five robots; every ``decision_period`` (1 s here) each robot still in the room reads
  its 5 signed distances (4 others nearest first, then the door), 6 MFs each, 7776 rules; a
  positive output stops it, zero or negative lets it go. The room's grid, choice rule, learner
  settings and genes (gamma, w, sigma) are used as they are; only the input ranges are set to
  this game's smaller scale in the configs.
- **LLP "go"**: the game's go path, :func:`altruism_mj.games.room_contact.core.door_line_heading`
  driven by the wheeled robot's heading loop (torque-limited wheels). It is not a learned FACL:
  the test set is certified on exactly this path, so an untrained HLP (everyone going) fails
  every test game, and the learner's selfish counterfactual is the game's scripted ``all_go``
  (``GameSpec.selfish``: the same go path, always going), so this module declares no
  ``selfish_policy`` of its own. The ``[learner.llp]`` settings the room's learner carries are
  not used here.
- **Rewards** per step (``rewards_every_step``): time and damage costs every step, the exit
  rewards at the end (:class:`~altruism_mj.games.room_contact.RoomContactBatch`).

The loop is :func:`training.learners.hierarchical_trainer.train_hierarchical`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from altruism_mj.contract import Policy
from altruism_mj.games.room_contact import (
    AGENTS,
    N_ROBOTS,
    RoomContactBatch,
    RoomContactConfig,
    steer,
)
from altruism_mj.games.room_contact.testset import ROOM_CONTACT_VERSION, room_contact_tests
from training.games.room.learning import (
    GENES,
    RoomHyper,
    RoomLearner,
    RoomRollout,
    make_grid,
    shared_greedy_policy,
    shared_hlp_task,
)
from training.learners import hierarchical_trainer
from training.learners.fuzzy import FuzzyGrid
from training.learners.hierarchical import LowLevelPolicies
from training.learners.hierarchical_trainer import HierarchicalExperiment, HierarchicalTask

__all__ = [
    "AGENTS", "EXPERIMENT", "GENES", "RoomContactExperiment", "RoomContactRollout", "certified",
    "evaluate", "greedy_policy", "learning_step", "replay", "task", "train",
]  # fmt: skip


@dataclass(frozen=True)
class RoomContactExperiment(
    HierarchicalExperiment[RoomContactConfig, RoomLearner, RoomHyper],
    test_version=ROOM_CONTACT_VERSION,
):
    """Everything one contact-room experiment needs; read from configs/room_contact/*.toml."""


#: The go path is the game's own (see the module docstring); the shared trainer hands its
#: ``llps`` to the game's ``heading`` only, which here ignores it. One placeholder LLP.
NO_LEARNED_LLP = LowLevelPolicies(
    grid=FuzzyGrid([(0.0, 1.0), (0.0, 1.0)], 2),
    actor=np.zeros((1, 4)),
    centre=np.zeros(1),
    names=("go (the game's go path)",),
)


def task(exp: RoomContactExperiment) -> HierarchicalTask:
    """The room's HLP layout (:func:`training.games.room.learning.shared_hlp_task`) on the
    contact room: one HLP per run shared by the five robots, the robots still in the room
    decide, time and damage costs are paid every step; going follows the game's go path."""
    go_path = steer(exp.game)
    return shared_hlp_task(
        exp,
        RoomContactBatch,  # type: ignore[arg-type]  # a room-like core (in_room, stop/go)
        make_grid(exp),  # type: ignore[arg-type]  # the room's grid over the same learner
        NO_LEARNED_LLP,
        heading=lambda llps, env, go: go_path(env.agent_xy()),
    )


#: train(exp, genes, seeds, progress=None); actor and critic come back (runs, n_rules)
train = hierarchical_trainer.Trainer(task)


@dataclass
class RoomContactRollout(RoomRollout):
    """Greedy test games of every run: the room's rollout (``passed``: all five out, damage
    under the threshold; ``crash_step`` always -1, nobody crashes, so the room's figures read
    it) plus the team outcomes and the impulse trace."""

    evacuation_time: np.ndarray  # (runs, n_tests) s: the last exit, or the time limit
    damage: np.ndarray  # (runs, n_tests) N s received by all robots together
    robots_out: np.ndarray  # (runs, n_tests)
    impulse: np.ndarray  # (runs, n_tests, T, 5) N s received in the step before the frame


def greedy_policy(
    exp: RoomContactExperiment, actor: np.ndarray, trace: list | None = None
) -> Policy:
    """The noise-free hierarchical ``policy(env)`` of ``actor`` (n_envs, n_rules), one run's
    weights per environment; robots in the room re-decide every ``decision_period``."""
    return shared_greedy_policy(task(exp), actor, steer(exp.game), trace)


def evaluate(
    exp: RoomContactExperiment,
    actor: np.ndarray,
    record: bool = False,
    tests: np.ndarray | None = None,
) -> RoomContactRollout:
    """Play every test game greedily for every run in ``actor`` (runs, n_rules)."""
    starts = room_contact_tests(exp.test_version) if tests is None else np.asarray(tests, float)
    actor = np.asarray(actor, dtype=np.float64).reshape(-1, make_grid(exp).n_rules)  # type: ignore[arg-type]
    runs, n_tests = actor.shape[0], len(starts)
    played, output = hierarchical_trainer.play_greedy(
        exp, RoomContactBatch, greedy_policy, actor, starts, record
    )
    n_steps, n = len(played.time), runs * n_tests
    go = played.trace.get("go", np.empty((n, 0, N_ROBOTS)))
    output = np.where(np.isnan(go), np.nan, output)
    shape = (runs, n_tests)

    def per_robot(name: str, *tail: int) -> np.ndarray:
        empty = np.empty((n, 0, N_ROBOTS, *tail))
        return played.trace.get(name, empty).reshape(*shape, n_steps, N_ROBOTS, *tail)

    outcome = played.outcome
    return RoomContactRollout(
        passed=played.success.reshape(shape),
        evacuation_time=outcome["evacuation_time"].reshape(shape),
        damage=outcome["damage"].reshape(shape),
        robots_out=outcome["robots_out"].reshape(shape),
        exit_rank=outcome["exit_rank"].reshape(*shape, N_ROBOTS),
        crash_step=np.full((*shape, N_ROBOTS), -1, dtype=np.int64),
        reward=played.returns.reshape(*shape, N_ROBOTS),
        steps=played.steps.reshape(shape),
        time=played.time,
        position=per_robot("position", 2),
        yaw=per_robot("yaw"),
        go=go.reshape(*shape, n_steps, N_ROBOTS),
        impulse=per_robot("impulse"),
        hlp_output=output.reshape(*shape, -1, N_ROBOTS),
        actor_mean=actor.mean(axis=-1, keepdims=True),
    )


def replay(exp: RoomContactExperiment, rollout: RoomContactRollout, test: int, run: int = 0):
    """The model and per-step qpos of one recorded test game, for rendering (robots that
    exited are shown at their parking spots north of the door)."""
    return hierarchical_trainer.replay(RoomContactBatch(1, exp.game), rollout, test, run)


def certified(exp: RoomContactExperiment) -> bool:
    """Whether the test set was certified for this experiment: the shipped set holds for the
    default game (its go path is the learner's); another door, speed or friction is not."""
    return exp.game == RoomContactConfig() and exp.test_version == ROOM_CONTACT_VERSION


#: the experiment type of this game (``GameLearning.from_module`` reads it)
EXPERIMENT = RoomContactExperiment


def learning_step(exp: RoomContactExperiment) -> float:
    """Seconds between two learning steps of the HLP: one decision period."""
    return exp.game.decision_period
