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

A batch holds R runs (GA members or repeat seeds), each playing ``learner.games_per_run`` games
side by side; environment e belongs to run e // games_per_run and every slot of it updates that
run's HLP. Each run draws its starts and its exploration noise from its own stream, so its result
depends only on its genes and seed, never on the other runs in the batch.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from altruism_mj.config import setting, to_dict
from altruism_mj.games.room import (
    AGENTS,
    CRASH_PARK,
    EXIT_Y,
    N_ROBOTS,
    RoomBatch,
    RoomConfig,
    play,
)
from altruism_mj.games.room.testset import ROOM_VERSION, room_tests
from altruism_mj.models import model_path
from training.config import GAConfig, RepeatConfig, TrainConfig
from training.learners.fuzzy import FuzzyGrid
from training.learners.hierarchical import (
    HighLevelPolicy,
    LLPConfig,
    LowLevelPolicies,
    SlotFACL,
    llp_success,
    load_or_train_llps,
)
from training.learners.trained import TrainedBatch

GENES = ("gamma", "w", "sigma")
NOISE_BLOCK = 256  # control steps of noise drawn per run at a time
GO_LLP = 0  # the only learned LLP; "stop" is a zero command


def room_llp_defaults() -> LLPConfig:
    """SPEC 2.3's "go" LLP: 6 MFs per input, sigma 0.5, 2000 epochs (the rest as SPEC 1)."""
    return LLPConfig(mfs=6, sigma=0.5, episodes=2000, games=32)


@dataclass(frozen=True)
class RoomLearner:
    """The shared high-level FACL and the "go" low-level policy it switches on and off."""

    mfs: int = setting(6, "HLP membership functions per input (SPEC: 6^5 = 7776 rules)", lo=2)
    alpha: float = setting(0.3, "HLP critic learning rate (SPEC: 0.3)", lo=0.0)
    beta: float = setting(0.15, "HLP actor learning rate (SPEC: 0.15)", lo=0.0)
    output_limit: float = setting(
        1.0, "HLP output limits +-this; positive stops, otherwise go", lo=0.0, lo_open=True
    )
    distance_range: float = setting(
        5.0, "the 4 robot distances are read on [-this, +this], m (assumed)", lo=0.0, lo_open=True
    )
    door_range: float = setting(
        11.5, "the door distance is read on [0, this], m (assumed)", lo=0.0, lo_open=True
    )
    games_per_run: int = setting(
        8, "games each run plays side by side, all updating the run's HLP", lo=1
    )
    llp: LLPConfig = field(default_factory=room_llp_defaults)


@dataclass(frozen=True)
class RoomHyper:
    """The tuned hyperparameters (GA genes); they apply to the HLP only."""

    gamma: float = setting(0.9, "HLP discount per decision", lo=0.0, hi=1.0)
    w: float = setting(0.5, "self-interest weight in the terminal rewards", lo=0.0, hi=1.0)
    sigma: float = setting(0.5, "HLP exploration noise std", lo=0.0)


@dataclass(frozen=True)
class RoomExperiment:
    """Everything one room experiment needs; read from configs/room/*.toml."""

    game: RoomConfig = field(default_factory=RoomConfig)
    learner: RoomLearner = field(default_factory=RoomLearner)
    hyper: RoomHyper = field(default_factory=RoomHyper)
    train: TrainConfig = field(default_factory=TrainConfig)
    ga: GAConfig = field(default_factory=lambda: GAConfig(genes={g: (0.0, 1.0) for g in GENES}))
    repeat: RepeatConfig = field(default_factory=RepeatConfig)
    test_version: int = setting(ROOM_VERSION, "version of the fixed test set", lo=1)


class TrainedRoom(TrainedBatch):
    """The room: the shared HLP's actor and critic (runs, n_rules)."""


# low-level policies ---------------------------------------------------------------------------
class SoloMover:
    """The LLP trainer's mover: robot r0 alone in each room, the other four parked outside.

    A thin adapter over :meth:`RoomBatch.drive` (pure locomotion: walls collide, no rules).
    """

    def __init__(self, n_envs: int, game: RoomConfig, nthread: int = 0):
        self.env = RoomBatch(n_envs, game, nthread=nthread)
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
    robot = model_path("robots", game.robot)
    keep = ("timestep", "control_period", "max_episode_seconds", "door_width", "speed")
    context = {k: v for k, v in to_dict(game).items() if k in keep}
    context["robot"] = hashlib.sha256(robot.read_bytes()).hexdigest()[:16]
    context["start"] = [game.start_door_distance, game.start_margin]
    context["game"] = "room"
    return context


_LLP_MEMO: dict[tuple[RoomConfig, LLPConfig], LowLevelPolicies] = {}


