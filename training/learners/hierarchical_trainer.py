"""One trainer for the hierarchical games (SPEC 1): high-level FACLs over frozen LLPs.

The stag hunt and the room train the same way; what differs is said by a small per-game
:class:`HierarchicalTask`: the slot layout (how many HLPs a run has, and which one each agent
uses), how to build the batched core, the HLP observations, who may decide, how an HLP output
becomes a choice, the LLP headings of a choice, how a step is taken, and whether rewards are paid
every step or only when a game ends.

A batch holds R runs (GA members or repeat seeds), each playing ``learner.games_per_run`` games
side by side that all update the run's HLPs. Learners are laid out run-major, learner =
``learners_per_run * run + slot_learner[agent]``; environment e belongs to run
e // games_per_run, and slot ``agents * e + agent`` is one agent of one environment. Each run
draws its training starts and exploration noise from its own stream, so its result depends only
on its genes and seed, never on which other runs share the batch.
"""

from __future__ import annotations

import dataclasses
import time
import typing
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any, Generic, Protocol, TypeVar

import numpy as np
from mujoco import MjModel

from altruism_mj.compiled_step import StepOutcome
from altruism_mj.config import setting
from altruism_mj.contract import Policy
from altruism_mj.play import Episodes, play
from training.config import GAConfig, RepeatConfig, TrainConfig
from training.learners.discount import per_learning_step
from training.learners.fuzzy import FuzzyGrid
from training.learners.hierarchical import HighLevelPolicy, LLPConfig, LowLevelPolicies, SlotFACL
from training.learners.settings import FACLSettings
from training.learners.trained import TrainedBatch, genes_arrays

NOISE_BLOCK = 256  # control steps of noise drawn per run at a time


@dataclass(frozen=True)
class HLPLearner(FACLSettings):
    """The high-level FACL settings of every hierarchical game, and its LLPs' training.

    The defaults are the stag hunt's (SPEC 2.2); a game subclasses this to change them or to add
    the ranges of its own inputs. The learning rates, ``gamma_step`` and ``clip_exploration``
    are every FACL's (:class:`~training.learners.settings.FACLSettings`).
    """

    mfs: int = setting(4, "HLP membership functions per input (SPEC: 4, so 4^6 = 4096 rules)", lo=2)
    output_limit: float = setting(
        1.0, "HLP output limits +-this; the output's sign picks the choice", lo=0.0, lo_open=True
    )
    games_per_run: int = setting(
        8, "games each run plays side by side, all updating the run's HLPs", lo=1
    )
    llp: LLPConfig = field(default_factory=LLPConfig)


class HierarchicalGame(Protocol):
    """What the trainer reads of a game config."""

    @property
    def decision_steps(self) -> int: ...


Game = TypeVar("Game", bound=HierarchicalGame)
Learner = TypeVar("Learner", bound=HLPLearner)
Hyper = TypeVar("Hyper")


def _named_by_subclass() -> Any:
    raise TypeError("a HierarchicalExperiment subclass names its game, learner and hyper types")


@dataclass(frozen=True)
class HierarchicalExperiment(Generic[Game, Learner, Hyper]):
    """Everything one hierarchical experiment needs; read from configs/<game>/*.toml.

    A game declares ``class XExperiment(HierarchicalExperiment[XConfig, XLearner, XHyper],
    test_version=N)`` (under ``@dataclass(frozen=True)``); its ``game``, ``learner`` and ``hyper``
    sections then default to those types' defaults, the GA tunes every hyper field over [0, 1]
    unless the config names the genes, and the rest is the same for every game.
    """

    game: Game = field(default_factory=_named_by_subclass)
    learner: Learner = field(default_factory=_named_by_subclass)
    hyper: Hyper = field(default_factory=_named_by_subclass)
    train: TrainConfig = field(default_factory=TrainConfig)
    ga: GAConfig = field(default_factory=GAConfig)
    repeat: RepeatConfig = field(default_factory=RepeatConfig)
    test_version: int = setting(1, "version of the fixed test set", lo=1)

    def __init_subclass__(cls, *, test_version: int | None = None, **kwargs: Any) -> None:
        """Give the game's sections their types and defaults before ``@dataclass`` reads them."""
        super().__init_subclass__(**kwargs)
        generic = [
            b
            for b in cls.__dict__.get("__orig_bases__", ())
            if typing.get_origin(b) is HierarchicalExperiment
        ]
        if not generic:  # a subclass of a game's experiment keeps the game's sections
            return
        if test_version is None:
            raise TypeError(f"{cls.__name__}: name the test set's version (test_version=N)")
        game, learner, hyper = typing.get_args(generic[0])
        genes = {f.name: (0.0, 1.0) for f in dataclasses.fields(hyper)}
        sections = {"game": game, "learner": learner, "hyper": hyper}
        cls.__annotations__ = {**sections, "ga": GAConfig, "test_version": int}
        defaults = {name: field(default_factory=section) for name, section in sections.items()}
        defaults["ga"] = field(default_factory=lambda: GAConfig(genes=dict(genes)))
        defaults["test_version"] = setting(test_version, "version of the fixed test set", lo=1)
        for name, default in defaults.items():
            setattr(cls, name, default)


