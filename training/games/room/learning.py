"""Hierarchical FACL on Leaving a Room (SPEC 2.3): one high-level stop/go policy shared by all
five robots, over two low-level policies, "go" (a learned heading to the door) and "stop".

- **LLP "go"**: input (x, y), output a heading; trained once per game physics with
  :func:`training.learners.hierarchical.train_llp` (6 MFs per input, gamma 0.9, sigma 0.5,
  alpha 0.1, beta 0.05, 2000 episodes; SPEC) on one robot alone in the room (the other four
  parked), to
  reach the door's exit point (5, 10.35) within ``door_width / 2 - radius`` (so it passes the
  gap), and cached on disk like the stag hunt's LLPs. **LLP "stop"**: a zero velocity command;
  the robot holds its place. Nothing to learn.
- **HLP**: one FACL per run, shared by the run's five robots in every one of its games. Every
  ``decision_period`` each robot still in the room reads its 5 signed distances
  (:func:`altruism_mj.games.room.signed_distances`: the 4 others nearest first, then the door),
  6 MFs each, 6^5 = 7776 rules; a positive output means stop, zero or negative go (SPEC). The
  reward of a decision is the sum of the robot's rewards until its next decision, or until the
  episode ends when it has left the game (the terminal reward is paid then); the discount
  applies per decision.
- **Update order of the shared HLP.** All slots (environment x robot) that close a decision in
  the same control step compute their TD errors and updates from the weights as they were
  before that step; the updates are then summed into the one actor and critic with
  ``np.add.at`` (:class:`training.learners.hierarchical.SlotFACL`), so duplicate rule indices across
  robots add up instead of overwriting each other, and the result does not depend on the
  robots' order. It is the batch (synchronous) reading of "each robot applies its own updates
  to the same actor and critic"; a sequential reading (robot 0's update first, then robot 1's
  computed from the changed weights, ...) differs only by products of learning rates.

The training loop is :func:`training.learners.hierarchical_trainer.train_hierarchical`; this
module says what is the room's (:func:`task`): one HLP per run, used by all five robots of every
one of the run's games.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from altruism_mj.config import setting
from altruism_mj.contract import PlanarAction, Policy
from altruism_mj.games.room import (
    CRASH_PARK,
    EXIT_Y,
    N_ROBOTS,
    RoomBatch,
    RoomConfig,
    RoomStep,
    go_along,
)
from altruism_mj.games.room.testset import ROOM_VERSION, room_tests
from training.learners import hierarchical, hierarchical_trainer
from training.learners.fuzzy import FuzzyGrid
from training.learners.hierarchical import (
    LLPConfig,
    LLPTask,
    LowLevelPolicies,
    game_llps,
    llp_success,
)
from training.learners.hierarchical_trainer import (
    HierarchicalExperiment,
    HierarchicalTask,
    HLPLearner,
)

GENES = ("gamma", "w", "sigma")
GO_LLP = 0  # the only learned LLP; "stop" is a zero command
#: the game config fields that change the "go" LLP (with the robot and the start distribution)
LLP_FIELDS = ("timestep", "control_period", "max_episode_seconds", "door_width", "speed")


@dataclass(frozen=True)
class RoomHyper:
    """The tuned hyperparameters (GA genes); they apply to the HLP only."""

    gamma: float = setting(0.9, "HLP discount per decision", lo=0.0, hi=1.0)
    w: float = setting(0.5, "self-interest weight in the terminal rewards", lo=0.0, hi=1.0)
    sigma: float = setting(0.5, "HLP exploration noise std", lo=0.0)


def room_llp_defaults() -> LLPConfig:
    """SPEC 2.3's "go" LLP: 6 MFs per input, sigma 0.5, 2000 epochs (the rest as SPEC 1)."""
    return LLPConfig(mfs=6, sigma=0.5, episodes=2000, games=32)


@dataclass(frozen=True)
class RoomLearner(HLPLearner):
    """The shared high-level FACL and the "go" low-level policy it switches on and off."""

    mfs: int = setting(6, "HLP membership functions per input (SPEC: 6^5 = 7776 rules)", lo=2)
    alpha: float = setting(0.3, "HLP critic learning rate (SPEC: 0.3)", lo=0.0)
    beta: float = setting(0.15, "HLP actor learning rate (SPEC: 0.15)", lo=0.0)
    llp: LLPConfig = field(default_factory=room_llp_defaults)
    distance_range: float = setting(
        5.0, "the 4 robot distances are read on [-this, +this], m (assumed)", lo=0.0, lo_open=True
    )
    door_range: float = setting(
        11.5, "the door distance is read on [0, this], m (assumed)", lo=0.0, lo_open=True
    )
    hlp_update: str = setting(
        "synchronous",
        "how the robots' TD steps of one decision round update the shared HLP: all from the"
        " weights before the round, summed (synchronous), or robot by robot (sequential)",
        choices=("synchronous", "sequential"),
    )


