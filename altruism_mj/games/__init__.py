"""The games: one package each, declaring one :class:`~altruism_mj.contract.GameSpec`.

``altruism_mj/games/<game>/`` holds the batched core (``core.py``), the test set
(``testset.py`` and ``testsets/``), the PettingZoo env (``env.py``), the bench scene and the
spec (``__init__.py``). Every game, built-in or from another package, is registered the same way:
an entry point in the group ``altruism_mj.games`` whose object is the game's ``GameSpec`` (see
this project's ``pyproject.toml``), or a call to :func:`register_game`.
"""

from __future__ import annotations

from typing import Any

from altruism_mj.contract import GameSpec
from altruism_mj.plugins import Registry

GROUP = "altruism_mj.games"
GAMES: Registry[GameSpec[Any]] = Registry(GROUP, GameSpec)


def register_game(spec: GameSpec[Any]) -> GameSpec[Any]:
    """Add (or replace) a game; returns the spec, so ``SPEC = register_game(...)`` reads well."""
    return GAMES.register(spec)


def game_spec(name: str) -> GameSpec[Any]:
    """The registered game ``name``; a one-line error lists the games there are."""
    return GAMES.get(name)


def game_specs() -> list[GameSpec[Any]]:
    """Every registered game, by name."""
    return [GAMES.entries[k] for k in GAMES.names()]
