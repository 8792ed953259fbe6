"""``altruism-mj report DIR``: a self-contained ``report.md`` for a train, tune or repeat folder.

Every number in the report is read from the folder's own files (``summary.json``,
``history.jsonl``, ``results.jsonl``, ``weights.npz``); figures are PNGs written beside it and
linked relatively, so the folder can be zipped and read anywhere.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from altruism_mj.errors import RunFolderError
from training.run.folder import atomic_write_text, read_json, read_jsonl, require_run_dir


def folder_kind(path: Path) -> str:
    config = read_json(path / "config.json")
    command = config.get("command", "train") if isinstance(config, dict) else None
    if command not in ("train", "tune", "repeat"):
        raise RunFolderError(f"{path}: unknown run folder kind {command!r}")
    return command


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4f}"
    return str(value)


def _ci(ci: dict[str, Any]) -> str:
    return f"95 % CI {_fmt(ci['low'])} – {_fmt(ci['high'])}, {ci['method']}"


def _genes_table(genes: dict[str, float]) -> list[str]:
    return ["| gene | value |", "|---|---|", *(f"| {k} | {v:.6g} |" for k, v in genes.items())]


def _weights_table(rows: list[tuple[str, np.ndarray]], agents: tuple[str, ...]) -> list[str]:
    """Mean actor weight per agent (rows: label, (runs, agents) mean weights)."""
    lines = ["| policies | " + " | ".join(agents) + " |", "|---|" + "---|" * len(agents)]
    for label, weights in rows:
        cells = [
            f"{weights[:, a].mean():.4f} ± {weights[:, a].std():.4f}" for a in range(len(agents))
        ]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return lines


def mean_actor_weights(actor: np.ndarray) -> np.ndarray:
    """(runs, agents) mean weight over the rules that learning touched (weights start at 0).

    Most of the K^n rules are never visited; averaging them in would only measure coverage.
    """
    weights = actor.reshape(actor.shape[0], actor.shape[1], -1)
    touched = weights != 0
    return np.where(touched, weights, 0.0).sum(axis=2) / np.maximum(touched.sum(axis=2), 1)


def _train_section(path: Path, rel: Path, test: int) -> list[str]:
    from training.run.commands import load_run, report_run

    run_path, game, exp, config = load_run(path)
    summary = read_json(run_path / "summary.json")
    run = int(summary.get("best_run", 0))
    figures = report_run(run_path, game, exp, test, run)
    lines = [
        f"Game `{game.name}`, seed {config['seed']}, {summary['runs']} run(s) of "
        f"{summary['episodes']} episodes; fitness {summary['fitness']:.4f} "
        f"on {summary['n_tests']} test games ({summary['wall_seconds']:.1f} s, "
        f"{summary['env_steps_per_second']:.0f} env-steps/s).",
        "",
        *_genes_table(summary["genes"]),
        "",
    ]
    for figure in figures:
        name = Path(figure).name
        lines += [f"![{name}]({(rel / name).as_posix()})", ""]
    for video in sorted(run_path.glob("*.mp4")):
        lines += [f"Video of a test game: [{video.name}]({(rel / video.name).as_posix()})", ""]
    return lines


def _tune_section(path: Path, test: int) -> list[str]:
    summary = read_json(path / "summary.json")
    records = read_jsonl(path / "history.jsonl")
    lines = [
        f"## GA on `{summary['game']}`",
        "",
        f"{summary['iterations']} iterations of {summary['population']} members, "
        f"seed {summary['seed']}, {summary['wall_seconds']:.0f} s. "
        f"Best fitness {summary['best_fitness']:.4f} "
        f"(mean of {summary['best_evals']} training(s)).",
        "",
        "![GA fitness per iteration](fitness.png)",
        "",
        "| iteration | mean fitness | max fitness | best so far |",
        "|---|---|---|---|",
        *(
            f"| {r['iteration']} | {r['mean_fitness']:.4f} | {r['max_fitness']:.4f} "
            f"| {r['best']['fitness']:.4f} |"
            for r in records
        ),
        "",
        "Best genes:",
        "",
        *_genes_table(summary["best"]),
        "",
    ]
    if (path / "best" / "config.json").is_file():
        lines += [
            "### The best genes, retrained once",
            "",
            *_train_section(path / "best", Path("best"), test),
        ]
    return lines


def _repeat_section(
    path: Path, test: int, contrast_w: float | None, contrast_runs: int
) -> list[str]:
    from training.run.plots import plot_histogram

    summary = read_json(path / "summary.json")
    config = read_json(path / "config.json")
    records = sorted(read_jsonl(path / "results.jsonl"), key=lambda r: r["run"])
    scores = [r["fitness"] for r in records]
    plot_histogram(
        scores,
        summary["n_tests"],
        path / "histogram.png",
        title=f"{summary['game']}: {len(scores)} runs",
    )
    ci, mci = summary["iqm_ci95"], summary["mean_ci95"]
    lines = [
        f"## Repeatability of `{summary['game']}`",
        "",
        f"{summary['runs']} independent runs (root seed {summary['seed']}) of:",
        "",
        *_genes_table(summary["genes"]),
        "",
        "![fitness histogram](histogram.png)",
        "",
        "| statistic | value |",
        "|---|---|",
        f"| runs | {summary['runs']} |",
        f"| mean | {_fmt(summary['mean'])} ({_ci(mci)}) |",
        f"| median | {_fmt(summary['median'])} |",
        f"| IQM (25 % trimmed mean) | {_fmt(summary['iqm'])} ({_ci(ci)}) |",
        f"| IQR ({summary['iqr_interpolation']}) | {_fmt(summary['iqr'])} |",
        f"| minimum | {_fmt(summary['min'])} |",
        f"| 5th percentile | {_fmt(summary['p05'])} |",
        f"| runs below 0.8 | {summary['below_0_8']} |",
        f"| wall time | {summary['wall_seconds']:.0f} s |",
        "",
    ]
    if (path / "weights").is_dir():
        lines += _weights_section(path, config, summary, records, test, contrast_w, contrast_runs)
    return lines


def _weights_section(
    path: Path,
    config: dict[str, Any],
    summary: dict[str, Any],
    records: list[dict[str, Any]],
    test: int,
    contrast_w: float | None,
    contrast_runs: int,
) -> list[str]:
    """Per-game figures of the median run and the actor-weight table under two values of w."""
    from altruism_mj.config import from_mapping
    from training.games import get_game
    from training.run.folder import load_arrays

    game = get_game(config["game"])
    exp = from_mapping(game.experiment, config["experiment"], str(path / "config.json"))
    runs = [r["run"] for r in records if (path / "weights" / f"run_{r['run']:04d}.npz").is_file()]
    if not runs:
        return []
    actors = np.stack([load_arrays(path / "weights" / f"run_{r:04d}.npz")["actor"] for r in runs])
    genes = summary["genes"]
    rows = [(f"w = {genes['w']:.3g} ({len(runs)} runs of this study)", mean_actor_weights(actors))]
    if contrast_w is not None:
        other = dict(genes, w=contrast_w)
        seeds = np.random.SeedSequence(summary["seed"], spawn_key=(10**6,)).spawn(contrast_runs)
        trained = game.train(exp, [other] * contrast_runs, seeds)
        label = f"w = {contrast_w:.3g} ({contrast_runs} contrast runs, other genes the same)"
        rows.append((label, mean_actor_weights(trained.actor)))
    lines = [
        "### Mean actor weight per agent",
        "",
        "Mean over the rules that learning touched, then mean ± std over runs.",
        "",
        *_weights_table(rows, game.agents),
        "",
    ]
    fitness = {r["run"]: r["fitness"] for r in records}
    order = sorted(range(len(runs)), key=lambda i: (fitness[runs[i]], runs[i]))
    median = order[len(order) // 2]
    if game.report is not None:
        rollout = game.evaluate(exp, actors[median : median + 1], record=True)
        figures = game.report(exp, rollout, test, path)
        lines += [f"Test game {test} played by run {runs[median]} (the median run):", ""]
        lines += [f"![{Path(f).name}]({Path(f).name})" for f in figures] + [""]
    return lines


def write_report(
    path: str | Path, test: int = 0, contrast_w: float | None = None, contrast_runs: int = 4
) -> Path:
    """Write ``report.md`` into the folder and return its path."""
    path = require_run_dir(path)
    kind = folder_kind(path)
    if kind == "train":
        body = ["## Training", "", *_train_section(path, Path("."), test)]
    elif kind == "tune":
        body = _tune_section(path, test)
    else:
        body = _repeat_section(path, test, contrast_w, contrast_runs)
    text = "\n".join([f"# altruism-mj report: {path.name}", "", f"Folder kind: {kind}.", "", *body])
    out = path / "report.md"
    atomic_write_text(out, text + "\n")
    return out
