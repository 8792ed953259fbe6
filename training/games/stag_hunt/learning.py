"""Hierarchical FACL on the Markov Stag Hunt (SPEC 2.2).

Two frozen low-level policies, "to stag" and "to berries" (input x, y; output a heading), are
trained once per game layout and cached (:mod:`training.learners.hierarchical`). Each agent has
its own high-level policy: every ``decision_period`` an uncommitted agent reads the x and y of
all three agents (6 inputs, 4 MFs each, 4096 rules) and its output picks an LLP by sign: positive is
the berries, zero or negative the stag. The HLP's reward is the game's terminal reward, paid to the
decision that was open when the episode ended; its discount applies per decision.

A batch holds R runs (GA members or repeat seeds), each playing ``learner.games_per_run`` games
side by side that all update the run's three HLPs. Learners are laid out run-major,
learner = 3 * run + agent; environment e belongs to run e // games_per_run. Each run draws its
training starts and exploration noise from its own stream, so its result depends only on its
genes and seed, never on which other runs share the batch.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from altruism_mj.config import setting, to_dict
from altruism_mj.games.stag_hunt import (
    AGENTS,
    GOALS,
    NONE,
    StagHuntBatch,
    StagHuntConfig,
    play,
)
from altruism_mj.games.stag_hunt.testset import STAG_HUNT_VERSION, stag_hunt_tests
from altruism_mj.models import model_path
from training.config import GAConfig, RepeatConfig, TrainConfig
from training.learners.fuzzy import FuzzyGrid
from training.learners.hierarchical import (
    HighLevelPolicy,
    LLPConfig,
    LowLevelPolicies,
    SlotFACL,
    load_or_train_llps,
)
from training.learners.trained import TrainedBatch

GENES = ("gamma_nora", "gamma_jean", "gamma_ivan", "w", "sigma")
NOISE_BLOCK = 256  # control steps of noise drawn per run at a time
STAG_LLP, BERRIES_LLP = 0, 1  # rows of the LLP table, in the order of GOALS


@dataclass(frozen=True)
class StagHuntLearner:
    """Each agent's high-level FACL, and the low-level policies it chooses between."""

    mfs: int = setting(4, "HLP membership functions per input (SPEC: 4, so 4^6 = 4096 rules)", lo=2)
    alpha: float = setting(0.1, "HLP critic learning rate (SPEC: 0.1)", lo=0.0)
    beta: float = setting(0.05, "HLP actor learning rate (SPEC: 0.05)", lo=0.0)
    output_limit: float = setting(
        1.0, "HLP output limits +-this; the sign picks the LLP", lo=0.0, lo_open=True
    )
    games_per_run: int = setting(
        8, "games each run plays side by side, all updating the run's HLPs", lo=1
    )
    llp: LLPConfig = field(default_factory=LLPConfig)


@dataclass(frozen=True)
class StagHuntHyper:
    """The tuned hyperparameters (GA genes); they apply to the HLPs only."""

    gamma_nora: float = setting(0.9, "nora's discount per decision", lo=0.0, hi=1.0)
    gamma_jean: float = setting(0.9, "jean's discount per decision", lo=0.0, hi=1.0)
    gamma_ivan: float = setting(0.9, "ivan's discount per decision", lo=0.0, hi=1.0)
    w: float = setting(0.2, "self-interest weight in the terminal rewards", lo=0.0, hi=1.0)
    sigma: float = setting(0.5, "HLP exploration noise std", lo=0.0)


@dataclass(frozen=True)
class StagHuntExperiment:
    """Everything one stag hunt experiment needs; read from configs/stag_hunt/*.toml."""

    game: StagHuntConfig = field(default_factory=StagHuntConfig)
    learner: StagHuntLearner = field(default_factory=StagHuntLearner)
    hyper: StagHuntHyper = field(default_factory=StagHuntHyper)
    train: TrainConfig = field(default_factory=TrainConfig)
    ga: GAConfig = field(default_factory=lambda: GAConfig(genes={g: (0.0, 1.0) for g in GENES}))
    repeat: RepeatConfig = field(default_factory=RepeatConfig)
    test_version: int = setting(STAG_HUNT_VERSION, "version of the fixed test set", lo=1)


class TrainedStagHunt(TrainedBatch):
    """The stag hunt: HLP actor and critic (runs, 3, n_rules)."""


# low-level policies ---------------------------------------------------------------------------
_LLP_MEMO: dict[tuple[StagHuntConfig, LLPConfig], LowLevelPolicies] = {}


def llp_context(game: StagHuntConfig) -> dict:
    """What about the game changes the LLPs: physics, robot (file content), speed, field."""
    robot = model_path("robots", game.robot)
    keep = (
        "timestep",
        "control_period",
        "max_episode_seconds",
        "field_size",
        "speed",
        "capture_radius",
        "start_clearance",
    )
    context = {k: v for k, v in to_dict(game).items() if k in keep}
    context["robot"] = hashlib.sha256(robot.read_bytes()).hexdigest()[:16]
    return context


