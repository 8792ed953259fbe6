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
from altruism_mj.errors import ConfigError
from altruism_mj.plugins import load_entry_points

GROUP = "altruism_mj.games"
_REGISTRY: dict[str, GameSpec[Any]] = {}


def register_game(spec: GameSpec[Any]) -> GameSpec[Any]:
    """Add (or replace) a game; returns the spec, so ``SPEC = register_game(...)`` reads well."""
    _REGISTRY[spec.name] = spec
    return spec


def _accept(obj: object) -> bool:
    if isinstance(obj, GameSpec):
        register_game(obj)
        return True
    return False


def _load() -> None:
    load_entry_points(GROUP, _accept)


def game_spec(name: str) -> GameSpec[Any]:
    """The registered game ``name``; a one-line error lists the games there are."""
    _load()
    try:
        return _REGISTRY[name]
    except KeyError:
        hint = "" if _REGISTRY else " (no game is registered: is altruism-mj installed?)"
        raise ConfigError(
            f"unknown game '{name}' (available: {', '.join(sorted(_REGISTRY))}){hint}"
        ) from None


def game_specs() -> list[GameSpec[Any]]:
    """Every registered game, by name."""
    _load()
    return [_REGISTRY[k] for k in sorted(_REGISTRY)]