@dataclass(frozen=True)
class RoomExperiment(
    HierarchicalExperiment[RoomConfig, RoomLearner, RoomHyper], test_version=ROOM_VERSION
):
    """Everything one room experiment needs; read from configs/room/*.toml."""


# low-level policies ---------------------------------------------------------------------------
class SoloMover:
    """The LLP trainer's mover: robot r0 alone in each room, the other four parked outside.

    A thin adapter over :meth:`RoomBatch.drive` (pure locomotion: walls collide, no rules);
    ``core`` is any room-like batch with the room's ``reset``, ``agent_xy`` and ``drive`` (the
    contact room trains its go LLP with its own).
    """

    def __init__(
        self, n_envs: int, game: Any, nthread: int = 0, core: Callable[..., Any] = RoomBatch
    ):
        self.env = core(n_envs, game, nthread=nthread)
        self.n_envs = n_envs

    def reset(self, ids: np.ndarray, starts: np.ndarray) -> None:
        full = np.broadcast_to(CRASH_PARK, (len(ids), N_ROBOTS, 2)).copy()
        full[:, 0] = np.asarray(starts).reshape(len(ids), 2)
        self.env.reset(ids, full)

    def agent_xy(self) -> np.ndarray:
        return self.env.agent_xy()[:, :1]

    def move(self, heading: np.ndarray, moving: np.ndarray, ids: np.ndarray | None = None) -> None:
        n = self.n_envs
        full_heading = np.zeros((n, N_ROBOTS))
        full_heading[:, 0] = np.asarray(heading).reshape(n)
        go = np.zeros((n, N_ROBOTS), dtype=bool)
        go[:, 0] = np.asarray(moving).reshape(n)
        self.env.drive(full_heading, go, ids)


def llp_goal(game: RoomConfig) -> tuple[np.ndarray, float]:
    """The "go" LLP's goal (the exit point past the door) and its arrival radius."""
    return np.array([5.0, EXIT_Y]), game.door_width / 2.0 - 0.15


def llp_context(game: RoomConfig) -> dict:
    """What about the game changes the LLPs: physics, robot (file content), speed, door."""
    start = [game.start_door_distance, game.start_margin]
    return hierarchical.llp_context(game, LLP_FIELDS, start=start, game="room")


def solo_starts(
    game: Any, core: Callable[..., Any] = RoomBatch
) -> Callable[[np.random.Generator, int], np.ndarray]:
    """Training starts of the LLP: robot r0's starts from the game's start distribution (of
    ``core``'s sampler, the room's by default)."""
    sampler = core(1, game)

    def sample(rng: np.random.Generator, n: int) -> np.ndarray:
        return sampler.sample_starts(rng, n)[:, :1]

    return sample


def low_level_policies(exp: RoomExperiment) -> LowLevelPolicies:
    """The "go" LLP for this game: memoised, cached on disk, or trained."""
    game = exp.game
    goal, radius = llp_goal(game)

    def llp_task() -> LLPTask:
        return LLPTask(
            names=("go",),
            goals=goal[None],
            radius=radius,
            ranges=[(0.0, 10.0), (0.0, 10.0)],
            make_mover=lambda n: SoloMover(n, game, nthread=exp.train.threads),
            sample_starts=solo_starts(game),
            context=llp_context(game),
        )

    return game_llps(game, exp.learner.llp, llp_task)


def go_success(exp: RoomExperiment, starts: np.ndarray) -> np.ndarray:
    """(n,) whether the greedy "go" LLP takes a lone robot from ``starts`` (n, 2) out."""
    llps = low_level_policies(exp)
    goal, radius = llp_goal(exp.game)
    mover = SoloMover(len(starts), exp.game)
    reached = llp_success(
        llps, GO_LLP, mover, np.asarray(starts)[:, None], goal, radius, exp.game.max_steps
    )
    return reached[:, 0]


# training -------------------------------------------------------------------------------------
def make_grid(exp: RoomExperiment) -> FuzzyGrid:
    r = exp.learner.distance_range
    return FuzzyGrid([(-r, r)] * 4 + [(0.0, exp.learner.door_range)], exp.learner.mfs)


def choose_go(output: np.ndarray) -> np.ndarray:
    """SPEC 2.3: a positive HLP output stops the robot, zero or negative lets it go."""
    return output <= 0.0


def _step(env: RoomBatch, heading: np.ndarray, go: np.ndarray, ids: np.ndarray) -> RoomStep:
    return env.step(PlanarAction(heading, go), None if len(ids) == env.n_envs else ids)


