"""Experiment configs shared by every game: training length, GA settings, and loading.

A game's experiment is a frozen dataclass with sections ``game`` (the benchmark's rules),
``learner`` (fuzzy inputs and rates), ``hyper`` (the tuned genes' values), ``train`` and ``ga``.
TOML files under ``configs/`` fill them; nothing is read implicitly.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from altruism_mj.config import apply_overrides, from_mapping, read_toml, setting

T = TypeVar("T")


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
    members_per_batch: int = setting(4, "members trained together in one batched training", lo=1)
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
