"""``altruism-mj report DIR``: a self-contained ``report.md`` for a train, tune or repeat folder.

Every number in the report is read from the folder's own files (``summary.json``,
``history.jsonl``, ``results.jsonl``, ``weights.npz``); figures are PNGs written beside it and
linked relatively, so the folder can be zipped and read anywhere. Two things are computed on
the spot: the altruism measures of a train folder written before they existed (marked as such),
and the **selfish contrast**, the same genes retrained with w = 1 (individual reward only; w = 0
when the study's w is 1), whose fitness, altruism and mean actor weights stand beside the
folder's own. Contrast run k trains from the seed of the folder's run k,
``SeedSequence(seed, spawn_key=(k,))``, so only w differs; its results are kept in
``contrast_w<W>.json`` and reused by the next report.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from altruism_mj.errors import RunFolderError
from training.games import GameLearning, measure_altruism, summary_measures
from training.learners.trained import fitness
from training.run.folder import RunFolder, atomic_write_text, read_json
from training.run.plots import figure_format as formatting
from training.run.plots import (
    plot_altruism,
    plot_ga_fitness,
    plot_histogram,
    plot_training_curve,
    vector_of,
)


def check_test(test: int, n_tests: int) -> None:
    if not 0 <= test < n_tests:
        raise RunFolderError(
            f"--test {test} is out of range: there are {n_tests} test games (0..{n_tests - 1})"
        )


def image(alt: str, rel: Path, figure: str | Path) -> list[str]:
    """The markdown of one figure: the PNG inline and, with ``report --format pdf|svg``, a link
    to its vector copy beside it."""
    name = Path(figure).name
    lines = [f"![{alt}]({(rel / name).as_posix()})", ""]
    vector = vector_of(figure)
    if vector is not None:
        lines += [f"Vector: [{vector.name}]({(rel / vector.name).as_posix()})", ""]
    return lines


def train_figures(folder: RunFolder, test: int, run: int) -> list[str]:
    """The game's figures of test game ``test`` played by run ``run``, and the training curve."""
    game, exp = folder.game, folder.experiment
    weights = folder.weights()
    rollout = game.evaluate(exp, weights["actor"][run : run + 1], record=True)
    check_test(test, rollout.passed.shape[1])
    written = game.report(exp, rollout, test, folder.path) if game.report else []
    if "success" in weights:
        curve = folder.path / "training_curve.png"
        written.append(plot_training_curve(weights["success"], curve, outcome=game.outcome))
    return written


def _fmt(value: Any) -> str:
    if value is None:
        return "–"
    if isinstance(value, float):
        return f"{value:.4f}"
    return str(value)


def _signed(value: Any) -> str:
    if value is None:
        return "–"
    return "0.000" if abs(value) < 1e-9 else f"{value:+.3f}"  # float noise of summed terms


def _ci(ci: dict[str, Any]) -> str:
    return f"95 % CI {_fmt(ci['low'])} – {_fmt(ci['high'])}, {ci['method']}"


def _genes_table(folder: RunFolder, genes: dict[str, float]) -> list[str]:
    """The genes, and for each discount its value per learning step and its horizon."""
    discounts = folder.game.discounts(folder.experiment, genes) or {}
    rows = ["| gene | value | per learning step | horizon (s) |", "|---|---|---|---|"]
    for name, value in genes.items():
        d = discounts.get(name)
        if d is None:
            rows.append(f"| {name} | {value:.6g} | | |")
        else:
            per = f"{d['per_learning_step']:.6g} per {d['learning_step_seconds']:g} s"
            stated = f"{value:.6g} per {d['per_seconds']:g} s"
            horizon = d["horizon_seconds"]
            shown = "none (no discount)" if horizon is None else f"{horizon:.4g}"
            rows.append(f"| {name} | {stated} | {per} | {shown} |")
    return rows


