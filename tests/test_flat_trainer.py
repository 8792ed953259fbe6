"""The shared flat FACL trainer (training/learners/flat_trainer.py) and the typed learning entry.

The trainer's hot loop skips masks while every run is active, fires only the restarted agents
after a reset and reads both weight tables in one gather; here it is checked, bit for bit,
against the same training written plainly (masks every step, every agent fired every step, the
plain FACL update), on the hallway's MuJoCo core and on a small numpy core of three walkers that
exercises every hook of a FlatTask (its own inputs, a reshaped action, agents that finish early).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from altruism_mj.contract import GameStep
from training.config import TrainConfig, load_game_experiment
from training.games import get_game
from training.learners.discount import per_learning_step
from training.learners.facl import FACL, TrainingDiverged
from training.learners.flat_trainer import FlatTask, train_flat
from training.learners.fuzzy import FuzzyGrid
from training.learners.settings import FACLSettings
from training.learners.trained import genes_arrays


# a small numpy core: three walkers on a line ----------------------------------------------------
@dataclass(frozen=True)
class WalkConfig:
    goal: float = 4.0
    max_steps: int = 12
    nan_reward_env: int = -1  # an environment whose rewards become NaN (the divergence check)


class WalkCore:
    """n_envs games of 3 walkers: each moves by its action (n, 3, 1) per step and finishes at
    the goal, where it stops; the game ends when all have finished or at ``max_steps``."""

    agents = ("a", "b", "c")

    def __init__(self, n_envs: int, config: WalkConfig, nthread: int = 0):
        self.config, self.n_envs = config, n_envs
        self.sim = SimpleNamespace(substeps=3)
        self.w = np.full(n_envs, 0.5)
        self.steps = np.zeros(n_envs, dtype=np.int64)
        self.x = np.zeros((n_envs, 3))
        self.finished = np.zeros((n_envs, 3), dtype=bool)

    def reset(self, ids: np.ndarray, starts: np.ndarray) -> None:
        self.x[ids] = starts
        self.finished[ids] = False
        self.steps[ids] = 0

    def sample_starts(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return rng.uniform(0.0, 2.0, (n, 3))

    def observations(self) -> np.ndarray:
        """(n, 3, 2): own x, the mean x of the other two."""
        others = (self.x.sum(axis=1, keepdims=True) - self.x) / 2.0
        return np.stack([self.x, others], axis=-1)

    def step(self, action: np.ndarray, ids: np.ndarray | None = None) -> GameStep:
        assert action.shape == (self.n_envs, 3, 1)
        moving = (
            np.ones(self.n_envs, dtype=bool)
            if ids is None
            else np.isin(np.arange(self.n_envs), ids)
        )
        move = np.where(self.finished | ~moving[:, None], 0.0, action[..., 0])
        before = self.x.copy()
        self.x = np.minimum(self.x + move, self.config.goal)
        self.steps += moving
        advance = self.x - before
        w = self.w[:, None]
        reward = (
            w * advance + (1.0 - w) * advance.mean(axis=1, keepdims=True) - 0.01 * moving[:, None]
        )
        if self.config.nan_reward_env >= 0 and self.steps[self.config.nan_reward_env] == 3:
            reward[self.config.nan_reward_env] = np.nan
        self.finished |= self.x >= self.config.goal
        terminated = self.finished.all(axis=1) & moving
        truncated = (self.steps >= self.config.max_steps) & moving & ~terminated
        return GameStep(
            reward=reward,
            terms={"reward": reward},
            terminated=terminated,
            truncated=truncated,
            success=terminated,
            individual=advance,
        )


@dataclass(frozen=True)
class WalkExperiment:
    game: WalkConfig = field(default_factory=WalkConfig)
    learner: FACLSettings = field(default_factory=FACLSettings)
    train: TrainConfig = field(default_factory=lambda: TrainConfig(episodes=9))


def walk_task(exp: WalkExperiment, finishing: bool = True) -> FlatTask[WalkCore]:
    """Only each walker's own x is an input (its own ``observe``); actions go to the core as
    (n, 3, 1) (its own ``action``)."""
    return FlatTask(
        exp=exp,
        core=WalkCore,
        grid=FuzzyGrid([(0.0, 4.0)], 5),
        gamma_genes=("gamma_a", "gamma_b", "gamma_c"),
        output_limits=(-0.5, 1.0),
        learning_step=0.2,
        observe=lambda env: env.observations()[..., :1].reshape(-1, 1),
        action=lambda u: u[..., None],
        finished=(lambda env: env.finished) if finishing else None,
    )


WALK_GENES = {"gamma_a": 0.9, "gamma_b": 0.8, "gamma_c": 0.95, "w": 0.5, "sigma": 0.7}


def walk_genes(runs: int) -> list[dict[str, float]]:
    return [{**WALK_GENES, "w": 0.2 + 0.3 * r} for r in range(runs)]


# the same training, written plainly -------------------------------------------------------------
def plain_training(
    task: FlatTask[Any], genes: list[dict[str, float]], seeds: list[np.random.SeedSequence]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every mask applied every step, every agent fired every step, ``FACL.update``."""
    exp, grid, agents, runs = task.exp, task.grid, task.agents, len(genes)
    episodes = exp.train.episodes
    g = genes_arrays(genes, (*task.gamma_genes, "w", "sigma"))
    env = task.core(runs, exp.game, nthread=exp.train.threads)
    env.w = g["w"].copy()
    gamma = np.stack([g[name] for name in task.gamma_genes], axis=1).ravel()
    facl = FACL(
        grid,
        agents * runs,
        gamma=per_learning_step(gamma, exp.learner.gamma_step, task.learning_step),
        sigma=np.repeat(g["sigma"], agents),
        alpha=exp.learner.alpha,
        beta=exp.learner.beta,
        output_limits=task.output_limits,
        clip_exploration=exp.learner.clip_exploration,
    )
    facl.actor, facl.critic = facl.actor.copy(), facl.critic.copy()  # the plain FACL path

    def observe(env: Any) -> np.ndarray:
        if task.observe is not None:
            return task.observe(env)
        return env.observations().reshape(-1, grid.n_inputs)

    def finished(env: Any) -> np.ndarray:
        if task.finished is None:
            return np.zeros((runs, agents), dtype=bool)
        return np.array(task.finished(env))

    streams = [np.random.default_rng(s) for s in seeds]
    starts = np.stack([env.sample_starts(rng, episodes) for rng in streams])
    episode = np.zeros(runs, dtype=np.int64)
    success = np.zeros((runs, episodes), dtype=bool)
    steps = np.zeros((runs, episodes), dtype=np.int64)
    env.reset(np.arange(runs), starts[:, 0])
    while (episode < episodes).any():
        active = episode < episodes
        index, strength = grid.fire(observe(env))
        flat = facl.flat_index(index)
        learning = (~finished(env) & active[:, None]).reshape(-1)
        u = facl.actor_output(flat, strength)
        drawn = np.concatenate([rng.standard_normal(agents) for rng in streams])
        taken = facl.explore(u, drawn)
        action = taken.reshape(runs, agents)
        step = env.step(
            action if task.action is None else task.action(action), np.flatnonzero(active)
        )
        index, strength_next = grid.fire(observe(env))
        value_next = facl.value(facl.flat_index(index), strength_next)
        terminal = (finished(env) | step.terminated[:, None]).reshape(-1)
        value_next = np.where(terminal, 0.0, value_next)
        exploration = facl.exploration(u, taken, drawn)
        facl.update(flat, strength, step.reward.reshape(-1), value_next, exploration, learning)
        for r in np.flatnonzero((step.terminated | step.truncated) & active):
            success[r, episode[r]] = step.success[r]
            steps[r, episode[r]] = env.steps[r]
            episode[r] += 1
            if episode[r] < episodes:
                env.reset(np.array([r]), starts[r, episode[r]][None])
    shape = (runs, agents, -1)
    return facl.actor.reshape(shape), facl.critic.reshape(shape), success, steps