def solo_starts(game: RoomConfig) -> Callable[[np.random.Generator, int], np.ndarray]:
    """Training starts of the LLP: robot r0's starts from the game's start distribution."""
    sampler = RoomBatch(1, game)

    def sample(rng: np.random.Generator, n: int) -> np.ndarray:
        return sampler.sample_starts(rng, n)[:, :1]

    return sample


def low_level_policies(exp: RoomExperiment) -> LowLevelPolicies:
    """The "go" LLP for this game: memoised, cached on disk, or trained."""
    key = (exp.game, exp.learner.llp)
    if key not in _LLP_MEMO:
        game = exp.game
        goal, radius = llp_goal(game)
        _LLP_MEMO[key] = load_or_train_llps(
            exp.learner.llp,
            ("go",),
            goal[None],
            lambda n: SoloMover(n, game, nthread=exp.train.threads),
            solo_starts(game),
            [(0.0, 10.0), (0.0, 10.0)],
            radius,
            game.max_steps,
            llp_context(game),
        )
    return _LLP_MEMO[key]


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


def _genes_arrays(genes: Sequence[dict[str, float]]) -> dict[str, np.ndarray]:
    return {g: np.array([float(m[g]) for m in genes]) for g in GENES}


def choose_go(output: np.ndarray) -> np.ndarray:
    """SPEC 2.3: a positive HLP output stops the robot, zero or negative lets it go."""
    return output <= 0.0


def train(
    exp: RoomExperiment,
    genes: Sequence[dict[str, float]],
    seeds: Sequence[np.random.SeedSequence],
    progress: Callable[[int], None] | None = None,
) -> TrainedRoom:
    """Train ``len(genes)`` runs in one batch, each for ``exp.train.episodes`` episodes.

    ``progress`` is called with the number of episodes finished since its last call.
    """
    start_time = time.perf_counter()
    runs, episodes = len(genes), exp.train.episodes
    per_run = min(exp.learner.games_per_run, episodes)
    n_envs = runs * per_run
    g = _genes_arrays(genes)
    llps = low_level_policies(exp)
    env = RoomBatch(n_envs, exp.game, nthread=exp.train.threads)
    env.w = np.repeat(g["w"], per_run)
    limit = exp.learner.output_limit
    facl = SlotFACL(
        make_grid(exp),
        runs,
        gamma=g["gamma"],
        sigma=g["sigma"],
        alpha=exp.learner.alpha,
        beta=exp.learner.beta,
        output_limits=(-limit, limit),
    )
    run_of_env = np.repeat(np.arange(runs), per_run)
    hlp = HighLevelPolicy(facl, np.repeat(run_of_env, N_ROBOTS))  # slot = 5 * env + robot
    hlp.describe = lambda slots: "; ".join(
        f"run {r} (genes {dict(genes[r])})" for r in sorted({int(hlp.learner[s]) for s in slots})
    )

    streams = [np.random.default_rng(s) for s in seeds]
    starts = np.stack([env.sample_starts(rng, episodes) for rng in streams])  # (R, E, 5, 2)
    slots_per_run = per_run * N_ROBOTS
    noise = np.empty((runs, NOISE_BLOCK, slots_per_run))
    noise_pos = NOISE_BLOCK

    together = np.zeros((runs, episodes), dtype=bool)
    episode_steps = np.zeros((runs, episodes), dtype=np.int64)
    episode_of_env = np.tile(np.arange(per_run), runs)
    next_start = np.full(runs, per_run)
    live = np.ones(n_envs, dtype=bool)
    env.reset(np.arange(n_envs), starts[run_of_env, episode_of_env])
    go = np.zeros((n_envs, N_ROBOTS), dtype=bool)
    decision_steps = exp.game.decision_steps
    env_steps = 0

    while live.any():
        if noise_pos == NOISE_BLOCK:
            for r, rng in enumerate(streams):  # once per NOISE_BLOCK steps, not per step
                noise[r] = rng.standard_normal((NOISE_BLOCK, slots_per_run))
            noise_pos = 0
        deciding = (live & (env.steps % decision_steps == 0))[:, None] & env.in_room
        if deciding.any():
            obs = env.observations().reshape(n_envs * N_ROBOTS, 5)
            out = hlp.decide(obs, deciding.ravel(), noise[:, noise_pos].ravel())
            go = choose_go(out).reshape(n_envs, N_ROBOTS)
        noise_pos += 1
        heading = llps.heading(np.zeros((n_envs, N_ROBOTS), dtype=np.int64), env.agent_xy())
        ids = np.flatnonzero(live)
        step = env.step(heading, go, None if len(ids) == n_envs else ids)
        env_steps += len(ids) * env.sim.substeps
        hlp.collect(step.reward.ravel())
        done = step.terminated | step.truncated
        if done.any():
            hlp.finish(np.repeat(done, N_ROBOTS))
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

    return TrainedRoom(
        actor=facl.actor.copy(),
        critic=facl.critic.copy(),
        genes=[dict(m) for m in genes],
        together=together,
        episode_steps=episode_steps,
        env_steps=env_steps,
        wall_seconds=time.perf_counter() - start_time,
        substeps=env.sim.substeps,
    )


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