def mean_actor_weights(actor: np.ndarray) -> np.ndarray:
    """(runs, learners) mean weight over the rules that learning touched (weights start at 0).

    Most of the K^n rules are never visited; averaging them in would only measure coverage. An
    actor with one learner per run, (runs, n_rules) like the room's shared HLP, gives one column.
    """
    actor = np.asarray(actor)
    weights = actor.reshape(actor.shape[0], 1 if actor.ndim == 2 else actor.shape[1], -1)
    touched = weights != 0
    return np.where(touched, weights, 0.0).sum(axis=2) / np.maximum(touched.sum(axis=2), 1)


def _learner_names(game: GameLearning, learners: int) -> tuple[str, ...]:
    if learners == len(game.agents):
        return tuple(game.agents)
    return ("shared HLP",) if learners == 1 else tuple(f"learner {k}" for k in range(learners))


# --- the floor and the altruism block -----------------------------------------------------------


def _floor_text(record: dict[str, Any] | None) -> str:
    if not record:
        return "floor not measured (a folder from before the measure)"
    text = (
        f"floor {record['passed']}/{record['n_tests']} ({record['fraction']:.4f}): the test "
        f"games an untrained learner passes"
    )
    certified = record.get("certified")
    if certified is True:
        text += f"; test set v{record['test_version']} is certified for this experiment"
    elif certified is False:
        text += (
            f"; test set v{record['test_version']} is NOT certified for this experiment "
            "(read the fitness against the floor)"
        )
    return text


def _train_altruism(folder: RunFolder, summary: dict[str, Any]) -> tuple[dict, dict, bool]:
    """The folder's altruism block and floor; computed now (and flagged) for an older folder."""
    if "altruism" in summary and "floor" in summary:
        return summary["altruism"], summary["floor"], False
    run = int(summary.get("best_run", 0))
    w = summary.get("genes", {}).get("w")
    measures = summary_measures(folder.game, folder.experiment, folder.weights()["actor"], run, w)
    return measures["altruism"], measures["floor"], True


def _terms(values: dict[str, Any]) -> str:
    return ", ".join(f"{k} {_signed(v)}" for k, v in values.items()) or "–"


def altruism_tables(block: dict[str, Any]) -> list[str]:
    """The aggregates of one run's altruism block, then every test game's altruists, costs and
    benefits per agent (the split by term is in ``summary.json``)."""
    agents = block["agents"]
    roles, passed = block["over_altruist_roles"], block["over_passed_games"]
    share = ", ".join(f"{a} {_fmt(v)}" for a, v in block["share"].items())
    lines = [
        f"Selfish counterfactual: `{block['selfish_policy']}`. {block['definition']} "
        f"(tolerance {block['tolerance']:g}).",
        "",
        "| measure | value |",
        "|---|---|",
        f"| passed test games | {block['passed']} of {block['n_tests']} |",
        f"| passed games with an altruist | {block['games_with_altruist']} |",
        f"| altruism rate | {_fmt(block['altruism_rate'])} |",
        f"| altruist roles | {block['altruist_roles']} |",
        f"| share of the altruist roles | {share} |",
        f"| mean cost per altruist role | {_signed(roles['mean_cost'])} "
        f"({_terms(roles['mean_cost_terms'])}) |",
        f"| mean benefit per altruist role | {_signed(roles['mean_benefit'])} "
        f"({_terms(roles['mean_benefit_terms'])}) |",
        f"| mean cost over passed games and agents | {_signed(passed['mean_cost'])} "
        f"({_terms(passed['mean_cost_terms'])}) |",
        f"| mean benefit over passed games and agents | {_signed(passed['mean_benefit'])} "
        f"({_terms(passed['mean_benefit_terms'])}) |",
    ]
    for name in ("cost_by_agent", "benefit_by_agent"):
        if passed.get(name):
            values = ", ".join(f"{a} {_signed(v)}" for a, v in passed[name].items())
            lines.append(f"| mean {name.replace('_', ' ')} over passed games | {values} |")
    if block.get("per_run"):
        rates = ", ".join(_fmt(r["altruism_rate"]) for r in block["per_run"])
        lines.append(f"| altruism rate per run | {rates} |")
    lines += [
        "",
        "| test | passed | altruists | "
        + " | ".join(f"cost {a}" for a in agents)
        + " | "
        + " | ".join(f"benefit {a}" for a in agents)
        + " |",
        "|---|---|---|" + "---|" * (2 * len(agents)),
    ]
    for record in block["games"]:
        cells = [_signed(v) for v in record["cost"]] + [_signed(v) for v in record["benefit"]]
        altruists = ", ".join(record["altruists"]) or "–"
        verdict = "yes" if record["passed"] else "no"
        lines.append(f"| {record['test']} | {verdict} | {altruists} | " + " | ".join(cells) + " |")
    return lines


