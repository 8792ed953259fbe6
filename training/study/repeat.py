"""The repeatability study (SPEC 4): train one set of genes N times with independent seeds.

Run r trains from ``SeedSequence(root, spawn_key=(r,))``, in fixed chunks of
``repeat.runs_per_batch`` consecutive runs, so results never depend on the executor or the
number of workers. Each finished chunk appends one line per run to ``results.jsonl`` (seed,
fitness, per-test outcomes, training time); ``--resume`` keeps the complete lines, drops a torn
last one and trains only the runs that are missing. ``summary.json`` holds the statistics of
:mod:`training.study.stats`, computed from ``results.jsonl`` alone.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from altruism_mj.config import apply_overrides, from_mapping, to_dict
from altruism_mj.errors import ConfigError, RunFolderError
from training.config import RepeatConfig, load_experiment
from training.games import GameLearning, get_game, train_and_test
from training.run.folder import (
    RunLock,
    append_jsonl,
    environment_info,
    first_difference,
    new_run_dir,
    read_json,
    read_jsonl,
    require_run_dir,
    save_arrays,
    write_json,
)
from training.study.executors import Executor, make_executor
from training.study.stats import summarize

COMMAND = "repeat"


def run_seed(root: int, run: int) -> np.random.SeedSequence:
    return np.random.SeedSequence(root, spawn_key=(run,))


def repeat_config(exp: Any) -> RepeatConfig:
    return getattr(exp, "repeat", None) or RepeatConfig()


def parse_params(text: str, game: GameLearning) -> dict[str, float]:
    """``gamma_sharon=0.99,w=0.5,...`` -> genes; every gene of the game must be given."""
    genes: dict[str, float] = {}
    for part in filter(None, (p.strip() for p in text.split(","))):
        if "=" not in part:
            raise ConfigError(f"--params '{part}': expected name=value")
        name, raw = (s.strip() for s in part.split("=", 1))
        if name not in game.genes:
            raise ConfigError(f"--params: unknown gene '{name}' (genes: {', '.join(game.genes)})")
        try:
            genes[name] = float(raw)
        except ValueError:
            raise ConfigError(f"--params: '{name}' must be a number, got {raw!r}") from None
    missing = [g for g in game.genes if g not in genes]
    if missing:
        raise ConfigError(f"--params: missing gene(s) {', '.join(missing)}")
    return genes


def genes_from_tune(tune_dir: Path) -> tuple[str, dict[str, Any], dict[str, float]]:
    """(game, experiment dict, best genes) of a finished tune folder."""
    tune_dir = require_run_dir(tune_dir)
    config = read_json(tune_dir / "config.json")
    summary_path = tune_dir / "summary.json"
    if not summary_path.is_file():
        raise RunFolderError(f"{tune_dir}: the tune run has not finished (no summary.json)")
    summary = read_json(summary_path)
    if "best" not in summary:
        raise RunFolderError(f"{summary_path}: no 'best' genes")
    return config["game"], config["experiment"], {k: float(v) for k, v in summary["best"].items()}


def run_repeat(
    game: GameLearning,
    exp: Any,
    genes: dict[str, float],
    seed: int,
    run_dir: Path,
    executor: Executor,
    progress: bool = True,
) -> dict[str, Any]:
    """Train the runs that ``results.jsonl`` does not hold yet, then write ``summary.json``."""
    cfg = repeat_config(exp)
    results_path = run_dir / "results.jsonl"
    done = {r["run"]: r for r in read_jsonl(results_path, repair=True)}
    todo = [r for r in range(cfg.runs) if r not in done]
    chunks = [todo[k : k + cfg.runs_per_batch] for k in range(0, len(todo), cfg.runs_per_batch)]
    tasks = [
        (game.name, exp, [genes] * len(c), [run_seed(seed, r) for r in c], True) for c in chunks
    ]
    bar = tqdm(
        total=cfg.runs,
        initial=len(done),
        desc=f"repeat {game.name}",
        unit="run",
        disable=not progress,
    )
    start = time.perf_counter()

    def on_done(index: int, results: list[Any]) -> None:
        for run, result in zip(chunks[index], results, strict=True):
            save_arrays(run_dir / "weights" / f"run_{run:04d}.npz", actor=result.actor)
            record = {
                "run": run,
                "seed": {"entropy": seed, "spawn_key": [run]},
                "fitness": result.fitness,
                "passed": [int(p) for p in result.passed],
                "batch_seconds": round(result.batch_seconds, 3),
                "runs_in_batch": len(chunks[index]),
                "env_steps": result.env_steps,
            }
            append_jsonl(results_path, record)
            done[run] = record
        bar.update(len(results))
        fitness = [r["fitness"] for r in done.values()]
        bar.set_postfix(mean=f"{np.mean(fitness):.3f}")

    def describe(index: int, task: tuple[Any, ...]) -> str:
        return f"repeat runs {chunks[index]} (genes {genes}, root seed {seed})"

    try:
        if tasks:
            executor.map(train_and_test, tasks, on_done=on_done, describe=describe)
    finally:
        bar.close()
    records = [done[r] for r in range(cfg.runs)]
    previous = (
        float(read_json(run_dir / "progress.json").get("seconds", 0.0))
        if (run_dir / "progress.json").exists()
        else 0.0
    )
    wall = previous + time.perf_counter() - start
    write_json(run_dir / "progress.json", {"seconds": wall})
    scores = [r["fitness"] for r in records]
    n_tests = len(records[0]["passed"])
    summary = {
        "command": COMMAND,
        "game": game.name,
        "genes": genes,
        "seed": seed,
        **summarize(scores, seed=seed, n_tests=n_tests),
        "wall_seconds": round(wall, 3),
        "expected_minutes": cfg.expected_minutes,
        "results": "results.jsonl",
    }
    from training.run.plots import plot_histogram

    plot_histogram(
        scores, n_tests, run_dir / "histogram.png", title=f"{game.name}: {len(scores)} runs"
    )
    write_json(run_dir / "summary.json", summary)  # last: its presence means the run is complete
    return summary


def _resume(
    run_dir: Path, args: argparse.Namespace
) -> tuple[GameLearning, Any, dict[str, float], int]:
    run_dir = require_run_dir(run_dir)
    config = read_json(run_dir / "config.json")
    if config.get("command") != COMMAND:
        raise RunFolderError(f"{run_dir}: not a repeat run (command {config.get('command')!r})")
    game = get_game(config["game"])
    if args.game != game.name:
        raise RunFolderError(f"{run_dir}: run folder is for game {game.name!r}, not {args.game!r}")
    exp = from_mapping(game.experiment, config["experiment"], str(run_dir / "config.json"))
    if args.overrides or args.runs is not None:
        given = apply_overrides(config["experiment"], args.overrides)
        if args.runs is not None:
            given.setdefault("repeat", {})["runs"] = args.runs
        difference = first_difference(
            config["experiment"], to_dict(from_mapping(game.experiment, given, "--set"))
        )
        if difference is not None:
            raise RunFolderError(
                f"{run_dir}: config does not match the run folder's ({difference})"
            )
    if args.seed is not None and args.seed != config["seed"]:
        raise RunFolderError(f"{run_dir}: run folder has seed {config['seed']}, not {args.seed}")
    return game, exp, config["genes"], int(config["seed"])


def repeat_command(args: argparse.Namespace) -> int:
    if args.resume:
        run_dir = Path(args.resume)
        game, exp, genes, seed = _resume(run_dir, args)
        if (run_dir / "summary.json").is_file():
            print(f"repeat run already finished: {run_dir} (nothing to do)")
            return 0
    else:
        if bool(args.from_dir) == bool(args.params):
            raise ConfigError("repeat needs exactly one of --from TUNE_DIR or --params k=v,...")
        game = get_game(args.game)
        if args.from_dir:
            tuned_game, exp_data, genes = genes_from_tune(Path(args.from_dir))
            if tuned_game != game.name:
                raise RunFolderError(
                    f"{args.from_dir}: a tune run of {tuned_game!r}, not {game.name!r}"
                )
            if args.config:
                exp = load_experiment(game.experiment, args.config, args.overrides)
            else:
                exp = from_mapping(
                    game.experiment, apply_overrides(exp_data, args.overrides), args.from_dir
                )
        else:
            exp = load_experiment(game.experiment, args.config, args.overrides)
            genes = parse_params(args.params, game)
        if args.runs is not None:
            if args.runs < 1:
                raise ConfigError(f"--runs must be at least 1, got {args.runs}")
            data = to_dict(exp)
            data.setdefault("repeat", {})["runs"] = args.runs
            exp = from_mapping(game.experiment, data, "--runs")
        seed = 0 if args.seed is None else args.seed
        game.check(exp)
        run_dir = new_run_dir(args.out, COMMAND, game.name)
        config = {
            "command": COMMAND,
            "game": game.name,
            "seed": seed,
            "genes": genes,
            "experiment": to_dict(exp),
        }
        write_json(run_dir / "config.json", config)
        info = environment_info(seed)
        info["seed_tree"] = {"training of run r": "SeedSequence(root, spawn_key=(r,))"}
        write_json(run_dir / "environment.json", info)
    with RunLock(run_dir), make_executor(args.executor, args.workers, args.address) as executor:
        summary = run_repeat(game, exp, genes, seed, run_dir, executor)
    ci = summary["iqm_ci95"]
    print(
        f"{game.name}: {summary['runs']} runs of {genes}\n"
        f"  mean {summary['mean']:.3f}  median {summary['median']:.3f}  IQM {summary['iqm']:.3f} "
        f"[{ci['low']:.3f}, {ci['high']:.3f}]  IQR {summary['iqr']:.3f}\n"
        f"  min {summary['min']:.3f}  p05 {summary['p05']:.3f}  below 0.8: {summary['below_0_8']}\n"
        f"  {summary['wall_seconds']:.0f} s (config expects {summary['expected_minutes']:.0f} min)"
        f"; wrote {run_dir}"
    )
    return 0


def compare_command(args: argparse.Namespace) -> int:
    """Two repeat studies side by side: statistics, P(A > B) and whether the IQM CIs overlap."""
    from training.study.stats import compare

    scores, labels = [], []
    for folder in (args.dir_a, args.dir_b):
        path = require_run_dir(folder)
        if read_json(path / "config.json").get("command") != COMMAND:
            raise RunFolderError(f"{path}: not a repeat run folder")
        records = read_jsonl(path / "results.jsonl")
        if not records:
            raise RunFolderError(f"{path}: no results yet")
        scores.append([r["fitness"] for r in sorted(records, key=lambda r: r["run"])])
        labels.append(path.name)
    result = compare(scores[0], scores[1], seed=args.seed)
    a, b = result["a"], result["b"]
    rows = [("runs", "runs"), ("mean", "mean"), ("median", "median"), ("IQM", "iqm")]
    rows += [("IQR", "iqr"), ("min", "min"), ("5th percentile", "p05"), ("below 0.8", "below_0_8")]
    width = max(18, *(len(label) + 2 for label in labels))
    print(f"{'':<18}{labels[0]:>{width}}{labels[1]:>{width}}")
    for name, key in rows:
        print(f"{name:<18}{_cell(a[key]):>{width}}{_cell(b[key]):>{width}}")
    for name, key in (("IQM 95% CI", "iqm_ci95"), ("mean 95% CI", "mean_ci95")):
        cells = [f"[{s[key]['low']:.3f}, {s[key]['high']:.3f}]" for s in (a, b)]
        print(f"{name:<18}{cells[0]:>{width}}{cells[1]:>{width}}")
    p = result["probability_of_improvement"]
    overlap = "overlap" if result["iqm_ci_overlap"] else "do not overlap"
    print(f"P({labels[0]} > {labels[1]}) = {p:.3f} (Mann-Whitney); the IQM CIs {overlap}")
    return 0


def _cell(value: Any) -> str:
    return f"{value:.3f}" if isinstance(value, float) else str(value)