def field_ranges(game: StagHuntConfig, n: int) -> list[tuple[float, float]]:
    return [(0.0, game.field_size)] * n


def low_level_policies(exp: StagHuntExperiment) -> LowLevelPolicies:
    """The "to stag" and "to berries" LLPs for this game: memoised, cached on disk, or trained."""
    key = (exp.game, exp.learner.llp)
    if key not in _LLP_MEMO:
        game = exp.game

        def make_mover(n: int) -> StagHuntBatch:
            return StagHuntBatch(n, game, nthread=exp.train.threads)

        sampler = StagHuntBatch(1, game)
        _LLP_MEMO[key] = load_or_train_llps(
            exp.learner.llp,
            GOALS,
            game.goals(),
            make_mover,
            sampler.sample_starts,
            field_ranges(game, 2),
            game.capture_radius,
            game.max_steps,
            llp_context(game),
        )
    return _LLP_MEMO[key]


# training -------------------------------------------------------------------------------------
def make_grid(exp: StagHuntExperiment) -> FuzzyGrid:
    return FuzzyGrid(field_ranges(exp.game, 6), exp.learner.mfs)


def _genes_arrays(genes: Sequence[dict[str, float]]) -> dict[str, np.ndarray]:
    return {g: np.array([float(m[g]) for m in genes]) for g in GENES}


def choose_llp(output: np.ndarray) -> np.ndarray:
    """SPEC 2.2: a positive HLP output picks the berries, otherwise the stag."""
    return np.where(output > 0.0, BERRIES_LLP, STAG_LLP)