def _altruism_section(folder: RunFolder, rel: Path, block: dict, computed: bool) -> list[str]:
    lines = ["### Altruism: who gave up what in every test game", ""]
    if "unavailable" in block:
        return [*lines, f"Not measured: {block['unavailable']}.", ""]
    if computed:
        lines += [
            "*This folder's summary has no altruism block (it predates the measures): computed "
            "now from its weights; `altruism-mj evaluate DIR` adds it to `summary.json`.*",
            "",
        ]
    figure = plot_altruism(
        block, folder.path / "altruism.png", title=f"{folder.game.name}, run {block['run']}: "
    )
    lines += [
        f"Run {block['run']} (the best run) against every agent's selfish counterfactual.",
        "",
        *image("altruism: cost against benefit", rel, figure),
        *altruism_tables(block),
        "",
    ]
    return lines


# --- the selfish contrast -----------------------------------------------------------------------


def selfish_w(genes: dict[str, float]) -> float | None:
    """The w of the selfish contrast: 1 (individual reward only), or 0 when the study's is 1."""
    if "w" not in genes:
        return None
    return 0.0 if float(genes["w"]) == 1.0 else 1.0


def selfish_contrast(
    folder: RunFolder, genes: dict[str, float], seed: int, runs: int, w: float
) -> dict[str, Any]:
    """Train ``runs`` runs of ``genes`` with ``w`` (run k from the seed of the folder's run k),
    test and measure them; cached in the folder as ``contrast_w<W>.json``."""
    game, exp = folder.game, folder.experiment
    other = {**genes, "w": float(w)}
    key = {
        "genes": other,
        "runs": runs,
        "seeds": f"SeedSequence({seed}, spawn_key=(k,)) for k < {runs}",
        "episodes": int(exp.train.episodes),
    }
    name = f"contrast_w{w:g}.json"
    cached = folder.extra(name)
    if cached is not None and cached.get("key") == key:
        return cached
    clock = time.perf_counter()
    trained = game.train(exp, [other] * runs, np.random.SeedSequence(seed).spawn(runs))
    rollout = game.evaluate(exp, trained.actor)
    measured = measure_altruism(game, exp, trained.actor, w=[w] * runs)
    result: dict[str, Any] = {
        "key": key,
        "w": float(w),
        "fitness_per_run": [float(f) for f in fitness(rollout)],
        "actor_weights": mean_actor_weights(trained.actor).tolist(),
        "altruism_per_run": None
        if measured is None
        else [measured.aggregate(r) for r in range(runs)],
        "seconds": round(time.perf_counter() - clock, 3),
    }
    folder.write_extra(name, result)
    return result


def _mean(values: list[Any]) -> float | None:
    found = [v for v in values if v is not None]
    return float(np.mean(found)) if found else None


def _row(
    label: str, n: int, scores: list[float], aggregates: list[dict] | None, weights: np.ndarray
) -> list[str]:
    rates = [a.get("altruism_rate") for a in aggregates or []]
    costs = [a["over_altruist_roles"]["mean_cost"] for a in aggregates or []]
    benefits = [a["over_altruist_roles"]["mean_benefit"] for a in aggregates or []]
    cells = [f"{column.mean():.4f} ± {column.std():.4f}" for column in weights.T]
    return [
        f"| {label} | {n} | {np.mean(scores):.4f} | {_fmt(_mean(rates))} | "
        f"{_signed(_mean(costs))} | {_signed(_mean(benefits))} | " + " | ".join(cells) + " |"
    ]