def greedy_hlp(exp: RoomExperiment, actor: np.ndarray, trace: list | None = None):
    """Noise-free hierarchical policy for ``play``: ``actor`` (n_envs, n_rules), one per env.

    Robots in the room re-decide every ``decision_period``; when ``trace`` is a list, the HLP
    outputs (n_envs, 5) in force at each control step are appended to it.
    """
    llps = low_level_policies(exp)
    n_envs = actor.shape[0]
    limit = exp.learner.output_limit
    facl = SlotFACL(
        make_grid(exp),
        n_envs,
        gamma=np.zeros(1),
        sigma=np.zeros(1),
        alpha=0.0,
        beta=0.0,
        output_limits=(-limit, limit),
    )
    facl.core.actor = np.ascontiguousarray(actor, dtype=np.float64).reshape(n_envs, -1)
    hlp = HighLevelPolicy(facl, np.repeat(np.arange(n_envs), N_ROBOTS))
    decision_steps = exp.game.decision_steps
    which = np.zeros((n_envs, N_ROBOTS), dtype=np.int64)

    def policy(env: RoomBatch) -> tuple[np.ndarray, np.ndarray]:
        deciding = ((env.steps % decision_steps == 0)[:, None] & env.in_room).ravel()
        obs = env.observations().reshape(n_envs * N_ROBOTS, 5)
        out = hlp.decide(obs, deciding, None).reshape(n_envs, N_ROBOTS)
        if trace is not None:
            trace.append(np.where(env.in_room, out, np.nan))
        return llps.heading(which, env.agent_xy()), choose_go(out)

    return policy


def evaluate(
    exp: RoomExperiment,
    actor: np.ndarray,
    record: bool = False,
    tests: np.ndarray | None = None,
) -> RoomRollout:
    """Play every test game greedily for every run in ``actor`` (runs, n_rules)."""
    starts = room_tests(exp.test_version) if tests is None else np.asarray(tests, np.float64)
    actor = np.asarray(actor, dtype=np.float64).reshape(-1, make_grid(exp).n_rules)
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
        output = np.where(np.isnan(played.go), np.nan, output)
    else:
        output = np.empty((runs * n_tests, 0, N_ROBOTS))
    shape = (runs, n_tests)
    return RoomRollout(
        passed=played.success.reshape(shape),
        exit_rank=played.exit_rank.reshape(*shape, N_ROBOTS),
        crash_step=played.crash_step.reshape(*shape, N_ROBOTS),
        reward=played.reward.reshape(*shape, N_ROBOTS),
        steps=played.steps.reshape(shape),
        time=played.time,
        position=played.position.reshape(*shape, n_steps, N_ROBOTS, 2),
        yaw=played.yaw.reshape(*shape, n_steps, N_ROBOTS),
        go=played.go.reshape(*shape, n_steps, N_ROBOTS),
        hlp_output=output.reshape(*shape, -1, N_ROBOTS),
        actor_mean=actor.mean(axis=-1, keepdims=True),
    )


def replay(exp: RoomExperiment, rollout: RoomRollout, test: int, run: int = 0):
    """The model and per-step qpos of one recorded test game, for rendering.

    Robots that left the game are shown at their parking spots outside the room (that is where
    the physics put them).
    """
    position = rollout.position[run, test]
    keep = ~np.isnan(position[:, 0, 0])
    env = RoomBatch(1, exp.game)
    qpos = np.tile(env.sim.model.qpos0, (int(keep.sum()), 1))
    env.driver.write_pose(qpos, position[keep], rollout.yaw[run, test][keep])
    return env.sim.model, rollout.time[keep], qpos


def fitness(rollout: RoomRollout) -> np.ndarray:
    """Fraction of test games passed, per run."""
    return rollout.passed.mean(axis=1)


def with_episodes(exp: RoomExperiment, episodes: int) -> RoomExperiment:
    """A copy of ``exp`` that trains for ``episodes`` episodes (for tests and quick looks)."""
    return replace(exp, train=replace(exp.train, episodes=episodes))


__all__ = [
    "AGENTS",
    "GENES",
    "RoomExperiment",
    "TrainedRoom",
    "evaluate",
    "fitness",
    "replay",
    "train",
]