def hallway_task(sets: list[str]) -> tuple[FlatTask[Any], list[dict[str, float]]]:
    from training.games.hallway import learning

    exp = load_game_experiment(get_game("hallway"), "smoke", sets)
    genes = [
        {"gamma_sharon": 0.995, "gamma_diana": 0.99, "w": w, "sigma": s}
        for w, s in ((0.5, 0.5), (0.8, 1.0), (0.2, 0.3))
    ]
    return learning.task(exp), genes


CASES = {
    "walkers finishing early": lambda: (walk_task(WalkExperiment()), walk_genes(3)),
    "walkers, only the game's end terminal": lambda: (
        walk_task(WalkExperiment(), finishing=False),
        walk_genes(3),
    ),
    "walkers, unclipped exploration, gamma per 0.05 s": lambda: (
        walk_task(WalkExperiment(learner=FACLSettings(clip_exploration=False, gamma_step=0.05))),
        walk_genes(2),
    ),
    "hallway": lambda: hallway_task(["train.episodes=6"]),
    "hallway, unclipped exploration": lambda: hallway_task(
        ["train.episodes=6", "learner.clip_exploration=false"]
    ),
}


@pytest.mark.parametrize("case", CASES)
def test_the_shared_trainer_is_the_plain_training_bit_for_bit(case: str) -> None:
    task, genes = CASES[case]()
    seeds = np.random.SeedSequence(4).spawn(len(genes))
    trained = train_flat(task, genes, seeds)
    actor, critic, success, steps = plain_training(task, genes, seeds)
    np.testing.assert_array_equal(trained.actor, actor)
    np.testing.assert_array_equal(trained.critic, critic)
    np.testing.assert_array_equal(trained.success, success)
    np.testing.assert_array_equal(trained.episode_steps, steps)
    assert np.abs(actor).sum() > 0.0  # something was learned
    assert trained.env_steps == steps.sum() * trained.substeps


