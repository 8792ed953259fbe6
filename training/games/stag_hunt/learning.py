"""Hierarchical FACL on the Markov Stag Hunt (SPEC 2.2).

Two frozen low-level policies, "to stag" and "to berries" (input x, y; output a heading), are
trained once per game layout and cached (:mod:`training.learners.hierarchical`). Each agent has
its own high-level policy: every ``decision_period`` an uncommitted agent reads the x and y of
all three agents (6 inputs, 4 MFs each, 4096 rules) and its output picks an LLP by sign: positive is
the berries, zero or negative the stag. The HLP's reward is the game's terminal reward, paid to the
decision that was open when the episode ended; its discount applies per decision.

The training loop is :func:`training.learners.hierarchical_trainer.train_hierarchical`; this
module says what is the stag hunt's (:class:`StagHuntTask`). A run has three HLPs, one per agent,
so learners are laid out run-major, learner = 3 * run + agent.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from altruism_mj.config import setting
from altruism_mj.contract import Policy
from altruism_mj.games.stag_hunt import (
    BERRIES,
    GOALS,
    NONE,
    STAG,
    StagHuntBatch,
    StagHuntConfig,
    Steer,
    best_response,
    heading_to,
)
from altruism_mj.games.stag_hunt.testset import STAG_HUNT_VERSION, stag_hunt_tests
from training.learners import hierarchical, hierarchical_trainer
from training.learners.fuzzy import FuzzyGrid
from training.learners.hierarchical import LLPTask, LowLevelPolicies, game_llps
from training.learners.hierarchical_trainer import (
    HierarchicalExperiment,
    HierarchicalTask,
    HLPLearner,
)

GENES = ("gamma_nora", "gamma_jean", "gamma_ivan", "w", "sigma")
STAG_LLP, BERRIES_LLP = 0, 1  # rows of the LLP table, in the order of GOALS
#: the game config fields that change the LLPs (with the robot): physics, speed, field
LLP_FIELDS = (
    "timestep",
    "control_period",
    "max_episode_seconds",
    "field_size",
    "speed",
    "capture_radius",
    "start_clearance",
)


@dataclass(frozen=True)
class StagHuntHyper:
    """The tuned hyperparameters (GA genes); they apply to the HLPs only."""

    gamma_nora: float = setting(0.9, "nora's discount per decision", lo=0.0, hi=1.0)
    gamma_jean: float = setting(0.9, "jean's discount per decision", lo=0.0, hi=1.0)
    gamma_ivan: float = setting(0.9, "ivan's discount per decision", lo=0.0, hi=1.0)
    w: float = setting(0.2, "self-interest weight in the terminal rewards", lo=0.0, hi=1.0)
    sigma: float = setting(0.5, "HLP exploration noise std", lo=0.0)


@dataclass(frozen=True)
class StagHuntLearner(HLPLearner):
    """Each agent's high-level FACL, and the low-level policies it chooses between (the
    defaults of :class:`HLPLearner` are the stag hunt's)."""


@dataclass(frozen=True)
class StagHuntExperiment(
    HierarchicalExperiment[StagHuntConfig, StagHuntLearner, StagHuntHyper],
    test_version=STAG_HUNT_VERSION,
):
    """Everything one stag hunt experiment needs; read from configs/stag_hunt/*.toml."""


# low-level policies ---------------------------------------------------------------------------
def llp_context(game: StagHuntConfig) -> dict:
    """What about the game changes the LLPs: physics, robot (file content), speed, field."""
    return hierarchical.llp_context(game, LLP_FIELDS)


def field_ranges(game: StagHuntConfig, n: int) -> list[tuple[float, float]]:
    return [(0.0, game.field_size)] * n


def low_level_policies(exp: StagHuntExperiment) -> LowLevelPolicies:
    """The "to stag" and "to berries" LLPs for this game: memoised, cached on disk, or trained."""
    game = exp.game

    def llp_task() -> LLPTask:
        return LLPTask(
            names=GOALS,
            goals=game.goals(),
            radius=game.capture_radius,
            ranges=field_ranges(game, 2),
            make_mover=lambda n: StagHuntBatch(n, game, nthread=exp.train.threads),
            sample_starts=StagHuntBatch(1, game).sample_starts,
            context=llp_context(game),
        )

    return game_llps(game, exp.learner.llp, llp_task)


