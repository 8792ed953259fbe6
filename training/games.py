"""The registry of games the learners know, with one interface for train, test and tune.

The GA, the repeatability study and the CLI only talk to :class:`GameLearning`, so adding a
game means adding one entry here (or calling :func:`register` from another package).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from altruism_mj.errors import ConfigError


@dataclass(frozen=True)
class GameLearning:
    """How one game is trained and tested."""

    name: str
    experiment: type  # frozen dataclass with game/learner/hyper/train/ga sections
    agents: tuple[str, ...]
    genes: tuple[str, ...]
    train: Callable[..., Any]  # (exp, genes, seeds, progress) -> trained batch with .actor
    evaluate: Callable[..., Any]  # (exp, actor, record=False) -> rollout with .passed
    report: Callable[..., list[str]] | None = None  # (exp, rollout, test, out_dir) -> files
    replay: Callable[..., Any] | None = None  # (exp, rollout, test) -> (model, times, qpos)
    build_model: Callable[..., Any] | None = None  # (exp.game) -> MjModel, to check configs early

    def check(self, exp: Any) -> None:
        """Build the game's model once, so a bad robot or scene fails before any work starts."""
        if self.build_model is not None:
            self.build_model(exp.game)


_REGISTRY: dict[str, GameLearning] = {}


def register(game: GameLearning) -> None:
    _REGISTRY[game.name] = game


def get_game(name: str) -> GameLearning:
    _ensure_builtin()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ConfigError(
            f"unknown game '{name}' (available: {', '.join(sorted(_REGISTRY))})"
        ) from None


def game_names() -> list[str]:
    _ensure_builtin()
    return sorted(_REGISTRY)


def _ensure_builtin() -> None:
    if "hallway" not in _REGISTRY:
        from altruism_mj.games import hallway as hallway_game
        from training import hallway, hallway_report

        register(
            GameLearning(
                name="hallway",
                experiment=hallway.HallwayExperiment,
                agents=hallway.AGENTS,
                genes=hallway.GENES,
                train=hallway.train,
                evaluate=hallway.evaluate,
                report=hallway_report.plot_test_game,
                replay=hallway.replay,
                build_model=hallway_game.build_model,
            )
        )
    if "stag_hunt" not in _REGISTRY:
        from altruism_mj.games import stag_hunt as stag_hunt_game
        from training import stag_hunt, stag_hunt_report

        register(
            GameLearning(
                name="stag_hunt",
                experiment=stag_hunt.StagHuntExperiment,
                agents=stag_hunt.AGENTS,
                genes=stag_hunt.GENES,
                train=stag_hunt.train,
                evaluate=stag_hunt.evaluate,
                report=stag_hunt_report.plot_test_game,
                replay=stag_hunt.replay,
                build_model=stag_hunt_game.build_model,
            )
        )
    if "room" not in _REGISTRY:
        from altruism_mj.games import room as room_game
        from training import room, room_report

        register(
            GameLearning(
                name="room",
                experiment=room.RoomExperiment,
                agents=room.AGENTS,
                genes=room.GENES,
                train=room.train,
                evaluate=room.evaluate,
                report=room_report.plot_test_game,
                replay=room.replay,
                build_model=room_game.build_model,
            )
        )


@dataclass
class RunResult:
    """One trained-and-tested run: what the GA and the repeat study record."""

    genes: dict[str, float]
    fitness: float
    passed: list[bool]
    batch_seconds: float  # wall time of the whole batch this run was trained in, with its tests
    env_steps: int  # physics steps of this run's training
    actor: np.ndarray | None = None  # the trained actor weights, when asked for


def train_and_test(
    game_name: str,
    exp: Any,
    genes: Sequence[dict[str, float]],
    seeds: Sequence[np.random.SeedSequence],
    keep_weights: bool = False,
) -> list[RunResult]:
    """Train the runs as one batch, then run the test games; the unit of work of executors."""
    game = get_game(game_name)
    start = time.perf_counter()
    trained = game.train(exp, genes, seeds)
    rollout = game.evaluate(exp, trained.actor)
    seconds = time.perf_counter() - start
    per_run_steps = getattr(trained, "env_steps_per_run", None)
    if per_run_steps is None:  # a trainer that only counts the batch: share it evenly
        per_run_steps = [trained.env_steps // max(len(genes), 1)] * len(genes)
    return [
        RunResult(
            genes=dict(g),
            fitness=float(rollout.passed[i].mean()),
            passed=[bool(p) for p in rollout.passed[i]],
            batch_seconds=seconds,
            env_steps=int(per_run_steps[i]),
            actor=trained.actor[i] if keep_weights else None,
        )
        for i, g in enumerate(genes)
    ]