def _advance(env: RoomBatch, heading: np.ndarray, go: np.ndarray, ids: np.ndarray) -> int:
    return env.advance(PlanarAction(heading, go), None if len(ids) == env.n_envs else ids)


@functools.cache
def _go_rows(shape: tuple[int, ...]) -> np.ndarray:
    """The LLP row of every robot, (n_envs, 5) of GO_LLP, made once a shape and shared (kept
    writeable, so that the heading kernel needs no second signature for a read-only one)."""
    return np.full(shape, GO_LLP, dtype=np.int64)


def _heading(llps: LowLevelPolicies, env: RoomBatch, go: np.ndarray) -> np.ndarray:
    """Every robot's heading from the one LLP at the positions before the step."""
    return llps.heading(_go_rows(go.shape), env.positions_now())


def task(exp: RoomExperiment) -> HierarchicalTask:
    """The room's part of the hierarchical trainer: one HLP per run shared by the five robots,
    the robots still in the room decide, and rewards (decision costs) are paid every step."""
    return shared_hlp_task(
        exp,
        RoomBatch,
        make_grid(exp),
        low_level_policies(exp),
        heading=_heading,
        advance=_advance,
        fused=fused_step,
    )


def fused_step(
    env: RoomBatch,
    hlp: hierarchical.HighLevelPolicy,
    llps: LowLevelPolicies,
    loop: hierarchical_trainer.ControlLoop,
) -> hierarchical_trainer.FusedControl | None:
    """The whole control step in a few kernels (:mod:`training.games.room.control`,
    imported here: it compiles or loads its kernels)."""
    from training.games.room.control import RoomControl

    return RoomControl.of(env, hlp, llps, loop)


def shared_hlp_task(
    exp: HierarchicalExperiment,
    core: Callable[..., RoomBatch],
    grid: FuzzyGrid,
    llps: LowLevelPolicies,
    heading: Callable[[LowLevelPolicies, RoomBatch, np.ndarray], np.ndarray],
    step: Callable[..., RoomStep] = _step,
    advance: Callable[..., int] | None = None,
    fused: hierarchical_trainer.FusedFactory | None = None,
) -> HierarchicalTask:
    """The room's HLP layout on a room-like ``core`` (``in_room``, 5 signed distances, stop/go
    actions): one HLP per run shared by the five robots, the robots still in the room decide,
    rewards are paid every step; ``heading(llps, env, go)`` is the go path (the contact room
    uses this with its own core and go path); ``advance`` is the core's compiled step, if it
    has one, and ``fused`` the whole control step's (:attr:`HierarchicalTask.fused`)."""
    return HierarchicalTask(
        exp,
        core,
        grid,
        llps,
        slot_learner=np.zeros(N_ROBOTS, dtype=np.int64),
        gamma_genes=("gamma",),
        rewards_every_step=True,
        free=lambda env: env.in_room,
        observe=lambda env: env.observations().reshape(-1, 5),
        choose=lambda output: choose_go(output).reshape(-1, N_ROBOTS),
        heading=heading,
        step=step,
        advance=advance,
        fused=fused,
        sequential=exp.learner.hlp_update == "sequential",
    )


#: train(exp, genes, seeds, progress=None); actor and critic come back (runs, n_rules)
train = hierarchical_trainer.Trainer(task)


# testing --------------------------------------------------------------------------------------
@dataclass
class RoomRollout:
    """Greedy test games of every run: outcomes and, when recorded, per-step traces."""

    passed: np.ndarray  # (runs, n_tests) bool: all five out, no crash
    exit_rank: np.ndarray  # (runs, n_tests, 5), -1 if the robot did not exit
    crash_step: np.ndarray  # (runs, n_tests, 5) physics step of the crash, -1 if none
    reward: np.ndarray  # (runs, n_tests, 5) returns at w = exp.hyper.w
    steps: np.ndarray  # (runs, n_tests) control steps played
    time: np.ndarray  # (T,) s
    position: np.ndarray  # (runs, n_tests, T, 5, 2), NaN after the episode ended
    yaw: np.ndarray  # (runs, n_tests, T, 5)
    go: np.ndarray  # (runs, n_tests, T, 5) 1 go / 0 stop, NaN once the robot left
    hlp_output: np.ndarray  # (runs, n_tests, T, 5) HLP output in force, NaN once it left
    actor_mean: np.ndarray  # (runs, 1) mean HLP actor weight (one shared HLP per run)