# training -------------------------------------------------------------------------------------
def make_grid(exp: StagHuntExperiment) -> FuzzyGrid:
    return FuzzyGrid(field_ranges(exp.game, 6), exp.learner.mfs)


def choose_llp(output: np.ndarray) -> np.ndarray:
    """SPEC 2.2: a positive HLP output picks the berries, otherwise the stag."""
    return np.where(output > 0.0, BERRIES_LLP, STAG_LLP)


def hlp_inputs(xy: np.ndarray) -> np.ndarray:
    """(n_envs * 3, 6): every agent's HLP reads the x and y of all three, ``xy`` (n_envs, 3, 2)."""
    return xy.reshape(-1, 6).repeat(3, axis=0)  # the method: np.repeat wraps it


def task(exp: StagHuntExperiment) -> HierarchicalTask:
    """The stag hunt's part of the hierarchical trainer: one HLP per agent, the uncommitted
    agents decide, and the terminal reward is the only one (collected when a game ends)."""
    return HierarchicalTask(
        exp,
        StagHuntBatch,
        make_grid(exp),
        low_level_policies(exp),
        slot_learner=np.arange(3),
        gamma_genes=GENES[:3],
        rewards_every_step=False,
        free=lambda env: env.committed == NONE,
        observe=lambda env: hlp_inputs(env.positions_now()),
        choose=lambda output: choose_llp(output).reshape(-1, 3),
        heading=lambda llps, env, choice: llps.heading(choice, env.positions_now()),
        step=lambda env, heading, choice, ids: env.step(heading, ids),
        advance=lambda env, heading, choice, ids: env.advance(heading, ids),
        fused=fused_step,
    )


def fused_step(
    env: StagHuntBatch,
    hlp: hierarchical.HighLevelPolicy,
    llps: LowLevelPolicies,
    loop: hierarchical_trainer.ControlLoop,
) -> hierarchical_trainer.FusedControl | None:
    """The whole control step in two kernels (:mod:`training.games.stag_hunt.control`,
    imported here: it compiles or loads its kernels)."""
    from training.games.stag_hunt.control import StagHuntControl

    return StagHuntControl.of(env, hlp, llps, loop)


#: train(exp, genes, seeds, progress=None); actor and critic come back (runs, 3, n_rules)
train = hierarchical_trainer.Trainer(task)


# testing --------------------------------------------------------------------------------------
@dataclass
class StagHuntRollout:
    """Greedy test games of every run: outcomes and, when recorded, per-step traces."""

    passed: np.ndarray  # (runs, n_tests) bool
    committed: np.ndarray  # (runs, n_tests, 3) NONE / STAG / BERRIES
    reward: np.ndarray  # (runs, n_tests, 3) terminal rewards at w = exp.hyper.w
    steps: np.ndarray  # (runs, n_tests) control steps played
    arrival_step: np.ndarray  # (runs, n_tests, 3), -1 if never committed
    time: np.ndarray  # (T,) s
    position: np.ndarray  # (runs, n_tests, T, 3, 2), NaN after the episode ended
    yaw: np.ndarray  # (runs, n_tests, T, 3)
    hlp_output: np.ndarray  # (runs, n_tests, T, 3), NaN once the agent committed
    actor_mean: np.ndarray  # (runs, 3) mean HLP actor weight of each agent


def greedy_policy(exp: StagHuntExperiment, actor: np.ndarray, trace: list | None = None) -> Policy:
    """The noise-free hierarchical ``policy(env)`` of ``actor`` (n_envs, 3, n_rules), one
    run's weights per environment.

    Each call is one control step; an agent re-decides every ``decision_period``. When
    ``trace`` is a list, the HLP outputs (n_envs, 3) in force at each call are appended to it.
    """
    spec = task(exp)
    hlp, llps = hierarchical_trainer.GreedyHLP(spec, actor, trace), spec.llps
    decision_steps = exp.game.decision_steps

    def policy(env: StagHuntBatch) -> np.ndarray:
        xy = env.agent_xy()
        out = hlp(hlp_inputs(xy), np.repeat(env.steps % decision_steps == 0, 3))
        return llps.heading(choose_llp(out), xy)

    return policy


