"""PettingZoo environments for every game, and a registry other packages can extend.

>>> from altruism_mj import envs
>>> env = envs.make("hallway", render_mode="rgb_array", max_episode_seconds=40.0)
>>> observations, infos = env.reset(seed=0)

Names may carry their version (``"hallway-v0"``); without it the latest is used. Keyword
arguments are the game's config fields (see each environment's docstring) plus
``render_mode``. A package registers its own game with :func:`register`, or by declaring an
entry point in the group ``altruism_mj.envs`` whose object is a callable taking no arguments
that calls :func:`register`.

Every game registered in :mod:`altruism_mj.games` whose spec declares an env is listed here
too; :func:`register` adds an environment without a whole game.

The PettingZoo classes step one game; they pickle and deep-copy (SuperSuit and any tool that
ships an env to a worker by value copy them). Learners that want many games at once take
:func:`make_vector`, a Gymnasium ``VectorEnv`` over the batched core in which every agent of
every game is one sub-env (:mod:`altruism_mj.envs.vector`, docs/rl_libraries.md), or use the
batched core directly, e.g. :class:`altruism_mj.games.hallway.HallwayBatch`:
``reset(ids, starts)``, ``step(force (n, 2), ids) -> HallwayStep`` with ``reward``, ``terms``,
``terminated``, ``truncated`` as ``(n, ...)`` arrays; the FACL trainers in ``training`` use
exactly that.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from altruism_mj.errors import ConfigError
from altruism_mj.plugins import load_entry_points


@dataclass(frozen=True)
class EnvSpec:
    name: str
    version: int
    entry_point: Callable[..., Any]
    description: str = ""

    @property
    def id(self) -> str:
        return f"{self.name}-v{self.version}"


_REGISTRY: dict[str, dict[int, EnvSpec]] = {}


def register(
    name: str, entry_point: Callable[..., Any], version: int = 0, description: str = ""
) -> EnvSpec:
    """Register ``entry_point(**kwargs) -> ParallelEnv`` as ``name-v<version>``."""
    if "-v" in name:
        raise ValueError(f"register the bare name, not '{name}'; pass version= separately")
    spec = EnvSpec(name, version, entry_point, description)
    _REGISTRY.setdefault(name, {})[version] = spec
    return spec


def _split(name: str) -> tuple[str, int | None]:
    base, sep, version = name.rpartition("-v")
    if sep and version.isdigit():
        return base, int(version)
    return name, None


def spec(name: str) -> EnvSpec:
    _ensure_builtin()
    load_entry_points("altruism_mj.envs")
    base, version = _split(name)
    versions = _REGISTRY.get(base)
    if not versions:
        raise ConfigError(f"unknown environment '{name}' (available: {', '.join(registered())})")
    if version is None:
        version = max(versions)
    if version not in versions:
        raise ConfigError(f"environment '{base}' has no version {version} (has {sorted(versions)})")
    return versions[version]


def make(name: str, **kwargs: Any) -> Any:
    """A PettingZoo ``ParallelEnv`` for ``name``; kwargs override the game's config fields."""
    return spec(name).entry_point(**kwargs)


def make_vector(name: str, num_games: int, nthread: int = 0, **kwargs: Any) -> Any:
    """A Gymnasium ``VectorEnv`` of ``num_games`` games of ``name`` in one MuJoCo batch, one
    sub-env per agent of each game (:class:`~altruism_mj.envs.vector.GameVectorEnv`); kwargs
    are those of :func:`make`."""
    from altruism_mj.envs.vector import GameVectorEnv

    return GameVectorEnv(make(name, **kwargs), num_games, nthread=nthread)


def registered() -> list[str]:
    _ensure_builtin()
    load_entry_points("altruism_mj.envs")
    return sorted(s.id for versions in _REGISTRY.values() for s in versions.values())


def _ensure_builtin() -> None:
    """Every registered game that declares an env (``GameSpec.env``) is an environment too."""
    from altruism_mj.games import game_specs

    for game in game_specs():
        versions = _REGISTRY.setdefault(game.name, {})
        if game.env is not None and game.env_version not in versions:
            versions[game.env_version] = EnvSpec(
                game.name, game.env_version, game.env, game.description
            )