def greedy_policy(exp: RoomExperiment, actor: np.ndarray, trace: list | None = None) -> Policy:
    """The noise-free hierarchical ``policy(env)`` of ``actor`` (n_envs, n_rules), one run's
    weights per environment.

    Robots in the room re-decide every ``decision_period``; when ``trace`` is a list, the HLP
    outputs (n_envs, 5) in force at each control step are appended to it.
    """
    spec = task(exp)
    llps = spec.llps
    which = np.full((actor.shape[0], N_ROBOTS), GO_LLP)
    return shared_greedy_policy(spec, actor, lambda xy: llps.heading(which, xy), trace)


def shared_greedy_policy(
    spec: HierarchicalTask,
    actor: np.ndarray,
    steer: Callable[[np.ndarray], np.ndarray],
    trace: list | None = None,
) -> Policy:
    """The noise-free stop/go ``policy(env)`` of the shared HLP ``actor`` on a room-like core
    (see :func:`shared_hlp_task`), going along ``steer(xy) -> heading``."""
    hlp = hierarchical_trainer.GreedyHLP(spec, actor, trace)
    decision_steps = spec.exp.game.decision_steps

    def policy(env: RoomBatch) -> PlanarAction:
        deciding = (env.steps % decision_steps == 0)[:, None] & env.in_room
        out = hlp(env.observations().reshape(-1, 5), deciding.ravel())
        return PlanarAction(steer(env.agent_xy()), choose_go(out))

    return policy


def go_steer(exp: RoomExperiment) -> Callable[[np.ndarray], np.ndarray]:
    """``steer(xy (n, 5, 2)) -> heading (n, 5)``: the learned go LLP, as training steers it."""
    llps = low_level_policies(exp)

    def steer(xy: np.ndarray) -> np.ndarray:
        return llps.heading(np.full(xy.shape[:-1], GO_LLP, dtype=np.int64), xy)

    return steer


def selfish_policy(exp: RoomExperiment, n_envs: int) -> Policy:
    """The selfish counterpart of :func:`greedy_policy`: always go, along the learned go LLP,
    so that only the high-level stop/go choice differs from the learner's."""
    return go_along(go_steer(exp))


def evaluate(
    exp: RoomExperiment, actor: np.ndarray, record: bool = False, tests: np.ndarray | None = None
) -> RoomRollout:
    """Play every test game greedily for every run in ``actor`` (runs, n_rules)."""
    starts = room_tests(exp.test_version) if tests is None else np.asarray(tests, np.float64)
    actor = np.asarray(actor, dtype=np.float64).reshape(-1, make_grid(exp).n_rules)
    runs, n_tests = actor.shape[0], len(starts)
    played, output = hierarchical_trainer.play_greedy(
        exp, RoomBatch, greedy_policy, actor, starts, record
    )
    n_steps, n = len(played.time), runs * n_tests
    go = played.trace.get("go", np.empty((n, 0, N_ROBOTS)))
    output = np.where(np.isnan(go), np.nan, output)  # NaN where it was not deciding
    position = played.trace.get("position", np.empty((n, 0, N_ROBOTS, 2)))
    yaw = played.trace.get("yaw", np.empty((n, 0, N_ROBOTS)))
    shape = (runs, n_tests)
    return RoomRollout(
        passed=played.success.reshape(shape),
        exit_rank=played.outcome["exit_rank"].reshape(*shape, N_ROBOTS),
        crash_step=played.outcome["crash_step"].reshape(*shape, N_ROBOTS),
        reward=played.returns.reshape(*shape, N_ROBOTS),
        steps=played.steps.reshape(shape),
        time=played.time,
        position=position.reshape(*shape, n_steps, N_ROBOTS, 2),
        yaw=yaw.reshape(*shape, n_steps, N_ROBOTS),
        go=go.reshape(*shape, n_steps, N_ROBOTS),
        hlp_output=output.reshape(*shape, -1, N_ROBOTS),
        actor_mean=actor.mean(axis=-1, keepdims=True),
    )


def replay(exp: RoomExperiment, rollout: RoomRollout, test: int, run: int = 0):
    """The model and per-step qpos of one recorded test game, for rendering.

    Robots that left the game are shown at their parking spots outside the room (that is where
    the physics put them).
    """
    return hierarchical_trainer.replay(RoomBatch(1, exp.game), rollout, test, run)


def with_episodes(exp: RoomExperiment, episodes: int) -> RoomExperiment:
    """A copy of ``exp`` that trains for ``episodes`` episodes (for tests and quick looks)."""
    return replace(exp, train=replace(exp.train, episodes=episodes))


#: the experiment type of this game (``GameLearning.from_module`` reads it)
EXPERIMENT = RoomExperiment


def learning_step(exp: RoomExperiment) -> float:
    """Seconds between two learning steps of an HLP: one decision period."""
    return exp.game.decision_period