def llp_steer(exp: StagHuntExperiment) -> Steer:
    """``steer(xy, targets)``: the learned LLPs' headings to goal codes (STAG / BERRIES)."""
    llps = low_level_policies(exp)
    table = np.zeros(max(STAG, BERRIES) + 1, dtype=np.int64)  # goal code -> LLP row
    table[STAG], table[BERRIES] = STAG_LLP, BERRIES_LLP

    def steer(xy: np.ndarray, targets: np.ndarray) -> np.ndarray:
        return llps.heading(table[targets], xy)

    return steer


def selfish_policy(exp: StagHuntExperiment, n_envs: int) -> Policy:
    """The selfish counterpart of :func:`greedy_policy`: the game's best response (the goal
    with the higher own payoff at each decision), steered by the learned LLPs, so that only
    the high-level choice differs from the learner's."""
    return best_response(steer=llp_steer(exp))(exp.game)


def evaluate(
    exp: StagHuntExperiment,
    actor: np.ndarray,
    record: bool = False,
    tests: np.ndarray | None = None,
) -> StagHuntRollout:
    """Play every test game greedily for every run in ``actor`` (runs, 3, n_rules)."""
    starts = (
        stag_hunt_tests(exp.test_version) if tests is None else np.asarray(tests, dtype=np.float64)
    )
    runs, n_tests = actor.shape[0], len(starts)
    played, output = hierarchical_trainer.play_greedy(
        exp, StagHuntBatch, greedy_policy, actor, starts, record
    )
    n_steps = len(played.time)
    n = runs * n_tests
    arrival_step, committed = played.outcome["arrival_step"], played.outcome["committed"]
    if record:
        clock = np.arange(n_steps)[None, :, None]
        arrival = np.where(arrival_step < 0, np.iinfo(np.int64).max, arrival_step)
        over = (clock >= arrival[:, None, :]) | (clock >= played.steps[:, None, None])
        output = np.where(over, np.nan, output)
    position = played.trace.get("position", np.empty((n, 0, 3, 2)))
    yaw = played.trace.get("yaw", np.empty((n, 0, 3)))
    return StagHuntRollout(
        passed=played.success.reshape(runs, n_tests),
        committed=committed.reshape(runs, n_tests, 3),
        reward=played.returns.reshape(runs, n_tests, 3),
        steps=played.steps.reshape(runs, n_tests),
        arrival_step=arrival_step.reshape(runs, n_tests, 3),
        time=played.time,
        position=position.reshape(runs, n_tests, n_steps, 3, 2),
        yaw=yaw.reshape(runs, n_tests, n_steps, 3),
        hlp_output=output.reshape(runs, n_tests, -1, 3),
        actor_mean=np.asarray(actor).mean(axis=-1),
    )


def replay(exp: StagHuntExperiment, rollout: StagHuntRollout, test: int, run: int = 0):
    """The model and per-step qpos of one recorded test game, for rendering."""
    return hierarchical_trainer.replay(StagHuntBatch(1, exp.game), rollout, test, run)


#: the experiment type of this game (``GameLearning.from_module`` reads it)
EXPERIMENT = StagHuntExperiment


def learning_step(exp: StagHuntExperiment) -> float:
    """Seconds between two learning steps of an HLP: one decision period."""
    return exp.game.decision_period


# video ----------------------------------------------------------------------------------------
def steered_goal(exp: StagHuntExperiment, played: Any) -> np.ndarray:
    """(T, A) the goal each hunter is steered to (1 stag, 2 berries; 0 none): the goal whose
    steering, the learned LLP's or the straight line's, gives exactly the heading the policy
    chose. The policies keep their choice to themselves; their actions show it. ``played`` is
    an :class:`altruism_mj.captions.Played` (traces ``position``, ``heading``)."""
    xy, heading = played.trace["position"], played.trace["heading"]
    known = np.isfinite(heading)
    xy = np.nan_to_num(xy)
    steer, goals = llp_steer(exp), exp.game.goals()
    aim = np.nan_to_num(heading)
    miss = {}
    for code in (STAG, BERRIES):
        targets = np.full(heading.shape, code, dtype=np.int64)
        candidates = (steer(xy, targets), heading_to(goals, xy, targets))
        miss[code] = np.min([np.abs(np.angle(np.exp(1j * (c - aim)))) for c in candidates], axis=0)
    goal = np.where(miss[STAG] <= miss[BERRIES], STAG, BERRIES)
    return np.where(known, goal, 0)


#: the traces the video captions read that only the learned steering can tell
VIDEO_TRACES = {"goal": steered_goal}
