"""The bench's report: the machine, the paper-scale projection and the table.

Pure arithmetic and formatting over measured numbers (the measuring is in
:mod:`training.bench.command`); a part a game lacks is None and prints as ``-``.
"""

from __future__ import annotations

import os
import platform
import sys
from pathlib import Path
from typing import Any

import numpy as np

TARGET_RATIO_LIMIT = 0.5
TARGET_RATIO_NAIVE = 20.0
PROJECTION_CORES = 64

#: The projection fields of a game without a paper config.
NO_PROJECTION: dict[str, Any] = {"paper_ga_cpu_hours": None, "paper_ga_wall_hours_64_cores": None}


def machine_info() -> dict[str, Any]:
    """The machine the numbers come from, with its load average before the run."""
    import mujoco

    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {
        "cpu": model,
        "cores": cores,
        "platform": platform.platform(),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "mujoco": mujoco.__version__,
        "load_average_before": load_average(),
    }


def load_average() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def ga_steps(exp: Any, episode_seconds: float) -> dict[str, Any]:
    """Physics steps of a game's paper-scale GA: population x iterations trainings of E
    episodes of ``episode_seconds`` each (the GA's test games and one-off LLP training are
    left out: they are well under 1 % of it)."""
    ga = exp.ga
    trainings = ga.population * ga.iterations
    return {
        "physics_steps": trainings * exp.train.episodes * episode_seconds / exp.game.timestep,
        "physics_steps_upper_bound": trainings
        * exp.train.episodes
        * exp.game.max_episode_seconds
        / exp.game.timestep,
        # batches of the measured size (members_per_batch) in an iteration: the wall time at
        # the measured throughput. With more workers than that, tune cuts smaller batches
        # (training.study.executors.batches), which use more cores at a lower rate per core
        "parallel_tasks": -(-ga.population // ga.members_per_batch),
        "population": ga.population,
        "iterations": ga.iterations,
        "episodes": exp.train.episodes,
        "members_per_batch": ga.members_per_batch,
        "timestep": exp.game.timestep,
        "substeps": exp.game.substeps,
        "assumed_episode_seconds": episode_seconds,
    }


def projection(
    paper: Any,
    paper_path: str | None,
    at_paper: dict[str, Any],
    episode_seconds: float,
    workers: int,
) -> dict[str, Any]:
    """CPU-hours and 64-core wall time of the paper GA at the throughput ``at_paper`` measured
    at the paper config's physics, for episodes as long as the quick training's."""
    ga = ga_steps(paper, episode_seconds)
    per_core = at_paper["steps_per_s"] / workers
    cpu_hours = ga["physics_steps"] / per_core / 3600
    parallel = min(PROJECTION_CORES, ga["parallel_tasks"])
    return {
        "paper_config": paper_path,
        "paper_train_steps_per_s": at_paper["steps_per_s"],
        "paper_train_steps_per_s_per_core": per_core,
        "paper_ga_physics_steps": ga["physics_steps"],
        "paper_ga_cpu_hours": cpu_hours,
        "paper_ga_cpu_hours_upper_bound": ga["physics_steps_upper_bound"] / per_core / 3600,
        "paper_ga_wall_hours_64_cores": cpu_hours / parallel,
        "paper_ga_wall_hours_64_cores_ideal": cpu_hours / PROJECTION_CORES,
        "paper_ga": ga,
    }


def ratios(limit: float | None, trained: float | None, naive: float | None) -> dict[str, Any]:
    """training / limit, training / naive and the bound limit / naive, with the targets met;
    None wherever a side is missing."""

    def ratio(a: float | None, b: float | None) -> float | None:
        return None if a is None or b is None else a / b

    out: dict[str, Any] = {
        "ratio_limit": ratio(trained, limit),
        "ratio_naive": ratio(trained, naive),
        # the best training / naive any trainer could reach: one that ran at the physics limit
        "ratio_naive_bound": ratio(limit, naive),
    }
    targets = {"ratio_limit": TARGET_RATIO_LIMIT, "ratio_naive": TARGET_RATIO_NAIVE}
    out["targets_met"] = {
        key: None if out[key] is None else out[key] >= target for key, target in targets.items()
    }
    return out


def _si(x: float | None) -> str:
    if x is None:
        return "-"
    for scale, suffix in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if abs(x) >= scale:
            return f"{x / scale:.2f} {suffix}"
    return f"{x:.0f}"


def _ratio(x: float | None) -> str:
    return "-" if x is None else f"{x:.2f}"


def format_table(report: dict[str, Any]) -> str:
    """The bench table, then the bound limit / naive and what each game lacked."""
    m = report["machine"]
    lines = [
        f"machine: {m['cpu']}, {m['cores']} cores; mujoco {m['mujoco']}, numpy {m['numpy']}; "
        f"load average {m['load_average_before']} before, {m.get('load_average_after')} after",
        "physics steps per second; training and naive summed over the workers",
        "",
        f"{'game':10} {'batch':>5} {'workers':>7} {'limit':>10} {'training':>10} {'naive':>10} "
        f"{'train/limit':>11} {'paired':>6} {'train/naive':>11} {'paper GA CPU-h':>14} "
        f"{'wall, 64 cores':>14} {'Batch@period':>12} {'train/it':>8}",
    ]
    for name, g in report["games"].items():
        met = g["targets_met"]
        if g["ratio_limit"] is None:
            rl = f"{'-':>11}"
        else:
            ok_l = "ok" if met["ratio_limit"] else f"<{TARGET_RATIO_LIMIT}"
            rl = f"{g['ratio_limit']:>8.2f} {ok_l:>2}"
        if g["ratio_naive"] is None:
            rn = "-"
        else:
            ok_n = "ok" if met["ratio_naive"] else f"<{TARGET_RATIO_NAIVE:.0f}"
            rn = f"{g['ratio_naive']:.1f} {ok_n}"
        cpu_h = g["paper_ga_cpu_hours"]
        wall = g["paper_ga_wall_hours_64_cores"]
        lines.append(
            f"{name:10} {g['batch']:>5} {g['workers']:>7} {_si(g['limit_steps_per_s']):>10} "
            f"{_si(g['train_steps_per_s']):>10} {_si(g['naive_steps_per_s']):>10} "
            f"{rl} {_ratio(g.get('ratio_limit_paired')):>6} {rn:>11} "
            f"{'-' if cpu_h is None else f'{cpu_h:,.0f}':>14} "
            f"{'-' if wall is None else f'{wall:,.1f} h':>14} "
            f"{_si(g.get('batch_per_control_period')):>12} "
            f"{_ratio(g.get('ratio_batch_per_control_period')):>8}"
        )
    lines.append(
        "Batch@period: the scene on Batch at the trainer's size, one control period a call, one "
        "process per worker, over the limit's ~100 steps from the starts; train/it: training / "
        "that (the physics of a training's own states costs more or less than the scene's)"
    )
    lines.extend(_paired_lines(report))
    lines.extend(_kernel_lines(report))
    for name, g in report["games"].items():
        if g.get("ratio_naive_bound") is not None:
            lines.append(
                f"{name}: a trainer at the physics limit would be {g['ratio_naive_bound']:.1f}x "
                f"the naive baseline"
            )
    for name, g in report["games"].items():
        for why in g.get("missing", {}).values():
            lines.append(f"{name}: {why}")
    for name, why in report.get("skipped", {}).items():
        lines.append(f"{name:10} skipped: {why}")
    return "\n".join(lines)


def _paired_lines(report: dict[str, Any]) -> list[str]:
    """Each paired game's rounds: every round's training / limit, the limit windows' range."""
    lines = []
    for name, g in report["games"].items():
        pairs = g.get("paired")
        if not pairs:
            continue
        limits = pairs["limit_steps_per_s"]
        lines.append(
            f"{name}: paired, {pairs['rounds']} rounds: training / limit "
            f"{', '.join(f'{r:.2f}' for r in pairs['ratios'])} (median {pairs['median']:.2f});"
            f" the limit's windows {_si(min(limits))} to {_si(max(limits))}"
        )
    if lines:
        lines.insert(
            0,
            "paired: the median over rounds of a training / the limit windows just before and "
            "after it, on the same worker processes (one-thread Batch each)",
        )
    return lines


def _kernel_lines(report: dict[str, Any]) -> list[str]:
    """The kernels' compile cost, and each game's training by kernel backend when several
    were timed (every timing, in run order, with its training / limit)."""
    lines = []
    compiled = report.get("compile")
    if compiled:
        cold, warm = compiled["cold"], compiled["warm"]
        lines.append(
            f"kernels' first call in a fresh process: {cold['seconds']:.1f} s on an empty cache"
            f" (compiling), {warm['seconds']:.1f} s on a warm one (of which"
            f" {warm['import_seconds']:.1f} s importing); cache: {compiled['cache_dir']}"
        )
    for name, g in report["games"].items():
        timings = g.get("train_steps_per_s_by_kernels") or {}
        if len(timings) < 2:
            continue
        limit = g.get("limit_steps_per_s")
        parts = []
        for backend, rates in timings.items():
            shown = ", ".join(_si(r) + ("" if not limit else f" ({r / limit:.2f})") for r in rates)
            parts.append(f"{backend} {shown}")
        lines.append(f"{name}: training by kernels (training / limit): {'; '.join(parts)}")
    return lines
