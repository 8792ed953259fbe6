"""What ``bench`` knows about one game, found from the registries (no table to edit).

- the learning side (experiment type, trainer) from :func:`training.games.get_game`;
- the physics-limit scene from the game's ``GameSpec.bench_scene(config)``
  (:func:`find_bench_scene`);
- the naive baseline from ``training.bench.naive.<name>`` when that module exists;
- the quick and paper configs from :func:`shipped_config`.

A part a game lacks is None, and the bench reports it blank.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from importlib import import_module
from pathlib import Path
from types import ModuleType
from typing import Any

from altruism_mj.bench_scene import BenchScene
from altruism_mj.errors import ConfigError
from training.games import GameLearning, get_game

NAIVE_PACKAGE = "training.bench.naive"


@dataclass(frozen=True)
class BenchGame:
    """One game as the bench measures it; ``scene`` and ``naive`` are None when it has none."""

    name: str
    learning: GameLearning
    scene: Callable[[Any], BenchScene] | None  # bench_scene(exp.game)
    naive: str | None  # module name offering train_naive(exp, seconds, seed)


def bench_game(name: str) -> BenchGame:
    """The registered game ``name`` with whatever bench parts it declares."""
    learning = get_game(name)
    return BenchGame(name, learning, find_bench_scene(name), find_naive(learning))


def find_bench_scene(name: str) -> Callable[[Any], BenchScene] | None:
    """The game's ``GameSpec.bench_scene``; None for a learning-only game or one without it."""
    from altruism_mj.games import game_spec

    try:
        return game_spec(name).bench_scene
    except ConfigError:  # registered on the learning side only
        return None


def find_naive(learning: GameLearning) -> str | None:
    """The naive baseline's module: the game's own (``GameLearning.naive``), else the one in
    ``training.bench.naive`` of its name, if there is one."""
    module = learning.naive or f"{NAIVE_PACKAGE}.{learning.name}"
    return module if optional_module(module) is not None else None


def optional_module(name: str) -> ModuleType | None:
    """``import_module(name)``, or None when that module (or a package above it) does not
    exist; an import failing inside an existing module still raises."""
    try:
        return import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name is not None and (name == exc.name or name.startswith(f"{exc.name}.")):
            return None
        raise


def shipped_config(name: str, scale: str) -> Path:
    """Where the game's config at ``scale`` (quick, paper) is looked for by default: the
    config folder that :mod:`training.config` resolves ``--config SCALE`` in (in the wheel too)."""
    from training.config import config_folder

    return config_folder(get_game(name)) / f"{scale}.toml"


def read_experiment(
    game: BenchGame, scale: str, override: str | None = None
) -> tuple[Any | None, str | None]:
    """The game's experiment at ``scale`` and the path it came from.

    An ``override`` path must exist. Without one, the shipped config is read when there is
    one; otherwise ``(None, None)``: the caller decides what a missing scale means.
    """
    from training.config import load_experiment

    if override is not None:
        if not Path(override).is_file():
            raise ConfigError(f"bench {game.name}: config {override} not found")
        return load_experiment(game.learning.experiment, override), override
    path = shipped_config(game.name, scale)
    if not path.is_file():
        return None, None
    return load_experiment(game.learning.experiment, path), str(path)


def default_experiment(game: BenchGame) -> Any:
    """The experiment type's defaults: what a game without a quick config is benched at."""
    return game.learning.experiment()