def contrast_section(
    folder: RunFolder,
    genes: dict[str, float],
    seed: int,
    scores: list[float],
    aggregates: list[dict] | None,
    actors: np.ndarray,
    runs: int | None,
    w: float | None,
) -> list[str]:
    """The study's w against the selfish contrast: fitness, altruism and mean actor weights.

    ``scores``, ``aggregates`` (per-run altruism aggregates, None: not measured) and ``actors``
    are the folder's own runs; ``runs`` contrast runs are trained (None or 0: none).
    """
    game = folder.game
    weights = mean_actor_weights(actors)
    names = _learner_names(game, weights.shape[1])
    lines = [
        "### Mean actor weight per agent, and the selfish contrast",
        "",
        "The same genes retrained with only w changed: w = 1 pays each agent its individual "
        "reward only. Contrast run k trains from the seed of run k. Fitness and the altruism "
        "measures are means over runs (cost and benefit per altruist role); mean actor weight "
        "over the rules that learning touched, then mean ± std over runs.",
        "",
        "| policies | runs | fitness | altruism rate | mean cost | mean benefit | "
        + " | ".join(names)
        + " |",
        "|---|---|---|---|---|---|" + "---|" * len(names),
        *_row(f"w = {genes['w']:.3g} (this folder)", len(scores), scores, aggregates, weights),
    ]
    if runs and w is not None:
        result = selfish_contrast(folder, genes, seed, runs, w)
        lines += _row(
            f"w = {w:.3g} (the same genes, {runs} run(s))",
            runs,
            result["fitness_per_run"],
            result["altruism_per_run"],
            np.asarray(result["actor_weights"]),
        )
        lines += ["", f"(contrast trained in {result['seconds']:.1f} s, kept in "
                  f"`contrast_w{w:g}.json`)"]  # fmt: skip
    return [*lines, ""]


# --- the sections -------------------------------------------------------------------------------


def _train_section(
    folder: RunFolder, rel: Path, test: int, contrast: float | None, contrast_runs: int | None
) -> list[str]:
    summary = folder.summary()
    run = int(summary.get("best_run", 0))
    figures = train_figures(folder, test, run)
    block, floor_record, computed = _train_altruism(folder, summary)
    lines = [
        f"Game `{folder.game.name}`, seed {folder.seed}, {summary['runs']} run(s) of "
        f"{summary['episodes']} episodes; fitness {summary['fitness']:.4f} "
        f"on {summary['n_tests']} test games ({_floor_text(floor_record)}; "
        f"{summary['wall_seconds']:.1f} s, {summary['env_steps_per_second']:.0f} env-steps/s).",
        "",
        *_genes_table(folder, summary["genes"]),
        "",
    ]
    for figure in figures:
        lines += image(Path(figure).name, rel, figure)
    for video in sorted(folder.path.glob("*.mp4")):
        link = f"[{video.name}]({(rel / video.name).as_posix()})"
        if "_selfish" in video.stem:
            lines += [f"Video of the learned policy beside its selfish counterfactual: {link}", ""]
        else:
            lines += [f"Video of a test game: {link}", ""]
    lines += _altruism_section(folder, rel, block, computed)
    if "w" in summary["genes"]:
        aggregates = None
        if "unavailable" not in block:
            aggregates = block.get("per_run") or [block]
        runs = summary["runs"] if contrast_runs is None else contrast_runs
        lines += contrast_section(
            folder,
            summary["genes"],
            folder.seed,
            summary["fitness_per_run"],
            aggregates,
            folder.weights()["actor"],
            runs,
            contrast,
        )
    return lines


def _tune_section(
    folder: RunFolder, test: int, contrast: float | None, contrast_runs: int | None
) -> list[str]:
    summary = folder.summary()
    records = folder.records()
    fitness_png = folder.path / "fitness.png"
    if records:  # drawn by the GA; again here, in the report's style and format
        plot_ga_fitness(records, fitness_png)
    lines = [
        f"## GA on `{summary['game']}`",
        "",
        f"{summary['iterations']} iterations of {summary['population']} members, "
        f"seed {summary['seed']}, {summary['wall_seconds']:.0f} s. "
        f"Best fitness {summary['best_fitness']:.4f} "
        f"(mean of {summary['best_evals']} training(s)).",
        "",
        *image("GA fitness per iteration", Path("."), fitness_png),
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
        *_genes_table(folder, summary["best"]),
        "",
    ]
    best = folder.sub("best")
    if best is not None:
        lines += [
            "### The best genes, retrained once",
            "",
            *_train_section(best, Path("best"), test, contrast, contrast_runs),
        ]
    return lines