class GameStep(Protocol):
    """What the trainer reads of one batched control step's result."""

    reward: np.ndarray  # (n_envs, agents)
    terminated: np.ndarray  # (n_envs,)
    truncated: np.ndarray  # (n_envs,)
    success: np.ndarray  # (n_envs,) the episode ended in the game's good outcome


@dataclass(frozen=True)
class ControlLoop:
    """What of the trainer's loop a fused control step reads (:class:`FusedControl`): every
    array is the trainer's own, written in place as the training goes."""

    decision_steps: int  # control steps between two decisions of an agent
    live: np.ndarray  # (n_envs,) bool: the games still playing
    noise: np.ndarray  # (NOISE_BLOCK, n_envs * agents): row t is the t-th step's HLP noise
    starts: np.ndarray  # (runs, episodes, agents, 2) every run's training starts
    restart: tuple[np.ndarray, np.ndarray, np.ndarray]  # the games, runs, episodes to restart


class FusedControl(Protocol):
    """A hierarchical game's whole training control step in a few compiled calls: the HLPs'
    decisions and choices, the LLPs' headings, the physics, the rules, and at a game's end the
    HLPs' collected rewards and terminal TD steps (:attr:`HierarchicalTask.fused`). The numbers
    are those of the task's parts, bit for bit."""

    #: the last step's terminated, truncated and success (its reward already collected)
    outcome: StepOutcome

    def step(self, noise_row: int, ids: np.ndarray, n_live: int, /) -> int:
        """One control step of games ``ids`` (``n_live`` of them), noise row ``noise_row``
        of :attr:`ControlLoop.noise`; returns how many games ended. Raises the HLP's errors."""
        ...

    def restart(self, n_restart: int, /) -> None:
        """Reset the first ``n_restart`` games of :attr:`ControlLoop.restart` to their next
        starts, as the core's ``reset`` does."""
        ...


#: (env, hlp, llps, loop) -> a game's fused control step on that batch, or None
FusedFactory = Callable[[Any, HighLevelPolicy, LowLevelPolicies, ControlLoop], FusedControl | None]


def warm_fused(
    fused: FusedFactory,
    env: Any,
    grid: FuzzyGrid,
    slot_learner: np.ndarray,
    llp_grid: FuzzyGrid,
    n_llps: int,
) -> FusedControl:
    """One fused control step and one restart of ``env`` (a core of one game) with zero
    tables, the HLPs over ``grid`` (agent a uses learner ``slot_learner[a]``) and ``n_llps``
    LLPs over ``llp_grid``: the first calls of the fused step's kernels with the trainer's
    argument types, which compile them or load them from the cache (a game's control module's
    ``compile_all``; the bench times it). Returns the fused step, for kernels it calls only
    sometimes."""
    agents, learners = len(slot_learner), int(np.max(slot_learner)) + 1
    facl = SlotFACL(
        grid, learners, gamma=np.full(learners, 0.9), sigma=np.full(learners, 0.5),
        alpha=0.1, beta=0.05, output_limits=(-1.0, 1.0), kernels="numba",
    )  # fmt: skip
    hlp = HighLevelPolicy(facl, np.asarray(slot_learner, dtype=np.int64))
    names = tuple(f"llp {k}" for k in range(n_llps))
    llps = LowLevelPolicies(
        llp_grid, np.zeros((n_llps, llp_grid.n_rules)), np.zeros(n_llps), names, kernels="numba"
    )
    starts = env.sample_starts(np.random.default_rng(0), 2)[None]  # (1 run, 2 episodes, ...)
    env.reset(np.arange(1), starts[0, :1])
    restart = (np.zeros(1, np.int64), np.zeros(1, np.int64), np.ones(1, np.int64))
    loop = ControlLoop(1, np.ones(1, dtype=bool), np.zeros((1, agents)), starts, restart)
    control = fused(env, hlp, llps, loop)
    if control is None:
        raise ValueError(f"{type(env).__name__} offers no fused step to warm")
    control.step(0, np.arange(1), 1)
    control.restart(1)
    return control