def train(
    exp: StagHuntExperiment,
    genes: Sequence[dict[str, float]],
    seeds: Sequence[np.random.SeedSequence],
    progress: Callable[[int], None] | None = None,
) -> TrainedStagHunt:
    """Train ``len(genes)`` runs in one batch, each for ``exp.train.episodes`` episodes.

    ``progress`` is called with the number of episodes finished since its last call.
    """
    start_time = time.perf_counter()
    runs, episodes = len(genes), exp.train.episodes
    per_run = min(exp.learner.games_per_run, episodes)
    n_envs = runs * per_run
    g = _genes_arrays(genes)
    llps = low_level_policies(exp)
    env = StagHuntBatch(n_envs, exp.game, nthread=exp.train.threads)
    env.w = np.repeat(g["w"], per_run)
    limit = exp.learner.output_limit
    facl = SlotFACL(
        make_grid(exp),
        3 * runs,
        gamma=np.stack([g["gamma_nora"], g["gamma_jean"], g["gamma_ivan"]], axis=1).ravel(),
        sigma=np.repeat(g["sigma"], 3),
        alpha=exp.learner.alpha,
        beta=exp.learner.beta,
        output_limits=(-limit, limit),
    )
    run_of_env = np.repeat(np.arange(runs), per_run)
    hlp = HighLevelPolicy(facl, (3 * run_of_env[:, None] + np.arange(3)).ravel())
    hlp.describe = lambda slots: "; ".join(
        f"run {r} (genes {dict(genes[r])})"
        for r in sorted({int(s) // (3 * per_run) for s in slots})
    )

    streams = [np.random.default_rng(s) for s in seeds]
    starts = np.stack([env.sample_starts(rng, episodes) for rng in streams])  # (R, E, 3, 2)
    noise = np.empty((runs, NOISE_BLOCK, per_run * 3))
    noise_pos = NOISE_BLOCK

    together = np.zeros((runs, episodes), dtype=bool)
    episode_steps = np.zeros((runs, episodes), dtype=np.int64)
    episode_of_env = np.tile(np.arange(per_run), runs)
    next_start = np.full(runs, per_run)
    live = np.ones(n_envs, dtype=bool)
    env.reset(np.arange(n_envs), starts[run_of_env, episode_of_env])
    choice = np.zeros((n_envs, 3), dtype=np.int64)
    decision_steps = exp.game.decision_steps
    env_steps = 0

    while live.any():
        if noise_pos == NOISE_BLOCK:
            for r, rng in enumerate(streams):  # once per NOISE_BLOCK steps, not per step
                noise[r] = rng.standard_normal((NOISE_BLOCK, per_run * 3))
            noise_pos = 0
        deciding = (live & (env.steps % decision_steps == 0))[:, None] & (env.committed == NONE)
        xy = env.agent_xy()  # (n_envs, 3, 2); the HLPs' observations are its rows, flattened
        if np.count_nonzero(deciding):
            obs = np.repeat(xy.reshape(n_envs, 6), 3, axis=0)
            out = hlp.decide(obs, deciding.ravel(), noise[:, noise_pos].ravel())
            choice = choose_llp(out).reshape(n_envs, 3)
        noise_pos += 1
        heading = llps.heading(choice, xy)
        ids = np.flatnonzero(live)
        step = env.step(heading, ids)
        env_steps += len(ids) * env.sim.substeps
        done = step.terminated | step.truncated
        if np.count_nonzero(done):  # rewards are paid only when a game ends (0 otherwise)
            hlp.collect(step.reward.ravel())
            hlp.finish(np.repeat(done, 3))
            finished = np.flatnonzero(done)
            runs_f = run_of_env[finished]  # sorted, since environments are run-major
            together[runs_f, episode_of_env[finished]] = step.success[finished]
            episode_steps[runs_f, episode_of_env[finished]] = env.steps[finished]
            if progress is not None:
                progress(len(finished))
            index = next_start[runs_f] + np.arange(len(finished)) - np.searchsorted(runs_f, runs_f)
            next_start += np.bincount(runs_f, minlength=runs)
            again = index < episodes
            live[finished[~again]] = False
            restart = finished[again]
            if len(restart):
                env.reset(restart, starts[runs_f[again], index[again]])
                episode_of_env[restart] = index[again]

    return TrainedStagHunt(
        actor=facl.actor.reshape(runs, 3, -1).copy(),
        critic=facl.critic.reshape(runs, 3, -1).copy(),
        genes=[dict(m) for m in genes],
        together=together,
        episode_steps=episode_steps,
        env_steps=env_steps,
        wall_seconds=time.perf_counter() - start_time,
        substeps=env.sim.substeps,
    )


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


def greedy_hlp(exp: StagHuntExperiment, actor: np.ndarray, trace: list | None = None):
    """Noise-free hierarchical policy: ``actor`` (n_envs, 3, n_rules), one row per env.

    Each call is one control step; an agent re-decides every ``decision_period``. When
    ``trace`` is a list, the HLP outputs (n_envs, 3) in force at each call are appended to it.
    """
    llps = low_level_policies(exp)
    n_envs = actor.shape[0]
    limit = exp.learner.output_limit
    facl = SlotFACL(
        make_grid(exp),
        3 * n_envs,
        gamma=np.zeros(1),
        sigma=np.zeros(1),
        alpha=0.0,
        beta=0.0,
        output_limits=(-limit, limit),
    )
    facl.core.actor = np.ascontiguousarray(actor, dtype=np.float64).reshape(3 * n_envs, -1)
    hlp = HighLevelPolicy(facl, np.arange(3 * n_envs))
    decision_steps = exp.game.decision_steps

    def policy(xy: np.ndarray, steps: np.ndarray) -> np.ndarray:
        deciding = np.repeat(steps % decision_steps == 0, 3)
        out = hlp.decide(np.repeat(xy.reshape(n_envs, 6), 3, axis=0), deciding, None)
        if trace is not None:
            trace.append(out.reshape(n_envs, 3).copy())
        return llps.heading(choose_llp(out).reshape(n_envs, 3), xy)

    return policy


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
    trace: list[np.ndarray] | None = [] if record else None
    policy = greedy_hlp(exp, np.repeat(actor, n_tests, axis=0), trace)
    played = play(
        exp.game,
        np.tile(starts, (runs, 1, 1)),
        policy,
        w=exp.hyper.w,
        record=record,
        nthread=exp.train.threads,
    )
    n_steps = played.position.shape[1]
    if record:
        output = np.stack([*trace, np.full_like(trace[0], np.nan)], axis=1)[:, :n_steps]
        clock = np.arange(n_steps)[None, :, None]
        arrival = np.where(played.arrival_step < 0, np.iinfo(np.int64).max, played.arrival_step)
        over = (clock >= arrival[:, None, :]) | (clock >= played.steps[:, None, None])
        output = np.where(over, np.nan, output)
    else:
        output = np.empty((runs * n_tests, 0, 3))
    return StagHuntRollout(
        passed=played.success.reshape(runs, n_tests),
        committed=played.committed.reshape(runs, n_tests, 3),
        reward=played.reward.reshape(runs, n_tests, 3),
        steps=played.steps.reshape(runs, n_tests),
        arrival_step=played.arrival_step.reshape(runs, n_tests, 3),
        time=played.time,
        position=played.position.reshape(runs, n_tests, n_steps, 3, 2),
        yaw=played.yaw.reshape(runs, n_tests, n_steps, 3),
        hlp_output=output.reshape(runs, n_tests, -1, 3),
        actor_mean=np.asarray(actor).mean(axis=-1),
    )


def replay(exp: StagHuntExperiment, rollout: StagHuntRollout, test: int, run: int = 0):
    """The model and per-step qpos of one recorded test game, for rendering."""
    position = rollout.position[run, test]
    keep = ~np.isnan(position[:, 0, 0])
    env = StagHuntBatch(1, exp.game)
    qpos = np.tile(env.sim.model.qpos0, (int(keep.sum()), 1))
    env.driver.write_pose(qpos, position[keep], rollout.yaw[run, test][keep])
    return env.sim.model, rollout.time[keep], qpos


def fitness(rollout: StagHuntRollout) -> np.ndarray:
    """Fraction of test games passed, per run."""
    return rollout.passed.mean(axis=1)


__all__ = [
    "AGENTS",
    "GENES",
    "StagHuntExperiment",
    "TrainedStagHunt",
    "evaluate",
    "fitness",
    "replay",
    "train",
]
