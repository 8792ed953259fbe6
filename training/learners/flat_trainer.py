"""One trainer for the flat FACL games: one actor-critic per agent over the raw inputs (SPEC 2.1).

The hallway and the merge example train the same way; what differs is said by a small per-game
:class:`FlatTask`: the batched core, the fuzzy grid and how the core's observations become its
inputs, the agents' discount genes, the output limits, how the actions are shaped for the core's
step, and whether an agent that has finished its part of a game (the merge's crossing agents)
ends its own learner's episode early.

A batch holds R runs (GA members or repeat seeds), one game each. Learners are laid out
run-major, learner = agents * run + agent. Each run draws its exploration noise and its training
starts from its own stream, so its result depends only on its genes and seed, never on which
other runs share the batch. Every flat game's genes are one discount per agent
(``gamma_genes``), ``w`` (the core's self-interest weight) and ``sigma`` (the noise std).

Speed: a control step of every run is one pass of a loop, whatever R is; nothing loops in
Python over runs, agents or rules in it. With ``learner.kernels = "numba"``, a pass is, best
first:

- a game's fused control step (:attr:`FlatTask.fused`, the hallway's
  ``training/games/hallway/control.py``): one call, which steps the physics and runs the
  rules, the TD step and the next actions in one kernel;
- with a core that offers :class:`~altruism_mj.compiled_step.CompiledControl`, two calls: the
  core's ``advance`` (actions in; physics, rules and observations out) and the learner's
  ``FACL.learn_act`` (fire the next state, the TD step, act on the next state);
- the reference loop: three learner calls (fire and V(s'), act and explore, learn), each one
  compiled kernel with ``"numba"`` or a few numpy calls with ``"numpy"``, and the core's
  ``step``.

All give the same numbers bit for bit (``tests/test_fused_step.py``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Generic, Protocol, TypeVar, cast

import numpy as np

from altruism_mj.compiled_step import CompiledControl, StepOutcome
from altruism_mj.contract import BatchedGame, GameStep, Policy
from altruism_mj.play import play
from training.learners.discount import per_learning_step
from training.learners.facl import FACL, check_finite
from training.learners.fuzzy import FuzzyGrid
from training.learners.settings import FACLSettings
from training.learners.trained import TrainedBatch, genes_arrays

if TYPE_CHECKING:
    from altruism_mj.physics import BatchedSim
    from training.config import TrainConfig

#: control steps of noise drawn per run at a time (the draws are the same whatever the block:
#: one run's stream fills its (steps, agents) block in order)
NOISE_BLOCK = 512


class FlatCore(Protocol):
    """What the trainer reads of a game's batched core (a part of
    :class:`altruism_mj.contract.BatchedGame`)."""

    w: np.ndarray  # (n_envs,) self-interest weight, set per run from the ``w`` gene
    steps: np.ndarray  # (n_envs,) control steps since each environment's reset

    @property
    def sim(self) -> BatchedSim: ...

    def reset(self, ids: np.ndarray, starts: np.ndarray, /) -> None: ...

    def sample_starts(self, rng: np.random.Generator, n: int, /) -> np.ndarray: ...

    def observations(self) -> np.ndarray: ...

    def step(self, action: Any, ids: np.ndarray | None = None, /) -> GameStep: ...


class FlatExperiment(Protocol):
    """What the trainer reads of an experiment: the game config, the learner, the training."""

    @property
    def game(self) -> Any: ...

    @property
    def learner(self) -> FACLSettings: ...

    @property
    def train(self) -> TrainConfig: ...


Core = TypeVar("Core", bound=FlatCore)


@dataclass(frozen=True)
class FlatLoop:
    """What of the trainer's loop a fused control step reads and writes
    (:class:`FusedFlatControl`): every array is the trainer's own, written in place as the
    training goes."""

    noise: np.ndarray  # (NOISE_BLOCK, n_learners): row t is the t-th step's noise
    active: np.ndarray  # (runs,) bool: the runs still training (the moving games)
    learning: np.ndarray  # (n_learners,) bool: the learners of the active runs
    starts: np.ndarray  # (runs, episodes, *start_shape) every run's training starts
    episode: np.ndarray  # (runs,) int64: each run's current episode
    #: the learner's step (FACL.learn_act's arrays): the current state's fired rules
    #: (n_learners, 2^n) and strengths, V(s), the exploration term, the action taken, the TD
    #: error
    flat: np.ndarray
    strength: np.ndarray
    value: np.ndarray
    exploration: np.ndarray
    taken: np.ndarray
    delta: np.ndarray


class FusedFlatControl(Protocol):
    """A flat game's whole training control step in a few compiled calls: the physics of the
    actions in the actuators, the rules, the learners' TD step and next action, and those
    actions into the actuators (:attr:`FlatTask.fused`). The numbers are those of the core's
    ``step`` and the FACL's calls, bit for bit."""

    #: the last step's reward, terminated, truncated and success
    outcome: StepOutcome

    def step(self, noise_row: int, ids: np.ndarray | None, /) -> int:
        """One control step of games ``ids`` (None: all) with noise row ``noise_row`` of
        :attr:`FlatLoop.noise`; returns how many games ended, or -1 where a TD error or an
        action is not finite (the trainer then names it)."""
        ...

    def restart(self, games: np.ndarray, noise_row: int, /) -> None:
        """Games ``games`` start their runs' next episodes (:attr:`FlatLoop.episode`), as the
        core's ``reset`` does; their learners fire the first states and act on them with noise
        row ``noise_row``, and every game's action goes into the actuators."""
        ...