def _statistic_cell(stat: dict[str, Any], signed: bool = False) -> str:
    if not stat or stat.get("mean") is None:
        return "– (no run had one)"
    show = _signed if signed else _fmt
    ci = stat["mean_ci95"]
    return (
        f"{show(stat['mean'])} (IQM {show(stat['iqm'])}, 95 % CI {show(ci['low'])} – "
        f"{show(ci['high'])}, {ci['method']}; {stat['runs']} runs)"
    )


def repeat_altruism_table(block: dict[str, Any] | None) -> list[str]:
    """The repeat summary's altruism block over runs, with its bootstrap CIs."""
    if not block:
        return ["The runs of this folder were recorded before the altruism measures.", ""]
    if "unavailable" in block:
        return [f"Not measured: {block['unavailable']}.", ""]
    pooled = ", ".join(f"{a} {_fmt(v)}" for a, v in block["share_pooled"].items())
    lines = [
        f"Over {block['runs_measured']} measured runs; selfish counterfactual "
        f"`{block['selfish_policy']}`. Mean over runs (IQM, bootstrap CI of the mean, as for "
        "the fitness); a run without a passed game or without an altruist has no value for "
        "that row.",
        "",
        "| measure | over runs |",
        "|---|---|",
        f"| altruism rate | {_statistic_cell(block['altruism_rate'])} |",
        f"| mean cost per altruist role | "
        f"{_statistic_cell(block['mean_cost_per_altruist_role'], True)} |",
        f"| mean benefit per altruist role | "
        f"{_statistic_cell(block['mean_benefit_per_altruist_role'], True)} |",
        f"| mean cost over passed games | "
        f"{_statistic_cell(block['mean_cost_over_passed_games'], True)} |",
        f"| mean benefit over passed games | "
        f"{_statistic_cell(block['mean_benefit_over_passed_games'], True)} |",
        *(
            f"| share of the altruist roles: {a} | {_statistic_cell(s)} |"
            for a, s in block["share"].items()
        ),
        f"| share pooled over runs ({block['altruist_roles']} roles) | {pooled} |",
        "",
    ]
    return lines


def _repeat_section(
    folder: RunFolder, test: int, contrast: float | None, contrast_runs: int | None
) -> list[str]:
    summary = folder.summary()
    records = sorted(folder.records(), key=lambda r: r["run"])
    histogram = folder.path / "histogram.png"
    if records:  # drawn by the study; again here, in the report's style and format
        scores = [r["fitness"] for r in records]
        plot_histogram(scores, summary["n_tests"], histogram, summary["game"])
    ci, mci = summary["iqm_ci95"], summary["mean_ci95"]
    floor_record = summary.get("floor")
    floor_cell = (
        f"{floor_record['passed']}/{floor_record['n_tests']} ({floor_record['fraction']:.4f})"
        if floor_record
        else "not measured"
    )
    lines = [
        f"## Repeatability of `{summary['game']}`",
        "",
        f"{summary['runs']} independent runs (root seed {summary['seed']}) of:",
        "",
        *_genes_table(folder, summary["genes"]),
        "",
        *image("fitness histogram", Path("."), histogram),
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
        f"| floor (untrained learner) | {floor_cell} |",
        f"| wall time | {summary['wall_seconds']:.0f} s |",
        "",
        f"Fitness is read against the {_floor_text(floor_record)}.",
        "",
        "### Altruism over runs",
        "",
        *repeat_altruism_table(summary.get("altruism")),
    ]
    lines += _weights_section(folder, summary, records, test, contrast, contrast_runs)
    return lines