def test_runs_depend_only_on_their_genes_and_seed_and_report_progress() -> None:
    task = walk_task(WalkExperiment())
    seeds = np.random.SeedSequence(8).spawn(3)
    seen: list[int] = []
    three = train_flat(task, walk_genes(3), seeds, progress=seen.append)
    alone = train_flat(task, walk_genes(3)[1:2], seeds[1:2])
    np.testing.assert_array_equal(three.actor[1], alone.actor[0])
    np.testing.assert_array_equal(three.critic[1], alone.critic[0])
    assert three.actor.shape == (3, 3, 5) and sum(seen) == 3 * task.exp.train.episodes
    assert (three.env_steps_per_run > 0).all()


def test_gamma_step_converts_the_gamma_genes_to_the_learning_step() -> None:
    """Genes stated per 0.05 s train as their 4th powers stated per learning step (0.2 s)."""
    seeds = np.random.SeedSequence(2).spawn(1)
    per_step = walk_task(WalkExperiment(learner=FACLSettings(gamma_step=0.05)))
    plain = walk_task(WalkExperiment())
    converted = {
        k: float(np.power(v, 4.0)) if k.startswith("gamma") else v for k, v in WALK_GENES.items()
    }
    a = train_flat(per_step, [WALK_GENES], seeds)
    b = train_flat(plain, [converted], seeds)
    c = train_flat(plain, [WALK_GENES], seeds)
    np.testing.assert_array_equal(a.critic, b.critic)
    assert not np.array_equal(a.critic, c.critic)


def test_clip_exploration_reaches_the_actor_update() -> None:
    seeds = np.random.SeedSequence(2).spawn(1)
    clipped = train_flat(walk_task(WalkExperiment()), [WALK_GENES], seeds)
    noise = walk_task(WalkExperiment(learner=FACLSettings(clip_exploration=False)))
    unclipped = train_flat(noise, [WALK_GENES], seeds)
    assert not np.array_equal(clipped.actor, unclipped.actor)


def test_a_diverging_run_is_named() -> None:
    task = walk_task(WalkExperiment(game=WalkConfig(nan_reward_env=1)))
    with pytest.raises(TrainingDiverged, match=r"^run 1 \(genes .*episode 0\).*TD error"):
        train_flat(task, walk_genes(2), np.random.SeedSequence(0).spawn(2))


# the learner settings both kinds of trainer share ----------------------------------------------
def test_the_shared_learner_settings_keep_their_keys_defaults_and_ranges() -> None:
    from training.games.hallway.learning import HallwayLearner
    from training.games.room.learning import RoomLearner
    from training.learners.hierarchical_trainer import HLPLearner

    expected = {
        "alpha": (0.1, 0.0, False),
        "beta": (0.05, 0.0, False),
        "gamma_step": (None, 0.0, True),
        "clip_exploration": (True, None, False),
    }
    for learner in (HallwayLearner, HLPLearner):
        assert issubclass(learner, FACLSettings)
        fields = {f.name: f for f in dataclasses.fields(learner)}
        for name, (default, lo, lo_open) in expected.items():
            meta = fields[name].metadata
            assert (fields[name].default, meta["lo"], meta["lo_open"]) == (default, lo, lo_open)
    room = RoomLearner()
    assert (room.alpha, room.beta, room.gamma_step, room.clip_exploration) == (
        0.3,
        0.15,
        None,
        True,
    )


# the typed learning entry -----------------------------------------------------------------------
def test_from_module_keywords_are_the_fields_of_a_game_learning() -> None:
    from training.games import GameLearning, LearningFields

    names = {f.name for f in dataclasses.fields(GameLearning)} - {"name"}
    assert set(LearningFields.__annotations__) == names
