"""``altruism-mj bench``: measure every registered game and print the table.

For each game: the physics limit of its bench scene, its trainer and its naive baseline, all
on the same machine in the same run, then the paper-scale projection. A part a game lacks (no
bench scene, no naive baseline, no paper config, a learning entry that cannot cross a process
boundary) is None in the JSON, ``-`` in the table and named under it: never a crash, never a
silent skip.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

from altruism_mj.errors import ConfigError
from training.bench.compile import compile_times
from training.bench.game import (
    NAIVE_PACKAGE,
    BenchGame,
    bench_game,
    default_experiment,
    read_experiment,
    shipped_config,
)
from training.bench.limit import physics_limit
from training.bench.paired import paired_ratios
from training.bench.report import (
    NO_PROJECTION,
    TARGET_RATIO_LIMIT,
    TARGET_RATIO_NAIVE,
    format_table,
    load_average,
    machine_info,
    projection,
    ratios,
)
from training.bench.workers import (
    GameUnreachable,
    batch_period_throughput,
    naive_throughput,
    training_throughput,
    unsendable,
)

Say = Callable[[str], None]


def with_kernels(exp: Any, kernels: str | None) -> Any:
    """``exp`` with ``learner.kernels`` set (unchanged when None or the learner has none)."""
    if kernels is None or not hasattr(exp.learner, "kernels"):
        return exp
    return replace(exp, learner=replace(exp.learner, kernels=kernels))


def bench_one(
    game: BenchGame,
    quick_config: str | None,
    paper_config: str | None,
    batch: int | None,
    seconds: float,
    workers: int,
    say: Say = print,
    kernels: list[str] | None = None,
    paired: int = 0,
) -> dict[str, Any]:
    """One game's row: limit, training, naive, ratios and projection; ``missing`` says why
    a part is None. With ``kernels``, the training is timed with each backend in turn; the
    first one is the row's training (its ratios and projection). With ``paired`` rounds, also
    training / limit from adjacent windows (:mod:`training.bench.paired`)."""
    name, missing = game.name, {}
    exp, quick_path = read_experiment(game, "quick", quick_config)
    if exp is None:
        exp = default_experiment(game)
        missing["config"] = (
            f"no {shipped_config(name, 'quick')}: benched at {type(exp).__name__}'s defaults"
        )
    backends: list[str | None] = [getattr(exp.learner, "kernels", None)]
    if kernels:
        backends = list(kernels)
    exp = with_kernels(exp, backends[0])
    batch = batch or exp.ga.members_per_batch
    limit = None
    if game.scene is None:
        missing["limit"] = f"no bench scene (altruism_mj.games.{name}.bench_scene): no limit"
    else:
        say(f"{name}: physics limit ({workers} threads) ...")
        limit = physics_limit(game.scene(exp.game), seconds, workers)
        n_envs = batch * getattr(exp.learner, "games_per_run", 1)  # the trainer's batch
        say(f"{name}: Batch of {n_envs}, a control period a call, on {workers} process(es) ...")
        try:
            period = batch_period_throughput(name, exp, n_envs, seconds / 2, workers)
            limit["batch_per_control_period"] = period["steps_per_s"]
        except GameUnreachable as exc:
            limit["batch_per_control_period"] = None
            missing["batch_per_control_period"] = f"Batch@period not measured: {exc}"
    trained: dict[str, Any] | None = None
    by_kernels: dict[str, list[float]] = {}  # every timing of each backend, in run order
    why = unsendable(exp)
    if why is not None:
        missing["training"] = f"training not measured: its experiment does not pickle ({why})"
    else:
        try:
            for backend in backends:
                say(f"{name}: training ({backend}), batch {batch} on {workers} process(es) ...")
                timed = training_throughput(
                    game.learning, with_kernels(exp, backend), batch, seconds, workers
                )
                trained = trained or timed
                by_kernels.setdefault(str(backend), []).append(timed["steps_per_s"])
        except GameUnreachable as exc:
            missing["training"] = f"training not measured: {exc}"
    pairs = None
    if paired:
        pairs = _paired(game, exp, batch, seconds, workers, paired, trained, missing, say)
    naive = None
    if game.naive is None:
        missing["naive"] = f"no naive baseline ({NAIVE_PACKAGE}.{name})"
    else:
        say(f"{name}: naive baseline on {workers} process(es) ...")
        naive = naive_throughput(game.naive, exp, seconds, workers)
    row: dict[str, Any] = {
        "config": quick_path,
        "batch": batch,
        "workers": workers,
        "timestep": exp.game.timestep,
        "substeps": exp.game.substeps,
        "limit_steps_per_s": limit["steps_per_s"] if limit else None,
        "limit_method": limit["method"] if limit else None,
        "limit_by_method": limit["by_method"] if limit else None,
        # the scene on Batch at the trainer's granularity (not part of the limit)
        "batch_per_control_period": limit["batch_per_control_period"] if limit else None,
        "train_steps_per_s": trained["steps_per_s"] if trained else None,
        "train_steps_per_s_per_worker": trained["per_worker"] if trained else None,
        "train_kernels": backends[0],
        "train_steps_per_s_by_kernels": by_kernels if trained else None,
        "train_episodes_per_run": trained["episodes_per_run"] if trained else None,
        "train_mean_episode_seconds": trained["episode_seconds"] if trained else None,
        "naive_steps_per_s": naive["steps_per_s"] if naive else None,
        "naive_steps_per_s_per_worker": naive["per_worker"] if naive else None,
    }
    row.update(ratios(row["limit_steps_per_s"], row["train_steps_per_s"], row["naive_steps_per_s"]))
    row["paired"] = pairs
    row["ratio_limit_paired"] = pairs["median"] if pairs else None
    row["targets_met"]["ratio_limit_paired"] = (
        None if pairs is None else pairs["median"] >= TARGET_RATIO_LIMIT
    )
    period = row["batch_per_control_period"]
    row["ratio_batch_per_control_period"] = (
        None if trained is None or not period else row["train_steps_per_s"] / period
    )
    row.update(NO_PROJECTION)
    if trained is not None:
        paper, paper_path = read_experiment(game, "paper", paper_config)
        paper = with_kernels(paper, backends[0]) if paper is not None else None
        if paper is None:
            missing["paper"] = f"no {shipped_config(name, 'paper')}: no paper-scale projection"
            say(f"{name}: no paper config; no projection")
        else:
            paper_batch = paper.ga.members_per_batch
            say(f"{name}: training at the paper config's physics, batch {paper_batch} ...")
            at_paper = training_throughput(game.learning, paper, paper_batch, seconds, workers)
            row.update(projection(paper, paper_path, at_paper, trained["episode_seconds"], workers))
    row["missing"] = missing
    return row


def _paired(
    game: BenchGame,
    exp: Any,
    batch: int,
    seconds: float,
    workers: int,
    rounds: int,
    trained: dict[str, Any] | None,
    missing: dict[str, str],
    say: Say,
) -> dict[str, Any] | None:
    """The paired rounds of ``game`` (None, with the reason in ``missing``, where its scene or
    its training is missing): trainings half as long as the main one, between limit windows
    of a quarter of ``seconds``."""
    if game.scene is None or trained is None:
        missing["paired"] = "paired rounds not measured: no bench scene or no training"
        return None
    say(f"{game.name}: {rounds} paired rounds of limit and training on {workers} process(es) ...")
    episodes = max(1, round(trained["episodes_per_run"] / 2))
    try:
        return paired_ratios(game.learning, exp, batch, episodes, seconds / 4, rounds, workers)
    except GameUnreachable as exc:
        missing["paired"] = f"paired rounds not measured: {exc}"
        return None


def run_bench(
    games: list[str] | None,
    batch: int | None,
    seconds: float,
    workers: int | None,
    configs: dict[str, str] | None = None,
    paper_configs: dict[str, str] | None = None,
    say: Say = print,
    kernels: list[str] | None = None,
    compile_time: bool = True,
    paired: int = 0,
) -> dict[str, Any]:
    """Bench ``games`` (default: every registered game) and return the report, with the
    kernels' first-call compile time (cold and warm cache; about 10 s to measure) unless
    ``compile_time`` is off."""
    from training.games import game_names

    known = game_names()
    names = games or known
    unknown = sorted(set(names) - set(known))
    if unknown:
        raise ConfigError(f"unknown game(s) {', '.join(unknown)} (known: {', '.join(known)})")
    configs, paper_configs = configs or {}, paper_configs or {}
    machine = machine_info()
    workers = workers or machine["cores"] or 1
    report: dict[str, Any] = {
        "machine": machine,
        "settings": {"seconds": seconds, "workers": workers, "batch": batch, "paired": paired},
        "targets": {"ratio_limit": TARGET_RATIO_LIMIT, "ratio_naive": TARGET_RATIO_NAIVE},
        "games": {},
        "skipped": {},  # kept for readers of older reports: every game is benched now
    }
    report["compile"] = None
    if compile_time:
        say("compile time of the kernels (cold cache, then warm) ...")
        report["compile"] = compile_times()
    for name in names:
        report["games"][name] = bench_one(
            bench_game(name),
            configs.get(name),
            paper_configs.get(name),
            batch,
            seconds,
            workers,
            say,
            kernels,
            paired,
        )
    machine["load_average_after"] = load_average()
    return report


def _paths(pairs: list[str], flag: str) -> dict[str, str]:
    out = {}
    for pair in pairs:
        game, sep, path = pair.partition("=")
        if not sep or not game or not path:
            raise ConfigError(f"{flag} takes GAME=PATH, got '{pair}'")
        out[game] = path
    return out


def bench_command(args: argparse.Namespace) -> int:
    if args.seconds <= 0:
        raise ConfigError(f"--seconds must be positive, got {args.seconds}")
    if args.batch is not None and args.batch < 1:
        raise ConfigError(f"--batch must be at least 1, got {args.batch}")
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers must be at least 1, got {args.workers}")
    paired = getattr(args, "paired", 0)
    if paired < 0:
        raise ConfigError(f"--paired must be 0 (off) or a number of rounds, got {paired}")
    report = run_bench(
        args.games,
        args.batch,
        args.seconds,
        args.workers,
        _paths(args.config, "--config"),
        _paths(args.paper_config, "--paper-config"),
        say=lambda s: print(s, file=sys.stderr, flush=True),
        kernels=getattr(args, "kernels", None),
        compile_time=getattr(args, "compile_time", True),
        paired=paired,
    )
    print(format_table(report))
    if args.json:
        from training.run.folder import write_json

        write_json(Path(args.json), report)
        print(f"wrote {args.json}")
    return 0