#: (env, facl, loop) -> a game's fused control step on that batch (its ``w`` set)
FlatFusedFactory = Callable[[Any, FACL, FlatLoop], FusedFlatControl]


def warm_flat_fused(
    fused: FlatFusedFactory, env: Any, grid: FuzzyGrid, agents: int
) -> FusedFlatControl:
    """One restart and one fused control step of ``env`` (a core of one game) with zero
    tables over ``grid``: the first calls of the fused step's kernels with the trainer's
    argument types, which compile them or load them from the cache (a game's control module's
    ``compile_all``; the bench times it)."""
    facl = FACL(
        grid, agents, gamma=np.full(agents, 0.9), sigma=np.full(agents, 0.5), alpha=0.1,
        beta=0.05, output_limits=(-1.0, 1.0), kernels="numba",
    )  # fmt: skip
    starts = env.sample_starts(np.random.default_rng(0), 2)[None]  # (1 run, 2 episodes, ...)
    env.reset(np.arange(1), starts[0, :1])
    n_fired = grid.n_fired
    loop = FlatLoop(
        np.zeros((1, agents)), np.ones(1, dtype=bool), np.ones(agents, dtype=bool), starts,
        np.zeros(1, dtype=np.int64), np.zeros((agents, n_fired), dtype=np.int64),
        np.zeros((agents, n_fired)), *np.zeros((4, agents)),
    )  # fmt: skip
    control = fused(env, facl, loop)
    control.restart(np.arange(1), 0)
    control.step(0, None)
    return control


@dataclass(frozen=True)
class FlatTask(Generic[Core]):
    """What one flat game says about its training; the loop is shared.

    ``env`` below is an instance of ``core``. The agents are those of ``gamma_genes`` (one gene
    per agent, in the core's agent order); the learning rates, ``gamma_step`` and
    ``clip_exploration`` come from ``exp.learner``.
    """

    exp: FlatExperiment
    core: Callable[..., Core]  # core(n_envs, exp.game, nthread=...) -> env
    grid: FuzzyGrid  # every agent's inputs
    gamma_genes: tuple[str, ...]  # each agent's discount gene, in agent order
    output_limits: tuple[float, float]  # what the actor's output (and the actuator) accepts
    learning_step: float  # seconds between two learning steps (the control period)
    #: env -> (n_envs * agents, n_inputs) the grid's inputs, one row per learner; None: the
    #: core's ``observations()`` (n_envs, agents, n_inputs) as they are
    observe: Callable[[Core], np.ndarray] | None = None
    #: actions (n_envs, agents) -> what ``env.step`` takes; None: the array itself
    action: Callable[[np.ndarray], Any] | None = None
    #: env -> (n_envs, agents) the agents that have finished their part of the game. With it,
    #: the step in which an agent finishes is a terminal transition for its learner (V(s') = 0),
    #: which learns nothing more until its game restarts; None: only the game's end is terminal
    finished: Callable[[Core], np.ndarray] | None = None
    #: the game's fused control step (:class:`FusedFlatControl`), used where the learner's
    #: kernels are compiled and the game has none of ``observe``, ``action`` and ``finished``;
    #: None: the core's compiled seam or the reference loop
    fused: FlatFusedFactory | None = None

    @property
    def agents(self) -> int:
        return len(self.gamma_genes)