def _weights_section(
    folder: RunFolder,
    summary: dict[str, Any],
    records: list[dict[str, Any]],
    test: int,
    contrast: float | None,
    contrast_runs: int | None,
) -> list[str]:
    """The median run's figures and altruism, and the contrast table of the study's w."""
    game, exp = folder.game, folder.experiment
    runs = [r["run"] for r in records if folder.run_weights_path(r["run"]).is_file()]
    if not runs:
        return []
    actors = np.stack([folder.run_actor(r) for r in runs])
    by_run = {r["run"]: r for r in records}
    blocks: list[dict[str, Any] | None] = [by_run[r].get("altruism") for r in runs]
    measured = [b for b in blocks if b and "unavailable" not in b]
    aggregates = measured if len(measured) == len(blocks) else None
    lines = contrast_section(
        folder,
        summary["genes"],
        summary["seed"],
        [by_run[r]["fitness"] for r in runs],
        aggregates,
        actors,
        4 if contrast_runs is None else contrast_runs,
        contrast,
    )
    fitness_of = {r["run"]: r["fitness"] for r in records}
    order = sorted(range(len(runs)), key=lambda i: (fitness_of[runs[i]], runs[i]))
    median = order[len(order) // 2]
    block = blocks[median]
    if block and "unavailable" not in block:
        figure = plot_altruism(
            {**block, "run": runs[median]},
            folder.path / "altruism.png",
            title=f"{game.name}, run {runs[median]} (median): ",
        )
        lines += [
            f"Altruism of run {runs[median]} (the median run):",
            "",
            *image("altruism: cost against benefit", Path("."), figure),
        ]
    if game.report is not None:
        rollout = game.evaluate(exp, actors[median : median + 1], record=True)
        figures = game.report(exp, rollout, test, folder.path)
        lines += [f"Test game {test} played by run {runs[median]} (the median run):", ""]
        for f in figures:
            lines += image(Path(f).name, Path("."), f)
    return lines


def shown_test(folder: RunFolder) -> int:
    """The test game a tune folder's ``best/`` stage plotted and rendered (0 if it names none)."""
    done = folder.path / "best" / "done.json"
    if not done.is_file():
        return 0
    record = read_json(done)
    if "test" in record:
        return int(record["test"])
    videos = [f for f in record.get("files", []) if f.startswith("test_") and f.endswith(".mp4")]
    return int(videos[0][5:-4]) if videos else 0  # folders from before "test" was recorded


def write_report(
    path: str | Path,
    test: int | None = None,
    contrast_w: float | None = None,
    contrast_runs: int | None = None,
    contrast: bool = True,
    figure_format: str = "png",
) -> Path:
    """Write ``report.md`` into the folder and return its path.

    ``contrast_w`` (default: :func:`selfish_w` of the genes) and ``contrast_runs`` (default:
    the folder's runs; 4 for a repeat study) set the selfish contrast; ``contrast=False`` or
    ``contrast_runs=0`` trains none (the table then holds the folder's own row only). ``test``
    None: test game 0, or for a tune folder the game its ``best/`` stage showed (a passed one).
    ``figure_format`` pdf or svg writes every figure in that vector format too, beside its PNG.
    """
    folder = RunFolder.open(path)
    kind = folder.kind
    if test is None:
        test = shown_test(folder) if kind == "tune" else 0
    if kind == "tune":
        best = folder.sub("best")
        genes = best.genes if best is not None else {}
    else:
        genes = folder.genes
    w = (contrast_w if contrast_w is not None else selfish_w(genes)) if contrast else None
    with formatting(figure_format):
        body = _body(folder, kind, test, w, contrast_runs)
    name = folder.path.name
    text = "\n".join([f"# altruism-mj report: {name}", "", f"Folder kind: {kind}.", "", *body])
    out = folder.path / "report.md"
    atomic_write_text(out, text + "\n")
    return out


def _body(
    folder: RunFolder, kind: str, test: int, w: float | None, contrast_runs: int | None
) -> list[str]:
    if kind == "train":
        body = ["## Training", "", *_train_section(folder, Path("."), test, w, contrast_runs)]
    elif kind == "tune":
        body = _tune_section(folder, test, w, contrast_runs)
    else:
        body = _repeat_section(folder, test, w, contrast_runs)
    return body
