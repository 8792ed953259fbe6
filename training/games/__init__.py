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
    outcome: str = "passed"  # what a good training episode is, for the training-curve label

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


#: The built-in games, their experiment classes and their good training outcome.
#: ``training.<name>`` holds the experiment, AGENTS, GENES, train, evaluate and replay;
#: ``altruism_mj.games.<name>`` its build_model; ``training.<name>_report`` its plot_test_game.
_BUILTIN = (
    ("hallway", "HallwayExperiment", "finished together"),
    ("stag_hunt", "StagHuntExperiment", "two on the stag, one on berries"),
    ("room", "RoomExperiment", "all five out, no crash"),
)


def _ensure_builtin() -> None:
    """Register the built-in games on first use (imports deferred: the CLI starts fast)."""
    from importlib import import_module

    for name, experiment, outcome in _BUILTIN:
        if name in _REGISTRY:
            continue
        game = import_module(f"altruism_mj.games.{name}")
        learning = import_module(f"training.games.{name}.learning")
        report = import_module(f"training.games.{name}.figures")
        register(
            GameLearning(
                name=name,
                experiment=getattr(learning, experiment),
                agents=learning.AGENTS,
                genes=learning.GENES,
                train=learning.train,
                evaluate=learning.evaluate,
                report=report.plot_test_game,
                replay=learning.replay,
                build_model=game.build_model,
                outcome=outcome,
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