def train_flat(
    task: FlatTask[Any],
    genes: Sequence[dict[str, float]],
    seeds: Sequence[np.random.SeedSequence],
    progress: Callable[[int], None] | None = None,
) -> TrainedBatch:
    """Train ``len(genes)`` runs in one batch, each for ``exp.train.episodes`` episodes.

    ``progress`` is called with the number of episodes finished since its last call. The
    weights come back as (runs, agents, n_rules).
    """
    start_time = time.perf_counter()
    exp, grid, agents = task.exp, task.grid, task.agents
    runs, episodes = len(genes), exp.train.episodes
    g = genes_arrays(genes, (*task.gamma_genes, "w", "sigma"))
    env = task.core(runs, exp.game, nthread=exp.train.threads)
    env.w = g["w"].copy()
    learner = exp.learner
    if hasattr(env, "kernels"):  # a core with compiled rules follows the learner's choice
        env.kernels = learner.kernels
    facl = FACL(
        grid,
        agents * runs,
        gamma=per_learning_step(
            np.stack([g[name] for name in task.gamma_genes], axis=1).ravel(),
            learner.gamma_step,
            task.learning_step,
        ),
        sigma=np.repeat(g["sigma"], agents),
        alpha=learner.alpha,
        beta=learner.beta,
        output_limits=task.output_limits,
        clip_exploration=learner.clip_exploration,
        kernels=learner.kernels,
    )
    n_inputs = grid.n_inputs
    observe = task.observe or (lambda env: env.observations().reshape(-1, n_inputs))
    shape_action, finished = task.action, task.finished
    streams = [np.random.default_rng(s) for s in seeds]
    # (runs, episodes, *start_shape)
    starts = np.stack([env.sample_starts(rng, episodes) for rng in streams])
    noise = np.empty((NOISE_BLOCK, runs * agents))  # step-major: one step's noise is one row
    noise_pos = NOISE_BLOCK

    episode = np.zeros(runs, dtype=np.int64)
    success = np.zeros((runs, episodes), dtype=bool)
    episode_steps = np.zeros((runs, episodes), dtype=np.int64)
    active = np.ones(runs, dtype=bool)
    n_active = runs
    all_runs = np.arange(runs)
    substeps = env.sim.substeps
    env.reset(all_runs, starts[:, 0])
    # firing, indexing into the FACL's flat tables and reading V(s) are one call (FACL.fire_value)
    flat, strength, _ = facl.fire_value(observe(env))
    env_steps = 0
    control_step = 0
    ids: np.ndarray | None = None  # the active runs, None while every run is active
    learning: np.ndarray | None = None  # the learners that learn from this step, None: all

    def describe(learners: np.ndarray) -> str:
        runs_hit = sorted({int(i) // agents for i in learners})
        return "; ".join(
            f"run {r} (genes {dict(genes[r])}, episode {episode[r]})" for r in runs_hit
        )

    learning_rows = np.ones(runs * agents, dtype=bool)  # the active runs' learners, in place
    restart_buffer = np.empty(runs, dtype=np.int64)  # the compiled loops' games to restart

    def mask_done_runs() -> None:
        """Some runs finished their last episode (``active`` says which): step and train only
        the others from now on."""
        nonlocal n_active, ids, learning
        n_active = int(active.sum())
        ids = all_runs[active]
        if finished is None:
            learning_rows[:] = np.repeat(active, agents)
            learning = learning_rows

    def end_compiled(outcome: StepOutcome) -> np.ndarray:
        """:func:`end_games` of the compiled loops in one compiled call, the same bookkeeping:
        the games that restart (their resets are the caller's)."""
        from training.learners.episodes import end_episodes  # numba's import: on first use

        ended, n_restart, runs_done = end_episodes(
            outcome.terminated, outcome.truncated, outcome.success, game_steps, episodes,
            episode, success, episode_steps, active, restart_buffer,
        )  # fmt: skip
        if progress is not None:
            progress(ended)
        if runs_done:
            mask_done_runs()
        return restart_buffer[:n_restart]

    def end_games(ended: np.ndarray, game_success: np.ndarray) -> np.ndarray:
        """Book the games ``ended`` and return those that restart, after the last reset."""
        success[ended, episode[ended]] = game_success[ended]
        episode_steps[ended, episode[ended]] = env.steps[ended]
        episode[ended] += 1
        if progress is not None:
            progress(len(ended))
        active[:] &= episode < episodes
        restart = ended[episode[ended] < episodes]
        if len(restart) < len(ended):
            mask_done_runs()
        if len(restart):
            env.reset(restart, starts[restart, episode[restart]])
        return restart

    def learner_rows(games: np.ndarray) -> np.ndarray:
        """The learners of ``games``, in order."""
        return (agents * games[:, None] + np.arange(agents)).reshape(-1)

    def refire(restart: np.ndarray, flat: np.ndarray, strength: np.ndarray) -> None:
        """Fire the restarted games' first states into their rows (only they moved)."""
        rows = learner_rows(restart)
        index, strength_rows = grid.fire(observe(env)[rows])
        flat[rows] = index + rows[:, None] * grid.n_rules
        strength[rows] = strength_rows

    def refill_noise() -> None:
        for r, rng in enumerate(streams):  # once per NOISE_BLOCK steps, not per step
            noise[:, agents * r : agents * (r + 1)] = rng.standard_normal((NOISE_BLOCK, agents))

    game_steps = env.steps  # each game's control steps so far, updated in place
    compiled = learner.kernels == "numba"
    own_step = task.observe is None and shape_action is None and finished is None
    if compiled and task.fused is not None and own_step:
        # The fused control step: one call (physics, rules, learning, the next actions
        # into the actuators) and numpy's ufuncs between its kernels; the same numbers as
        # the loops below, bit for bit (tests/test_fused_step.py).
        n_fired = grid.n_fired
        loop = FlatLoop(
            noise, active, learning_rows, starts, episode,
            np.empty((runs * agents, n_fired), dtype=np.int64),
            np.empty((runs * agents, n_fired)), *np.empty((4, runs * agents)),
        )  # fmt: skip
        fused_control = task.fused(env, facl, loop)
        refill_noise()
        fused_control.restart(all_runs, 0)  # the first states' actions, into the actuators
        check_finite(loop.taken, control_step, describe, "action")
        noise_pos = 1
        while n_active:
            if noise_pos == NOISE_BLOCK:
                refill_noise()
                noise_pos = 0
            n_ended = fused_control.step(noise_pos, ids)
            env_steps += n_active * substeps
            if n_ended < 0:  # the reference's order: this TD error, then the next action
                check_finite(loop.delta, control_step, describe, "TD error")
                check_finite(loop.taken, control_step + 1, describe, "action")
            control_step += 1
            if n_ended:
                restart = end_compiled(fused_control.outcome)
                if len(restart):  # their next actions are of their first states
                    fused_control.restart(restart, noise_pos)
                    check_finite(loop.taken, control_step, describe, "action")
            noise_pos += 1
        return _trained(facl, genes, success, episode_steps, env_steps, start_time, substeps)
    if compiled and shape_action is None and isinstance(env, CompiledControl):
        # The compiled control step: the core's advance() (actions in, rules and observations
        # out) and the learner's learn_act() (fire, learn, act on the next state), one call
        # each; the same numbers as the loop below, bit for bit (tests/test_fused_step.py).
        control = env.control
        own_inputs = task.observe is None
        inputs = control.observations.reshape(-1, n_inputs)  # a view: advance() refills it
        reward = control.reward.reshape(-1)
        refill_noise()
        noise_pos = 1
        taken, value, exploration, _ = facl.act_explore(flat, strength, noise[0])
        check_finite(taken, control_step, describe, "action")
        delta = np.empty(runs * agents)
        finished_now = None
        rows_of_run = learner_rows(all_runs).reshape(runs, agents)
        while n_active:
            if finished is not None:  # learns from this step: its run trains, not finished
                learning = (~finished(env) & active[:, None]).reshape(-1)
            n_ended = env.advance(taken, ids)
            env_steps += n_active * substeps
            if noise_pos == NOISE_BLOCK:
                refill_noise()
                noise_pos = 0
            if finished is not None:
                finished_now = finished(env).reshape(-1)
            drawn = noise[noise_pos]
            noise_pos += 1
            fine = facl.learn_act(
                inputs if own_inputs else observe(env),
                flat,
                strength,
                value,
                exploration,
                reward,
                control.terminated,
                drawn,
                taken,
                delta,
                finished_now,
                learning,
            )
            if not fine:  # the reference's order: this TD error, then the next action
                check_finite(delta, control_step, describe, "TD error")
                check_finite(taken, control_step + 1, describe, "action")
            control_step += 1
            if n_ended:
                restart = end_compiled(control)
                if len(restart):  # their next action is of their first state
                    env.reset(restart, starts[restart, episode[restart]])
                    rows = rows_of_run[restart].reshape(-1)
                    x_all = inputs if own_inputs else observe(env)  # reset() refreshed inputs
                    facl.restart(x_all, rows, drawn, flat, strength, value, exploration, taken)
                    check_finite(taken, control_step, describe, "action")
        return _trained(facl, genes, success, episode_steps, env_steps, start_time, substeps)

    # The reference loop: one control step of every active run per pass, a few dozen numpy
    # calls on (runs, agents) arrays (or three learner kernels and the core's step). While
    # every run is active (all but the last episodes), the masks are skipped (None): they
    # would select everything. A game with ``finished`` masks its finished agents every step.
    while n_active:
        if noise_pos == NOISE_BLOCK:
            refill_noise()
            noise_pos = 0
        if finished is not None:  # learns from this step: its run trains, it has not finished
            learning = (~finished(env) & active[:, None]).reshape(-1)
        drawn = noise[noise_pos]
        noise_pos += 1
        u_taken, value, exploration, weights = facl.act_explore(flat, strength, drawn)
        check_finite(u_taken, control_step, describe, "action")  # before MuJoCo sees it
        action = u_taken.reshape(runs, agents)
        step = env.step(action if shape_action is None else shape_action(action), ids)
        env_steps += n_active * substeps
        flat_next, strength_next, value_next = facl.fire_value(observe(env))
        done = step.terminated | step.truncated
        any_done = np.count_nonzero(done) > 0
        if finished is not None:  # V(s') = 0 for terminal transitions, the own finish included
            terminal = finished(env) | step.terminated[:, None]
            value_next = np.where(terminal.reshape(-1), 0.0, value_next)
        elif any_done:
            value_next = np.where(np.repeat(step.terminated, agents), 0.0, value_next)
        delta = facl.learn(
            flat,
            strength,
            value,
            weights,
            step.reward.reshape(-1),
            value_next,
            exploration,
            learning,
        )
        check_finite(delta, control_step, describe, "TD error")
        control_step += 1
        if any_done:
            restart = end_games(np.flatnonzero(done), step.success)
            if len(restart):
                refire(restart, flat_next, strength_next)
        flat, strength = flat_next, strength_next
    return _trained(facl, genes, success, episode_steps, env_steps, start_time, substeps)


def _trained(
    facl: FACL,
    genes: Sequence[dict[str, float]],
    success: np.ndarray,
    episode_steps: np.ndarray,
    env_steps: int,
    start_time: float,
    substeps: int,
) -> TrainedBatch:
    """The batch's result: weights as (runs, agents, n_rules), every episode's outcome."""
    runs = len(genes)
    return TrainedBatch(
        actor=facl.actor.reshape(runs, -1, facl.grid.n_rules).copy(),
        critic=facl.critic.reshape(runs, -1, facl.grid.n_rules).copy(),
        genes=[dict(m) for m in genes],
        success=success,
        episode_steps=episode_steps,
        env_steps=env_steps,
        wall_seconds=time.perf_counter() - start_time,
        substeps=substeps,
    )


def greedy_flat_policy(task: FlatTask[Core], actor: np.ndarray) -> Policy:
    """The noise-free ``policy(env)`` of ``actor`` (n_envs, agents, n_rules), one row per env:
    the trainer's inputs and action shaping, the actor's output clipped to the limits."""
    grid, agents = task.grid, task.agents
    n_inputs = grid.n_inputs
    observe = task.observe or (lambda env: env.observations().reshape(-1, n_inputs))
    lo, hi = task.output_limits
    flat_weights = np.ascontiguousarray(actor).reshape(-1)
    offsets = (np.arange(actor.shape[0] * agents) * grid.n_rules)[:, None]

    def policy(env: Core) -> Any:
        index, strength = grid.fire(observe(env))
        u = (flat_weights[index + offsets] * strength).sum(axis=1)
        u = np.clip(u, lo, hi).reshape(-1, agents)
        return u if task.action is None else task.action(u)

    return policy


@dataclass
class FlatRollout:
    """Greedy test games of every run: outcomes and, when recorded, per-step traces (each
    (runs, n_tests, T, agents), NaN after the game ended; empty in T when not recorded)."""

    passed: np.ndarray  # (runs, n_tests) bool: the game's success
    time: np.ndarray  # (T,) s
    steps: np.ndarray  # (runs, n_tests) control steps played
    position: np.ndarray
    velocity: np.ndarray
    force: np.ndarray
    outcome: dict[str, np.ndarray]  # the core's end-of-game facts, each (runs, n_tests, ...)


def play_greedy(
    task: FlatTask[Core], actor: np.ndarray, starts: np.ndarray, record: bool = False
) -> FlatRollout:
    """Play every game of ``starts`` greedily (no noise) for every run in ``actor``
    (runs, agents, n_rules), all of them in one batch."""
    runs, n_tests = actor.shape[0], len(starts)
    # the trainer reads only FlatCore's part of a core; play() takes the whole contract
    core = cast("Callable[..., BatchedGame]", task.core)
    played = play(
        core,
        task.exp.game,
        np.tile(starts, (runs,) + (1,) * (starts.ndim - 1)),
        greedy_flat_policy(task, np.repeat(actor, n_tests, axis=0)),
        record=record,
        nthread=task.exp.train.threads,
    )
    per_test = (runs, n_tests)
    empty = np.empty((runs * n_tests, 0, task.agents))
    traces = {
        name: played.trace.get(name, empty).reshape(*per_test, len(played.time), task.agents)
        for name in ("position", "velocity", "force")
    }
    return FlatRollout(
        passed=played.success.reshape(per_test),
        time=played.time,
        steps=played.steps.reshape(per_test),
        outcome={k: v.reshape(*per_test, *v.shape[1:]) for k, v in played.outcome.items()},
        **traces,
    )


class FlatGameExperiment(FlatExperiment, Protocol):
    """A flat game's experiment: the trainer's part and the test set's version."""

    @property
    def test_version(self) -> int: ...


class ReplayCore(Protocol):
    """A core that replays recorded positions for rendering (a ``SliderLockstep``)."""

    def replay(
        self, time: np.ndarray, position: np.ndarray
    ) -> tuple[Any, np.ndarray, np.ndarray]: ...


E = TypeVar("E", bound=FlatGameExperiment)


@dataclass(frozen=True)
class FlatGame(Generic[E]):
    """The calls a flat game's learning module exports (``train``, ``greedy_policy``,
    ``evaluate``, ``replay``), made from its ``task`` and its test set: they are the same
    adaptors of this module for every flat game, so a game binds them instead of writing them
    (``train = FlatGame(task, hallway_tests).train``, ...)."""

    task: Callable[[E], FlatTask[Any]]
    tests: Callable[[int], np.ndarray]  # the fixed test set of a version

    def train(
        self,
        exp: E,
        genes: Sequence[dict[str, float]],
        seeds: Sequence[np.random.SeedSequence],
        progress: Callable[[int], None] | None = None,
    ) -> TrainedBatch:
        """Train ``len(genes)`` runs in one batch, each for ``exp.train.episodes`` episodes;
        ``progress`` is called with the number of episodes finished since its last call."""
        return train_flat(self.task(exp), genes, seeds, progress)

    def greedy_policy(self, exp: E, actor: np.ndarray) -> Policy:
        """The noise-free ``policy(env)`` of ``actor`` (n_envs, agents, n_rules)."""
        return greedy_flat_policy(self.task(exp), actor)

    def evaluate(
        self, exp: E, actor: np.ndarray, record: bool = False, tests: np.ndarray | None = None
    ) -> FlatRollout:
        """Play every test game greedily (no noise) for every run in ``actor``
        (runs, agents, n_rules); ``tests`` replaces the experiment's test set."""
        starts = self.tests(exp.test_version) if tests is None else np.asarray(tests, float)
        return play_greedy(self.task(exp), actor, starts, record)

    def replay(
        self, exp: E, rollout: FlatRollout, test: int, run: int = 0
    ) -> tuple[Any, np.ndarray, np.ndarray]:
        """The model, frame times and per-frame qpos of one recorded test game."""
        core = cast(ReplayCore, self.task(exp).core(1, exp.game))
        return core.replay(rollout.time, rollout.position[run, test])