@dataclass(frozen=True)
class HierarchicalTask:
    """What one hierarchical game says about its training; the loop is shared.

    ``env`` below is an instance of ``core``, the game's batched core; a *choice* is what the
    game makes of an HLP output (an LLP to follow, or go/stop). Every hierarchical game's genes
    are its HLPs' discounts (``gamma_genes``), ``w`` (the core's self-interest weight) and
    ``sigma`` (the HLPs' exploration noise).
    """

    exp: HierarchicalExperiment[Any, Any, Any]
    core: Callable[..., Any]  # core(n_envs, exp.game, nthread=...) -> env
    grid: FuzzyGrid  # the HLPs' inputs
    llps: LowLevelPolicies
    slot_learner: np.ndarray  # (agents,) which of its run's HLPs each agent uses
    gamma_genes: tuple[str, ...]  # the discount gene of each of a run's HLPs, in HLP order
    rewards_every_step: bool  # False: rewards are collected only in the step a game ends
    free: Callable[[Any], np.ndarray]  # env -> (n_envs, agents) who may decide now
    observe: Callable[[Any], np.ndarray]  # env -> (n_envs * agents, n_inputs) HLP inputs
    choose: Callable[[np.ndarray], np.ndarray]  # HLP outputs (n_envs * agents,) -> choices
    #: (llps, env, choice (n_envs, agents)) -> (n_envs, agents) headings
    heading: Callable[[LowLevelPolicies, Any, np.ndarray], np.ndarray]
    #: (env, heading, choice, ids) -> the core's step result, for the live environments ids
    step: Callable[[Any, np.ndarray, np.ndarray, np.ndarray], GameStep]
    #: the same step through the core's compiled seam
    #: (:class:`~altruism_mj.compiled_step.CompiledGameStep`): (env, heading, choice, ids) ->
    #: how many games ended, the step's outcome in ``env.last_step``. Used when the learner's
    #: kernels are compiled; None: ``step`` always
    advance: Callable[[Any, np.ndarray, np.ndarray, np.ndarray], int] | None = None
    #: the whole control step fused (:class:`FusedControl`), used when the learner's kernels
    #: are compiled: (env, hlp, llps, loop) -> the fused step, or None where this batch cannot
    #: (then ``advance`` or ``step``); None: never
    fused: FusedFactory | None = None
    #: where agents share an HLP: False, the TD steps of one decision round are computed from
    #: the weights before it and summed; True, agent 0's step first, then agent 1's from the
    #: weights agent 0 left, and so on (games side by side are still summed)
    sequential: bool = False

    @property
    def agents(self) -> int:
        return len(self.slot_learner)

    @property
    def learners_per_run(self) -> int:
        return len(self.gamma_genes)


def _slot_learners(task: HierarchicalTask, env_owner: np.ndarray) -> np.ndarray:
    """(len(env_owner) * agents,) the learner of each slot, environment e owned by env_owner[e]."""
    return (task.learners_per_run * env_owner[:, None] + task.slot_learner).ravel()


