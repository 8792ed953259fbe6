"""The repeatability study (SPEC 4): train one set of genes N times with independent seeds.

Run r trains from ``SeedSequence(root, spawn_key=(r,))``, in fixed chunks of
``repeat.runs_per_batch`` consecutive runs, so results never depend on the executor or the
number of workers. Each finished chunk appends one line per run to ``results.jsonl`` (seed,
fitness, per-test outcomes, training time, and the run's ``altruism`` block: its altruists and
every agent's cost and benefit per test game, measured in the same worker as one batched play
per chunk); ``--resume`` keeps the complete lines, drops a torn last one and trains only the
runs that are missing. ``summary.json`` holds the statistics of :mod:`training.study.stats`,
computed from ``results.jsonl`` alone: those of the fitness, and (:func:`altruism_over_runs`)
those of the altruism measures over runs with the same bootstrap CIs; plus the ``floor`` (the
test games an untrained learner passes) of the study's experiment.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from altruism_mj.config import from_mapping, to_dict
from altruism_mj.errors import ConfigError, RunFolderError
from training.config import RepeatConfig, load_game_experiment
from training.games import GameLearning, floor, get_game, train_and_test
from training.run.folder import (
    RECORDS,
    RunFolder,
    append_jsonl,
    environment_info,
    read_json,
    save_arrays,
    write_json,
)
from training.run.plots import plot_histogram
from training.study.executors import Executor, make_executor
from training.study.stats import bootstrap_ci, iqm, summarize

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


def finished_tune(tune_dir: str | Path) -> RunFolder:
    """A tune folder whose GA has finished, so that its best genes can be repeated."""
    folder = RunFolder.open(tune_dir, kind="tune")
    if not folder.finished:
        raise RunFolderError(f"{folder.path}: the tune run has not finished (no summary.json)")
    return folder


def run_repeat(folder: RunFolder, executor: Executor, progress: bool = True) -> dict[str, Any]:
    """Train the runs that ``results.jsonl`` does not hold yet, then write ``summary.json``."""
    game, exp, genes, seed, run_dir = (
        folder.game,
        folder.experiment,
        folder.genes,
        folder.seed,
        folder.path,
    )
    cfg = repeat_config(exp)
    results_path = run_dir / RECORDS[COMMAND]
    done = {r["run"]: r for r in folder.records(repair=True)}
    todo = [r for r in range(cfg.runs) if r not in done]
    chunks = [todo[k : k + cfg.runs_per_batch] for k in range(0, len(todo), cfg.runs_per_batch)]
    tasks = [
        (game.name, exp, [genes] * len(c), [run_seed(seed, r) for r in c], True, True)
        for c in chunks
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
            save_arrays(folder.run_weights_path(run), actor=result.actor)
            record = {
                "run": run,
                "seed": {"entropy": seed, "spawn_key": [run]},
                "fitness": result.fitness,
                "passed": [int(p) for p in result.passed],
                "batch_seconds": round(result.batch_seconds, 3),
                "runs_in_batch": len(chunks[index]),
                "env_steps": result.env_steps,
                "altruism_seconds": round(result.altruism_seconds, 3),
                "altruism": result.altruism,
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
        "floor": floor(game, exp, folder.run_actor(records[0]["run"])[None]),
        "altruism": altruism_over_runs(records, game.agents, seed=seed),
        "wall_seconds": round(wall, 3),
        "expected_minutes": cfg.expected_minutes,
        "results": "results.jsonl",
    }
    plot_histogram(scores, n_tests, run_dir / "histogram.png", game.name)
    folder.write_summary(summary)  # last: its presence means the run is complete
    return summary


#: the per-run altruism numbers the summary gives statistics of: name -> path in the run's block
ALTRUISM_STATISTICS = {
    "altruism_rate": ("altruism_rate",),
    "mean_cost_per_altruist_role": ("over_altruist_roles", "mean_cost"),
    "mean_benefit_per_altruist_role": ("over_altruist_roles", "mean_benefit"),
    "mean_cost_over_passed_games": ("over_passed_games", "mean_cost"),
    "mean_benefit_over_passed_games": ("over_passed_games", "mean_benefit"),
}


def _statistic(values: list[float], seed: int) -> dict[str, Any]:
    """Mean, median and IQM of one measure over the runs that have it, with bootstrap CIs."""
    if not values:
        return {"runs": 0, "mean": None, "median": None, "iqm": None}
    x = np.asarray(values, dtype=np.float64)
    return {
        "runs": len(x),
        "mean": float(x.mean()),
        "median": float(np.median(x)),
        "iqm": iqm(x),
        "mean_ci95": bootstrap_ci(x, "mean", seed),
        "iqm_ci95": bootstrap_ci(x, "iqm", seed),
    }


def altruism_over_runs(
    records: list[dict[str, Any]], agents: tuple[str, ...], seed: int = 0
) -> dict[str, Any]:
    """The repeat summary's ``altruism`` block: each per-run measure over the runs, with the
    fitness's bootstrap CIs (:mod:`training.study.stats`), each agent's share of the altruist
    roles (per run, then over runs; and pooled), and how many runs had something to measure.

    A run with no passed test game has no altruism rate, and one without an altruist no mean
    cost per role: such runs are left out of that statistic (its ``runs`` says how many count).
    Runs recorded before the measures existed have no block and count in none.
    """
    blocks = [r["altruism"] for r in records if r.get("altruism")]
    measured = [b for b in blocks if "unavailable" not in b]
    if not measured:
        why = blocks[0]["unavailable"] if blocks else "no run recorded the altruism measures"
        return {"unavailable": why, "runs_measured": 0}

    def values(path: tuple[str, ...]) -> list[float]:
        found = []
        for block in measured:
            value: Any = block
            for key in path:
                value = value.get(key) if isinstance(value, dict) else None
            if value is not None:
                found.append(float(value))
        return found

    roles = dict.fromkeys(agents, 0)  # altruist roles in passed games, pooled over the runs
    for block in measured:
        for game in block["games"]:
            for agent in game["altruists"] if game["passed"] else ():
                roles[agent] += 1
    total = sum(roles.values())
    out: dict[str, Any] = {
        "runs_measured": len(measured),
        "runs": len(records),
        "selfish_policy": measured[0]["selfish_policy"],
        "definition": measured[0]["definition"],
        **{name: _statistic(values(path), seed) for name, path in ALTRUISM_STATISTICS.items()},
        "share": {a: _statistic(values(("share", a)), seed) for a in agents},
        "altruist_roles": total,
        "share_pooled": {a: (roles[a] / total if total else None) for a in agents},
        "games_with_altruist": sum(int(b["games_with_altruist"]) for b in measured),
        "passed": sum(int(b["passed"]) for b in measured),
    }
    return out


def _resume(args: argparse.Namespace) -> RunFolder:
    """The repeat folder to resume; a --set, --runs or --seed given must agree with it."""
    folder = RunFolder.open(args.resume, kind=COMMAND)
    folder.check_resume(args.game, args.seed)
    if args.overrides or args.runs is not None:
        folder.check_experiment(folder.experiment_with(args.overrides, runs=args.runs))
    return folder


def _new_study(args: argparse.Namespace) -> RunFolder:
    """A new repeat folder for ``--params`` genes or the best genes of a ``--from`` tune run."""
    if bool(args.from_dir) == bool(args.params):
        raise ConfigError("repeat needs exactly one of --from TUNE_DIR or --params k=v,...")
    game = get_game(args.game)
    if args.from_dir:
        tuned = finished_tune(args.from_dir)
        if tuned.game.name != game.name:
            raise RunFolderError(
                f"{args.from_dir}: a tune run of {tuned.game.name!r}, not {game.name!r}"
            )
        genes = tuned.genes
        if args.config:
            exp = load_game_experiment(game, args.config, args.overrides)
        else:
            exp = tuned.experiment_with(args.overrides)
    else:
        exp = load_game_experiment(game, args.config, args.overrides)
        genes = parse_params(args.params, game)
    if args.runs is not None:
        if args.runs < 1:
            raise ConfigError(f"--runs must be at least 1, got {args.runs}")
        data = to_dict(exp)
        data.setdefault("repeat", {})["runs"] = args.runs
        exp = from_mapping(game.experiment, data, "--runs")
    seed = 0 if args.seed is None else args.seed
    game.check(exp)
    info = environment_info(seed)
    info["seed_tree"] = {"training of run r": "SeedSequence(root, spawn_key=(r,))"}
    return RunFolder.create(args.out, COMMAND, game.name, seed, exp, genes=genes, environment=info)


def repeat_command(args: argparse.Namespace) -> int:
    if args.resume:
        folder = _resume(args)
        if folder.finished:
            print(f"repeat run already finished: {folder.path} (nothing to do)")
            return 0
    # the executor first: a cluster that refuses us (address, token, versions) leaves no folder
    with make_executor(args.executor, args.workers, args.address) as executor:
        if not args.resume:
            folder = _new_study(args)
        with folder.lock():
            summary = run_repeat(folder, executor)
    ci = summary["iqm_ci95"]
    print(
        f"{summary['game']}: {summary['runs']} runs of {summary['genes']}\n"
        f"  mean {summary['mean']:.3f}  median {summary['median']:.3f}  IQM {summary['iqm']:.3f} "
        f"[{ci['low']:.3f}, {ci['high']:.3f}]  IQR {summary['iqr']:.3f}\n"
        f"  min {summary['min']:.3f}  p05 {summary['p05']:.3f}  below 0.8: {summary['below_0_8']}\n"
        f"  {summary['wall_seconds']:.0f} s (config expects {summary['expected_minutes']:.0f} min)"
        f"; wrote {folder.path}"
    )
    return 0


def compare_command(args: argparse.Namespace) -> int:
    """Two repeat studies side by side: statistics, P(A > B) and whether the IQM CIs overlap."""
    from training.study.stats import compare

    scores, labels = [], []
    for path in (args.dir_a, args.dir_b):
        folder = RunFolder.open(path, kind=COMMAND)
        records = folder.records()
        if not records:
            raise RunFolderError(f"{folder.path}: no results yet")
        scores.append([r["fitness"] for r in sorted(records, key=lambda r: r["run"])])
        labels.append(folder.path.name)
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
