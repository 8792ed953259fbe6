"""Conformance suites: every registered game checked by the same tests.

What the learning suites share: the games, the tiny size, and the smallest config a game ships
(smoke, tiny, then quick; its defaults when it ships none).
"""

from __future__ import annotations

from typing import Any

from training.config import load_game_experiment, shipped_config
from training.games import game_names, get_game

GAMES = [get_game(name) for name in game_names()]
IDS = [g.name for g in GAMES]
TINY = ["train.episodes=12", "train.runs=2"]

#: the configs tiny runs start from, smallest first (the built-ins ship smoke, merge tiny)
SMALLEST_FIRST = ("smoke", "tiny", "quick")


def smallest_scale(game: Any) -> str | None:
    return next((s for s in SMALLEST_FIRST if shipped_config(game, s) is not None), None)


def tiny_experiment(game: Any) -> Any:
    return load_game_experiment(game, smallest_scale(game), TINY)


def genes_of(game: Any, exp: Any) -> dict[str, float]:
    """The genes an experiment's ``[hyper]`` table sets, by the game's gene names."""
    return {g: float(getattr(exp.hyper, g)) for g in game.genes}