def train_hierarchical(
    task: HierarchicalTask,
    genes: Sequence[dict[str, float]],
    seeds: Sequence[np.random.SeedSequence],
    progress: Callable[[int], None] | None = None,
) -> TrainedBatch:
    """Train ``len(genes)`` runs in one batch, each for ``exp.train.episodes`` episodes.

    ``progress`` is called with the number of episodes finished since its last call. The
    weights come back as (runs, learners_per_run, n_rules), or (runs, n_rules) with one HLP.
    """
    exp = task.exp
    start_time = time.perf_counter()
    runs, episodes = len(genes), exp.train.episodes
    per_run = min(exp.learner.games_per_run, episodes)
    n_envs, agents, per = runs * per_run, task.agents, task.learners_per_run
    g = genes_arrays(genes, (*task.gamma_genes, "w", "sigma"))
    llps = dataclasses.replace(task.llps, kernels=exp.learner.kernels)
    env = task.core(n_envs, exp.game, nthread=exp.train.threads)
    if hasattr(env, "kernels"):  # a core with compiled rules follows the learner's choice
        env.kernels = exp.learner.kernels
    env.w = np.repeat(g["w"], per_run)
    limit = exp.learner.output_limit
    facl = SlotFACL(
        task.grid,
        per * runs,
        gamma=per_learning_step(
            np.stack([g[name] for name in task.gamma_genes], axis=1).ravel(),
            exp.learner.gamma_step,
            exp.game.decision_period,  # an HLP learns once per decision
        ),
        sigma=np.repeat(g["sigma"], per),
        alpha=exp.learner.alpha,
        beta=exp.learner.beta,
        output_limits=(-limit, limit),
        clip_exploration=exp.learner.clip_exploration,
        kernels=exp.learner.kernels,
    )
    run_of_env = np.repeat(np.arange(runs), per_run)
    order = np.tile(np.arange(agents), n_envs) if task.sequential else None
    hlp = HighLevelPolicy(facl, _slot_learners(task, run_of_env), order)
    hlp.describe = lambda slots: "; ".join(
        f"run {r} (genes {dict(genes[r])})"
        for r in sorted({int(hlp.learner[s]) // per for s in slots})
    )

    streams = [np.random.default_rng(s) for s in seeds]
    starts = np.stack([env.sample_starts(rng, episodes) for rng in streams])  # (R, E, agents, 2)
    # a control step's noise of every slot is one contiguous row (run-major, as the slots
    # are): each run's stream fills its columns, NOISE_BLOCK steps at a time
    noise = np.empty((NOISE_BLOCK, runs, per_run * agents))
    noise_rows = noise.reshape(NOISE_BLOCK, -1)
    noise_pos = NOISE_BLOCK

    success = np.zeros((runs, episodes), dtype=bool)
    episode_steps = np.zeros((runs, episodes), dtype=np.int64)
    episode_of_env = np.tile(np.arange(per_run), runs)
    next_start = np.full(runs, per_run)
    live = np.ones(n_envs, dtype=bool)
    env.reset(np.arange(n_envs), starts[run_of_env, episode_of_env])
    choice = task.choose(hlp.output)  # replaced at step 0, where every agent decides
    decision_steps = exp.game.decision_steps
    substeps = env.sim.substeps
    env_steps = 0
    # the core's compiled step, which builds no GameStep, where the learner is compiled too
    advance = task.advance if exp.learner.kernels == "numba" else None
    # the live games' ids, which change only where a run's last episode ends: np.flatnonzero
    # and live.any() took 2.7 us a control step (numpy 2.4 on the 2-core VM), and
    # np.count_nonzero is numpy's cheapest "any" on a few dozen elements
    ids = np.arange(n_envs)
    n_live = n_envs  # len(ids), kept: a call less each time it is read
    # the bookkeeping kernels (training.learners.episodes), where the learner is compiled
    kernels = _bookkeeping_kernels() if advance is not None else None
    restart_games, restart_runs, restart_episodes = (np.empty(n_envs, np.int64) for _ in range(3))
    restart_buffers = (restart_games, restart_runs, restart_episodes)
    deciding = np.zeros(n_envs * agents, dtype=bool)
    fused = None
    if advance is not None and task.fused is not None:
        loop = ControlLoop(decision_steps, live, noise_rows, starts, restart_buffers)
        fused = task.fused(env, hlp, llps, loop)

    while n_live:
        if noise_pos == NOISE_BLOCK:
            for r, rng in enumerate(streams):  # once per NOISE_BLOCK steps, not per step
                noise[:, r] = rng.standard_normal((NOISE_BLOCK, per_run * agents))
            noise_pos = 0
        step: GameStep | StepOutcome
        if fused is not None:  # the whole step, rewards and terminal TD steps in it
            any_done = fused.step(noise_pos, ids, n_live) > 0
            step = fused.outcome
        else:
            if kernels is not None:  # who decides, in one compiled call
                free = task.free(env)
                if kernels.deciding_slots(env.steps, decision_steps, live, free, deciding):
                    out = hlp.decide(task.observe(env), deciding, noise_rows[noise_pos])
                    choice = task.choose(out)
            else:
                due = env.steps % decision_steps == 0  # most steps, no game is at a decision
                if np.count_nonzero(due):
                    deciding = (live & due)[:, None] & task.free(env)
                    if np.count_nonzero(deciding):
                        obs = task.observe(env)
                        out = hlp.decide(obs, deciding.ravel(), noise_rows[noise_pos])
                        choice = task.choose(out)
            heading = task.heading(llps, env, choice)
            if advance is not None:
                any_done = advance(env, heading, choice, ids) > 0
                step = env.last_step
            else:
                step = task.step(env, heading, choice, ids)
                any_done = bool(np.count_nonzero(step.terminated | step.truncated))
            if task.rewards_every_step or any_done:
                hlp.collect(step.reward.ravel())
            if any_done:
                hlp.finish((step.terminated | step.truncated).repeat(agents))  # the method
        noise_pos += 1
        env_steps += n_live * substeps
        if any_done:
            if kernels is not None:  # end_games in one compiled call: the same bookkeeping
                ended, n_restart, stopped = kernels.end_games(
                    step.terminated,
                    step.truncated,
                    step.success,
                    env.steps,
                    episodes,
                    run_of_env,
                    episode_of_env,
                    next_start,
                    success,
                    episode_steps,
                    live,
                    *restart_buffers,
                )
                restart = restart_games[:n_restart]
                restart_run = restart_runs[:n_restart]
                restart_episode = restart_episodes[:n_restart]
            else:
                done = step.terminated | step.truncated
                ended, restart, restart_run, restart_episode, stopped = end_games(
                    done, step.success, env.steps, episodes, run_of_env, episode_of_env,
                    next_start, success, episode_steps, live,
                )  # fmt: skip
                n_restart = len(restart)
            if progress is not None:
                progress(ended)
            if stopped:
                ids = live.nonzero()[0]
                n_live = len(ids)
            if n_restart:
                if fused is not None:  # the first n_restart of restart_buffers, compiled
                    fused.restart(n_restart)
                else:
                    env.reset(restart, starts[restart_run, restart_episode])

    shape = (runs, per, -1) if per > 1 else (runs, -1)
    return TrainedBatch(
        actor=facl.actor.reshape(shape).copy(),
        critic=facl.critic.reshape(shape).copy(),
        genes=[dict(m) for m in genes],
        success=success,
        episode_steps=episode_steps,
        env_steps=env_steps,
        wall_seconds=time.perf_counter() - start_time,
        substeps=env.sim.substeps,
    )


def end_games(
    done: np.ndarray,
    game_success: np.ndarray,
    steps: np.ndarray,
    episodes: int,
    run_of_env: np.ndarray,
    episode_of_env: np.ndarray,
    next_start: np.ndarray,
    success: np.ndarray,
    episode_steps: np.ndarray,
    live: np.ndarray,
) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, bool]:
    """Book the games that ended (``done``): their outcome and length at their run and
    episode; each takes its run's next episode (``next_start``), the games of a run in game
    order, or stops being ``live`` past the run's last one. Returns (games ended, the games
    restarting, their runs, their new episodes, whether a game stopped for good).

    The numpy reference of ``training.learners.episodes.end_games``, which the compiled
    trainer calls instead."""
    finished = np.flatnonzero(done)
    runs_f = run_of_env[finished]  # sorted, since environments are run-major
    success[runs_f, episode_of_env[finished]] = game_success[finished]
    episode_steps[runs_f, episode_of_env[finished]] = steps[finished]
    index = next_start[runs_f] + np.arange(len(finished)) - np.searchsorted(runs_f, runs_f)
    next_start += np.bincount(runs_f, minlength=len(next_start))
    again = index < episodes
    stopped = not again.all()
    live[finished[~again]] = False
    restart = finished[again]
    episode_of_env[restart] = index[again]
    return len(finished), restart, runs_f[again], index[again], stopped


def _bookkeeping_kernels() -> ModuleType:
    """:mod:`training.learners.episodes`, imported on first use (numba's import is 0.3 s)."""
    from training.learners import episodes

    return episodes


Exp = TypeVar("Exp", bound=HierarchicalExperiment[Any, Any, Any])


@dataclass(frozen=True)
class Trainer(Generic[Exp]):
    """A game's ``train(exp, genes, seeds, progress=None)``: :func:`train_hierarchical` of
    ``task(exp)``. An object rather than a closure, so a game's learning entry still pickles."""

    task: Callable[[Exp], HierarchicalTask]

    def __call__(
        self,
        exp: Exp,
        genes: Sequence[dict[str, float]],
        seeds: Sequence[np.random.SeedSequence],
        progress: Callable[[int], None] | None = None,
    ) -> TrainedBatch:
        """Train ``len(genes)`` runs in one batch, each for ``exp.train.episodes`` episodes.

        ``progress`` is called with the number of episodes finished since its last call.
        """
        return train_hierarchical(self.task(exp), genes, seeds, progress)


# testing --------------------------------------------------------------------------------------
class GreedyHLP:
    """The noise-free HLPs of ``actor``, one run's weights per environment, that never learn.

    ``actor`` is (n_envs, learners_per_run, n_rules), or (n_envs, n_rules) with one HLP per run.
    When ``trace`` is a list, each call appends the (n_envs, agents) outputs in force to it.
    """

    def __init__(self, task: HierarchicalTask, actor: np.ndarray, trace: list | None = None):
        n_envs = actor.shape[0]
        limit = task.exp.learner.output_limit
        facl = SlotFACL(
            task.grid,
            task.learners_per_run * n_envs,
            gamma=np.zeros(1),
            sigma=np.zeros(1),
            alpha=0.0,
            beta=0.0,
            output_limits=(-limit, limit),
        )
        weights = np.ascontiguousarray(actor, dtype=np.float64)
        facl.core.actor = weights.reshape(task.learners_per_run * n_envs, -1)
        self.hlp = HighLevelPolicy(facl, _slot_learners(task, np.arange(n_envs)))
        self.shape = (n_envs, task.agents)
        self.trace = trace

    def __call__(self, obs: np.ndarray, deciding: np.ndarray) -> np.ndarray:
        """(n_envs, agents) the outputs in force, after the slots in ``deciding`` re-decided."""
        out = self.hlp.decide(obs, deciding, None).reshape(self.shape)
        if self.trace is not None:
            self.trace.append(out.copy())  # decide returns its own buffer: copy it
        return out


def play_greedy(
    exp: HierarchicalExperiment[Any, Any, Any],
    core: Callable[..., Any],
    greedy_policy: Callable[[Any, np.ndarray, list | None], Policy],
    actor: np.ndarray,
    starts: np.ndarray,
    record: bool,
) -> tuple[Episodes, np.ndarray]:
    """Play every test game in ``starts`` greedily with every run's weights in ``actor``.

    The games are run-major (game ``run * n_tests + test``), played by
    :func:`altruism_mj.play.play` on the game's batched ``core``; ``greedy_policy(exp, actor
    per game, trace)`` is the game's ``policy(env)``, which appends the HLP outputs in force to
    ``trace`` at each step. Returns the episodes and those outputs, (runs * n_tests, T, agents)
    with NaN in the last recorded step (T = 0 when not recorded).
    """
    runs, n_tests = actor.shape[0], len(starts)
    trace: list[np.ndarray] | None = [] if record else None
    policy = greedy_policy(exp, np.repeat(actor, n_tests, axis=0), trace)
    played = play(
        core,
        exp.game,
        np.tile(starts, (runs, 1, 1)),
        policy,
        w=exp.hyper.w,
        record=record,
        nthread=exp.train.threads,
    )
    n_steps, agents = len(played.time), played.individual.shape[1]
    if trace:
        output = np.stack([*trace, np.full_like(trace[0], np.nan)], axis=1)[:, :n_steps]
    else:
        output = np.empty((runs * n_tests, 0, agents))
    return played, output


class Recorded(Protocol):
    """What :func:`replay` reads of a recorded rollout (NaN positions once a game ended)."""

    position: np.ndarray  # (runs, n_tests, T, agents, 2)
    yaw: np.ndarray  # (runs, n_tests, T, agents)
    time: np.ndarray  # (T,) s


def replay(
    env: Any, rollout: Recorded, test: int, run: int = 0
) -> tuple[MjModel, np.ndarray, np.ndarray]:
    """The model and per-step qpos of one recorded test game, for rendering.

    ``env`` is a batch of one of the game's core; the recorded poses go through its driver.
    """
    position = rollout.position[run, test]
    keep = ~np.isnan(position[:, 0, 0])
    qpos = np.tile(env.sim.model.qpos0, (int(keep.sum()), 1))
    env.driver.write_pose(qpos, position[keep], rollout.yaw[run, test][keep])
    return env.sim.model, rollout.time[keep], qpos
