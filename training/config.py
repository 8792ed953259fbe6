"""Experiment configs shared by every game: training length, GA settings, and loading.

A game's experiment is a frozen dataclass with sections ``game`` (the benchmark's rules),
``learner`` (fuzzy inputs and rates), ``hyper`` (the tuned genes' values), ``train`` and ``ga``.
TOML files fill them; nothing is read implicitly. The shipped ones, ``configs/<game>/<scale>.toml``,
travel inside the wheel (as ``training/configs``) and are named by scale: ``--config quick``
goes through :func:`resolve_config`, the one resolver, and a path is accepted as it is.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, TypeVar

from altruism_mj.config import apply_overrides, from_mapping, read_toml, setting
from altruism_mj.errors import ConfigError

T = TypeVar("T")


class GameLearning(Protocol):
    """What the config resolver reads of a game's learning entry
    (:class:`training.games.GameLearning`; declared here so that the two modules do not import
    each other): its name, experiment type and config folder."""

    @property
    def name(self) -> str: ...

    @property
    def experiment(self) -> type[Any]: ...

    @property
    def configs(self) -> Path | None: ...


@dataclass(frozen=True)
class TrainConfig:
    """How long one training runs and how many run side by side."""

    episodes: int = setting(2000, "training episodes per run", lo=1)
    runs: int = setting(1, "independent runs (seeds) trained as one batch by `train`", lo=1)
    threads: int = setting(1, "MuJoCo threads per batch (workers already use the cores)", lo=0)


@dataclass(frozen=True)
class GAConfig:
    """The genetic algorithm (SPEC 3). Gene ranges come from the game's ``genes`` table."""

    population: int = setting(8, "members per iteration", lo=4)
    iterations: int = setting(4, "GA iterations", lo=1)
    mutation_rate: float = setting(
        0.05, "probability that a child gets one gene replaced", lo=0.0, hi=1.0
    )
    crossover_rate: float = setting(0.75, "probability that two parents blend", lo=0.0, hi=1.0)
    elites: int = setting(1, "best members carried into the next iteration", lo=0)
    seed_extremes: bool = setting(False, "seed the initial population with genes at 0 and 1")
    seed_members: tuple[dict[str, float], ...] = setting(
        (), "explicit members in the initial population"
    )
    members_per_batch: int = setting(
        4,
        "at most this many members in one batched training (a memory bound): an iteration runs"
        " one batch per worker, more only where a batch would exceed this",
        lo=1,
    )
    genes: dict[str, tuple[float, float]] = setting({}, "gene name -> [lo, hi] range")


@dataclass(frozen=True)
class RepeatConfig:
    """The repeatability study (SPEC 4): N independent trainings of one set of genes."""

    runs: int = setting(20, "independent runs (seeds); the reference uses 200", lo=1)
    runs_per_batch: int = setting(10, "runs trained together in one batched training", lo=1)
    expected_minutes: float = setting(
        10.0, "wall time the study should take on a 2-core machine (documented, and tested)", lo=0.0
    )


def load_experiment(cls: type[T], path: str | Path | None, overrides: list[str] | None = None) -> T:
    """Read an experiment from TOML (or defaults when ``path`` is None) plus ``--set`` overrides."""
    data: dict[str, Any] = read_toml(path) if path is not None else {}
    source = str(path) if path is not None else "defaults"
    if overrides:
        data = apply_overrides(data, overrides)
        source = f"{source} (with --set)"
    return from_mapping(cls, data, source)


_PACKAGE_CONFIGS = Path(__file__).resolve().parent / "configs"  # in a wheel
_SOURCE_CONFIGS = Path(__file__).resolve().parent.parent / "configs"  # in a source checkout


def configs_root() -> Path:
    """The folder of the shipped configs, one subfolder per built-in game."""
    for root in (_PACKAGE_CONFIGS, _SOURCE_CONFIGS):
        if root.is_dir():
            return root
    raise ConfigError(
        f"shipped configs not found (looked in {_PACKAGE_CONFIGS} and {_SOURCE_CONFIGS})"
    )


def config_folder(game: GameLearning) -> Path:
    """The folder of a game's ``<scale>.toml`` files: its own, or the shipped one of its name."""
    return game.configs if game.configs is not None else configs_root() / game.name


def config_scales(game: GameLearning) -> list[str]:
    """The scales a game ships a config for (quick, paper, ...)."""
    folder = config_folder(game)
    return sorted(p.stem for p in folder.glob("*.toml")) if folder.is_dir() else []


def shipped_config(game: GameLearning, scale: str) -> Path | None:
    """The game's config of ``scale``, or None when it ships none."""
    path = config_folder(game) / f"{scale}.toml"
    return path if path.is_file() else None


def resolve_config(game: GameLearning, config: str | Path | None) -> Path | None:
    """``--config``: a bare scale name is the game's shipped config, anything else a path.

    A name with no suffix and no folder part that is not an existing file is a scale; an
    unknown scale fails with one line that lists the game's scales. None stays None (defaults).
    """
    if config is None:
        return None
    path = Path(config)
    if path.is_file() or path.suffix or len(path.parts) != 1:
        return path  # a path: read_toml names it if it is missing
    found = shipped_config(game, str(config))
    if found is None:
        scales = ", ".join(config_scales(game)) or "none shipped"
        raise ConfigError(
            f"unknown config '{config}' for game '{game.name}' "
            f"(scales: {scales}; or give the path of a TOML file)"
        )
    return found


def load_game_experiment(
    game: GameLearning, config: str | Path | None, overrides: list[str] | None = None
) -> Any:
    """A game's experiment from ``--config`` (a scale or a path) and ``--set`` overrides."""
    return load_experiment(game.experiment, resolve_config(game, config), overrides)
