"""``reproduction.json``, its figures and ``reproduction.md``: the reproduction's document.

:func:`write_reproduction` reads the finished folders (:mod:`training.study.reproduce_analysis`)
into one JSON record: the data (``tune``, ``studies``, ``comparisons``, ``sweep``, ...) and the
document's ``sections``, each with its tables (raw cell values), figures and provenance (scale,
finish date, git commit, machine). The markdown is a plain rendering of ``sections``: every
number in it is a cell or a string of ``reproduction.json``, formatted by :func:`cell`. Figures
are drawn from the same record, atomically, into ``figures/``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from training.games import floor
from training.run.folder import RunFolder, atomic_write_text, write_json
from training.run.plots import new_figure, plot_ga_fitness, plot_histogram, save_figure
from training.study import reproduce as R
from training.study import reproduce_analysis as A

FIGURES = "figures"
VIDEO = "found_typical.mp4"
NOT_AVAILABLE = "not available"


def cell(value: Any) -> str:
    """How the document prints a table cell: floats to 4 decimals, None as a dash."""
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4f}"
    return str(value)


# --- the record ----------------------------------------------------------------------------------


def _study_record(rep: R.Reproduction, study: R.Study, stages: dict[str, Any]) -> dict[str, Any]:
    folder = RunFolder.open(R.study_dir(rep, study), kind="repeat")
    scores = A.study_scores(folder)
    stats = A.study_stats(folder)
    record: dict[str, Any] = {
        **study.to_json(),
        "folder": f"studies/{study.key}",
        "stats": stats,
        "scores": scores,
        "histogram": A.histogram(scores, stats["n_tests"]),
        "wall_seconds": folder.summary().get("wall_seconds"),
        "provenance": stages.get(f"studies/{study.key}"),
    }
    if study.role != "sweep":
        record["weights"] = A.agent_weights(rep.game, A.actors(folder))
        record["measures"] = A.game_measures(rep.game, folder)
        block = folder.summary().get("altruism")
        source = f"studies/{study.key}/summary.json"
        if not block:
            why = "the repeat study's summary.json carries no altruism block"
            record["altruism"] = {"available": False, "why": why}
        elif "unavailable" in block:
            record["altruism"] = {"available": False, "why": str(block["unavailable"])}
        else:
            record["altruism"] = {"available": True, "source": source, "values": block}
    return record


def _floor(rep: R.Reproduction, study: R.Study) -> dict[str, Any]:
    folder = RunFolder.open(R.study_dir(rep, study), kind="repeat")
    return floor(rep.game, folder.experiment, folder.run_actor(0)[None])


def build_record(rep: R.Reproduction, found: dict[str, float]) -> dict[str, Any]:
    """Everything the document says, read from the folders."""
    stages = rep.stages()
    tune = RunFolder.open(rep.path / "tune", kind="tune")
    summary, history = tune.summary(), tune.records()
    exp = tune.experiment
    planned = R.all_studies(rep, found)
    studies = R.unique(planned)
    records = {s.key: _study_record(rep, s, stages) for s in studies}
    by_variant = {
        (s.role, s.variant, s.extra.get("setting")): s.key
        for s in studies
        if s.role in ("found", "weights", "contrast", "ablation")
    }
    contrasts = R.game_contrasts(rep.game)

    def main_key(name: str) -> str:
        return (
            by_variant[("found", name, None)]
            if name == R.FOUND
            else by_variant[("contrast", name, None)]
        )

    comparisons = []
    for a, b in contrasts.pairs:
        ka, kb = main_key(a), main_key(b)
        comparisons.append(
            {
                "a": ka,
                "b": kb,
                "a_label": records[ka]["label"],
                "b_label": records[kb]["label"],
                "scale": rep.scale,
                **A.comparison(_repeat(rep, ka), _repeat(rep, kb)),
            }
        )
    sweep_studies = [s for s in studies if s.role == "sweep"]
    sweep: dict[str, Any] = {
        "scale": rep.plan.sweep_scale,
        "runs_per_point": rep.plan.sweep_runs,
        "values": list(R.SWEEP_VALUES),
        "genes": {},
        "floor": _floor(rep, sweep_studies[0]) if sweep_studies else None,
    }
    for s in sweep_studies:
        st = records[s.key]["stats"]
        sweep["genes"].setdefault(s.extra["gene"], []).append(
            {
                "value": s.extra["value"],
                "study": s.key,
                "runs": st["runs"],
                "mean": st["mean"],
                "iqm": st["iqm"],
                "min": st["min"],
                "max": st["max"],
            }
        )
    found_key = by_variant[("found", R.FOUND, None)]
    return {
        "command": R.COMMAND,
        "format": R.FORMAT,
        "game": rep.game.name,
        "agents": list(rep.game.agents),
        "scale": rep.scale,
        "seed": rep.seed,
        "overrides": rep.overrides,
        "plan": {**R.PLANS[rep.scale].__dict__, "sweep_values": list(R.SWEEP_VALUES)},
        "provenance": {"sessions": _sessions(rep), "stages": stages},
        "tune": {
            "scale": rep.scale,
            "folder": "tune",
            "population": summary["population"],
            "iterations": summary["iterations"],
            "seed_extremes": bool(exp.ga.seed_extremes),
            "seed_members": [dict(m) for m in exp.ga.seed_members],
            "best_genes": found,
            "best_fitness": summary["best_fitness"],
            "best_evals": summary["best_evals"],
            "best_id": summary["best_id"],
            "per_iteration": [
                {
                    "iteration": r["iteration"],
                    "mean_fitness": r["mean_fitness"],
                    "max_fitness": r["max_fitness"],
                    "best_fitness": r["best"]["fitness"],
                    "best_id": r["best"]["id"],
                }
                for r in history
            ],
            "wall_seconds": summary["wall_seconds"],
            "provenance": stages.get("tune"),
        },
        "found": found_key,
        "found_floor": _floor(rep, studies[0]),
        "studies": records,
        "comparisons": comparisons,
        "sweep": sweep,
        "ablations": _ablations(rep, planned, records),
    }


def _repeat(rep: R.Reproduction, key: str) -> RunFolder:
    return RunFolder.open(rep.path / "studies" / key, kind="repeat")


def _sessions(rep: R.Reproduction) -> list[dict[str, Any]]:
    return list(json.loads((rep.path / R.PLAN_FILE).read_text()).get("sessions", []))


def _ablations(
    rep: R.Reproduction, studies: list[R.Study], records: dict[str, Any]
) -> list[dict[str, Any]]:
    """The documented deviations that could change a finding: measured where a switch exists."""
    contrasts = R.game_contrasts(rep.game)
    exp = rep.experiment(rep.plan.ablation_scale)
    out: list[dict[str, Any]] = []
    for ablation in R.ABLATIONS:
        entry: dict[str, Any] = {
            "name": ablation.name,
            "switch": ablation.switch,
            "scale": rep.plan.ablation_scale,
        }
        if contrasts.headline is None:
            why = "the game has no headline contrast"
            out.append({**entry, "status": NOT_AVAILABLE, "why": why})
            continue
        if not R._has_field(exp, ablation.switch):
            why = f"the {rep.game.name}'s learner has no {ablation.switch}: it does not deviate so"
            out.append({**entry, "status": "not applicable", "why": why})
            continue
        runs = [s for s in studies if s.role == "ablation" and s.extra["switch"] == ablation.switch]
        rows = []
        a_name, b_name = contrasts.headline
        for setting in dict.fromkeys(s.extra["setting"] for s in runs):
            side = [s for s in runs if s.extra["setting"] == setting]
            ka = next(s.key for s in side if s.variant == a_name)
            kb = next(s.key for s in side if s.variant == b_name)
            rows.append(
                {
                    "setting": setting,
                    "a": ka,
                    "b": kb,
                    "a_label": records[ka]["label"],
                    "b_label": records[kb]["label"],
                    **A.comparison(_repeat(rep, ka), _repeat(rep, kb)),
                }
            )
        total = exp.train.episodes
        out.append({**entry, "status": "run", "total_games_per_run": total, "rows": rows})
    return out


# --- figures -------------------------------------------------------------------------------------


def _save(fig: Figure, path: Path) -> str:
    """The PNG, written the project's way; the document links it by name."""
    save_figure(fig, path)
    return path.name


def plot_studies(data: dict[str, Any], keys: list[str], path: Path) -> str:
    """Every run's fitness of each study (dots), with its IQM (bar) and IQM CI (line)."""
    fig = new_figure((7.2, 4.2))
    ax = fig.add_subplot()
    rng = np.random.default_rng(0)  # jitter only; fixed so that the figure is reproducible
    for i, key in enumerate(keys):
        study = data["studies"][key]
        scores = np.asarray(study["scores"])
        ax.scatter(i + rng.uniform(-0.15, 0.15, scores.size), scores, s=12, alpha=0.6)
        st = study["stats"]
        ax.hlines(st["iqm"], i - 0.3, i + 0.3, color="black", lw=2)
        ax.vlines(i, st["iqm_ci95_low"], st["iqm_ci95_high"], color="black", lw=1)
    ax.set_xticks(range(len(keys)))
    ax.set_xticklabels([data["studies"][k]["label"] for k in keys], rotation=20, ha="right")
    ax.set_ylabel("fitness (fraction of test games passed)")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(f"{data['game']}: found genes and contrasts (scale {data['scale']})", fontsize=10)
    ax.grid(axis="y", alpha=0.3)
    return _save(fig, path)


def plot_sweep(data: dict[str, Any], path: Path) -> str:
    """Fitness against each discount gene (mean, min-max band, IQM), the floor dashed."""
    sweep = data["sweep"]
    values = sweep["values"]
    fig = new_figure()
    ax = fig.add_subplot()
    x = np.arange(len(values))  # evenly spaced: 0.9, 0.99 and 1 would overlap on a linear axis
    for gene, points in sweep["genes"].items():
        order = sorted(points, key=lambda p: p["value"])
        mean = [p["mean"] for p in order]
        line = ax.plot(x, mean, "o-", label=f"{gene} (mean)")[0]
        ax.fill_between(
            x,
            [p["min"] for p in order],
            [p["max"] for p in order],
            alpha=0.15,
            color=line.get_color(),
        )
        ax.plot(x, [p["iqm"] for p in order], "x", color=line.get_color())
    if sweep["floor"] is not None:
        ax.axhline(sweep["floor"]["fraction"], color="gray", ls="--", label="untrained floor")
    ax.set_xticks(x)
    ax.set_xticklabels([f"{v:g}" for v in values])
    ax.set_xlabel("discount value (other genes at the found values)")
    ax.set_ylabel("fitness (band: min-max, x: IQM)")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(
        f"{data['game']}: sweep, {sweep['runs_per_point']} run(s) a point (scale {sweep['scale']})",
        fontsize=10,
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def draw_figures(path: Path, data: dict[str, Any]) -> dict[str, str]:
    """Every figure of the document, from the record (and the tune's ``history.jsonl``)."""
    out = path / FIGURES
    out.mkdir(exist_ok=True)
    tune = RunFolder.open(path / "tune", kind="tune")
    found = data["studies"][data["found"]]
    files = {
        "ga": Path(plot_ga_fitness(tune.records(), out / "ga_fitness.png")).name,
        "histogram": Path(
            plot_histogram(
                found["scores"],
                found["stats"]["n_tests"],
                out / "found_histogram.png",
                f"{data['game']} found genes (scale {found['scale']})",
            )
        ).name,
    }
    keys = [data["found"]] + [k for k, s in data["studies"].items() if s["role"] == "contrast"]
    files["contrasts"] = plot_studies(data, keys, out / "contrasts.png")
    if data["sweep"]["genes"]:
        files["sweep"] = plot_sweep(data, out / "sweep.png")
    return {k: f"{FIGURES}/{v}" for k, v in files.items()}


def render_found(path: Path, data: dict[str, Any]) -> dict[str, Any] | None:
    """A video of the found genes' typical run (fitness nearest the median) on the test game
    ``render`` shows by default, beside every agent's selfish counterfactual where the game
    has one: what the numbers above look like. None for a game that cannot be rendered."""
    from training.run.video import Options, render_test, shown_by_default, study_run

    study = RunFolder.open(path / data["studies"][data["found"]]["folder"], kind="repeat")
    game = study.game
    spec = game.game_spec()
    if game.replay is None or spec is None:
        return None
    actor, run, passed, block = study_run(study, None)
    test = shown_by_default(passed, block)
    fitness = next(float(r["fitness"]) for r in study.records() if int(r["run"]) == run)
    beside = game.selfish is not None or spec.selfish is not None
    exp = study.experiment
    # long games play faster: 80 s episodes at 2x, the stag hunt's 30 s at 1x
    speed = float(max(1, math.ceil(float(exp.game.max_episode_seconds) / 40)))
    options = Options(size=(640, 360), fps=20, compare="selfish" if beside else None, speed=speed)
    written = render_test(game, exp, actor, test, path / FIGURES / VIDEO, options, run)
    return {
        "file": f"{FIGURES}/{VIDEO}",
        "run": run,
        "test": test,
        "fitness": fitness,
        "selfish_beside": beside,
        "speed": speed,
        "frames": written.frames,
    }


# --- sections ------------------------------------------------------------------------------------


def _video_text(video: dict[str, Any] | None) -> list[str]:
    if not video:
        return []
    beside = " beside every agent's selfish counterfactual" if video["selfish_beside"] else ""
    return [
        f"Video: [run {video['run']} on test game {video['test']}]({video['file']}), the run "
        f"whose fitness ({video['fitness']:.4f}) is nearest the median, learned{beside}, at "
        f"{video['speed']:g}x speed (`altruism-mj render STUDY --test {video['test']} "
        "--compare selfish`)."
    ]


def _provenance(*stages: dict[str, Any] | None) -> dict[str, Any]:
    """The scale(s), finish dates, commits and machines of the stages a section draws on."""
    known = [s for s in stages if s]
    if not known:
        return {"scale": []}
    dates = sorted(s["date"] for s in known)
    return {
        "scale": sorted({s["scale"] for s in known}),
        "date": dates[0] if len(set(dates)) == 1 else f"{dates[0]} to {dates[-1]}",
        "commit": sorted({s["commit"] for s in known}),
        "machine": sorted({s["machine"] for s in known}),
    }


def _stages_of(data: dict[str, Any], keys: list[str]) -> list[dict[str, Any] | None]:
    return [data["studies"][k]["provenance"] for k in keys]


STAT_COLUMNS = [
    ("runs", "runs"),
    ("mean", "mean"),
    ("mean 95 % CI low", "mean_ci95_low"),
    ("mean 95 % CI high", "mean_ci95_high"),
    ("median", "median"),
    ("IQM", "iqm"),
    ("IQM 95 % CI low", "iqm_ci95_low"),
    ("IQM 95 % CI high", "iqm_ci95_high"),
    ("IQR", "iqr"),
    ("min", "min"),
    ("5th percentile", "p05"),
    ("runs below 0.8", "below_0_8"),
]


def _stats_table(data: dict[str, Any], keys: list[str]) -> dict[str, Any]:
    rows = []
    for key in keys:
        study = data["studies"][key]
        rows.append([study["label"], study["scale"], *(study["stats"][k] for _, k in STAT_COLUMNS)])
    return {"columns": ["study", "scale", *(c for c, _ in STAT_COLUMNS)], "rows": rows}


def _comparison_table(rows: list[dict[str, Any]], first: str | None = None) -> dict[str, Any]:
    head = [first] if first else []
    columns = [*head, "A", "B", "P(A > B)", "IQM A", "IQM A CI low", "IQM A CI high"]
    columns += ["IQM B", "IQM B CI low", "IQM B CI high", "IQM CIs overlap", "runs A", "runs B"]
    body = []
    for c in rows:
        lead = [c[first]] if first else []
        body.append(
            [
                *lead,
                c["a_label"],
                c["b_label"],
                c["p_a_gt_b"],
                c["a_iqm"],
                c["a_iqm_ci95_low"],
                c["a_iqm_ci95_high"],
                c["b_iqm"],
                c["b_iqm_ci95_low"],
                c["b_iqm_ci95_high"],
                c["iqm_ci_overlap"],
                c["a_runs"],
                c["b_runs"],
            ]
        )
    return {"columns": columns, "rows": body}


def _measure_tables(data: dict[str, Any], keys: list[str]) -> list[dict[str, Any]]:
    """Each game's own measures of the test games, one row per study."""
    studies = [data["studies"][k] for k in keys]
    if data["game"] == "hallway":
        return [
            {
                "columns": [
                    "study",
                    "mean final gap (m)",
                    "median final gap (m)",
                    "games with a crossing",
                    "mean finish time (s)",
                    "passed",
                    "games",
                ],
                "rows": [
                    [
                        s["label"],
                        m["mean_final_gap_m"],
                        m["median_final_gap_m"],
                        m["crossed_fraction"],
                        m["mean_finish_time_s"],
                        m["passed_fraction"],
                        m["games"],
                    ]
                    for s in studies
                    for m in [s["measures"]]
                ],
            }
        ]
    if data["game"] == "stag_hunt":
        agents = data["agents"]
        columns = ["study"] + [f"{a} {g}" for a in agents for g in ("stag", "berries", "none")]
        rows = [
            [s["label"]]
            + [
                s["measures"]["goal_fraction"][a][g]
                for a in agents
                for g in ("stag", "berries", "none")
            ]
            for s in studies
        ]
        return [
            {
                "columns": [*columns, "games"],
                "rows": [[*r, s["measures"]["games"]] for r, s in zip(rows, studies, strict=True)],
            }
        ]
    if data["game"] == "room":
        first = {
            "columns": [
                "study",
                "crashed robots per game",
                "games with a crash",
                "robots out per game",
                "mean HLP weight",
                "games",
            ],
            "rows": [
                [
                    s["label"],
                    m["crashed_per_game"],
                    m["games_with_crash"],
                    m["exited_per_game"],
                    s["weights"]["mean"][0],
                    m["games"],
                ]
                for s in studies
                for m in [s["measures"]]
            ],
        }
        ranks = range(1, len(studies[0]["measures"]["waits_by_start_rank"]) + 1)
        second = {
            "columns": ["study"]
            + [f"waits, start rank {k}" for k in ranks]
            + [f"exit position, start rank {k}" for k in ranks],
            "rows": [
                [
                    s["label"],
                    *s["measures"]["waits_by_start_rank"],
                    *s["measures"]["exit_position_by_start_rank"],
                ]
                for s in studies
            ],
        }
        return [first, second]
    return []


def build_sections(data: dict[str, Any], figures: dict[str, str]) -> list[dict[str, Any]]:
    """The document, section by section: text, tables (raw cells), figures and provenance."""
    tune, found = data["tune"], data["studies"][data["found"]]
    sections: list[dict[str, Any]] = []
    seeding = []
    if tune["seed_extremes"]:
        seeding.append("the two extremes (every gene at its lower, then its upper bound)")
    seeding += [f"the member {m}" for m in tune["seed_members"]]
    seeded = "; ".join(seeding) if seeding else "nothing (every member uniform in range)"
    sections.append(
        {
            "title": "The GA's convergence",
            "provenance": _provenance(tune["provenance"]),
            "text": [
                f"Population {tune['population']}, {tune['iterations']} iterations, root seed "
                f"{data['seed']}; the initial population was seeded with {seeded}.",
            ],
            "figures": [{"file": figures["ga"], "caption": "mean and max fitness per iteration"}],
            "tables": [
                {
                    "columns": [
                        "iteration",
                        "mean fitness",
                        "max fitness",
                        "best so far",
                        "best member (iteration.member)",
                    ],
                    "rows": [
                        [
                            r["iteration"],
                            r["mean_fitness"],
                            r["max_fitness"],
                            r["best_fitness"],
                            r["best_id"],
                        ]
                        for r in tune["per_iteration"]
                    ],
                }
            ],
        }
    )
    sections.append(
        {
            "title": "The genes found",
            "provenance": _provenance(tune["provenance"]),
            "text": [],
            "figures": [],
            "tables": [
                {
                    "columns": ["gene", "value"],
                    "rows": [[g, v] for g, v in tune["best_genes"].items()],
                },
                {
                    "columns": [
                        "GA fitness estimate",
                        "trainings averaged",
                        "member (iteration.member)",
                    ],
                    "rows": [[tune["best_fitness"], tune["best_evals"], tune["best_id"]]],
                },
            ],
        }
    )
    fl = data["found_floor"]
    sections.append(
        {
            "title": "Repeat study of the found genes",
            "provenance": _provenance(found["provenance"]),
            "text": [
                f"IQR interpolation: {found['stats']['iqr_interpolation']}; IQM CI method: "
                f"{found['stats']['iqm_ci95_method']}.",
                *_video_text(data.get("video")),
            ],
            "figures": [{"file": figures["histogram"], "caption": "fitness histogram"}],
            "tables": [
                _stats_table(data, [data["found"]]),
                {
                    "columns": ["fitness", "runs"],
                    "rows": [
                        [k / found["stats"]["n_tests"], c]
                        for k, c in enumerate(found["histogram"])
                        if c
                    ],
                },
                {
                    "columns": ["untrained floor: test games passed", "of", "fraction"],
                    "rows": [[fl["passed"], fl["n_tests"], fl["fraction"]]],
                },
            ],
        }
    )
    weight_keys = [data["found"]] + [
        k for k, s in data["studies"].items() if s["role"] == "weights"
    ]
    columns = found["weights"]["columns"]
    kind = "HLP" if data["game"] != "hallway" else "actor"
    sections.append(
        {
            "title": "Mean actor weight per agent",
            "provenance": _provenance(*_stages_of(data, weight_keys)),
            "text": [
                f"Mean {kind} weight over the rules that learning touched, then mean and std "
                "over runs (the table of `altruism-mj report`)."
            ],
            "figures": [],
            "tables": [
                {
                    "columns": ["policies", "w", "runs"]
                    + [f"{c} {m}" for c in columns for m in ("mean", "std")],
                    "rows": [
                        [
                            data["studies"][k]["label"],
                            data["studies"][k]["genes"]["w"],
                            data["studies"][k]["stats"]["runs"],
                        ]
                        + [
                            data["studies"][k]["weights"][m][i]
                            for i in range(len(columns))
                            for m in ("mean", "std")
                        ]
                        for k in weight_keys
                    ],
                }
            ],
        }
    )
    sections.append(_altruism_section(data))
    contrast_keys = [data["found"]] + [
        k for k, s in data["studies"].items() if s["role"] == "contrast"
    ]
    sections.append(
        {
            "title": "The reference's contrasts",
            "provenance": _provenance(*_stages_of(data, contrast_keys)),
            "text": [
                "P(A > B) is the Mann-Whitney U of A against B over n_A n_B (ties count one "
                "half), the statistic of `altruism-mj compare`; every study trains run r from "
                "the same seed.",
                *_measure_text(data["game"]),
            ],
            "figures": [{"file": figures["contrasts"], "caption": "every run's fitness, IQM, CI"}],
            "tables": [
                _stats_table(data, contrast_keys),
                _comparison_table(data["comparisons"]),
                *_measure_tables(data, contrast_keys),
            ],
        }
    )
    sweep = data["sweep"]
    if sweep["genes"]:
        sweep_keys = [p["study"] for points in sweep["genes"].values() for p in points]
        rows = [
            [gene, p["value"], p["runs"], p["mean"], p["iqm"], p["min"], p["max"]]
            for gene, points in sweep["genes"].items()
            for p in sorted(points, key=lambda p: p["value"])
        ]
        sections.append(
            {
                "title": "Fitness against each discount gene",
                "provenance": _provenance(*_stages_of(data, sweep_keys)),
                "text": ["The other genes at the found values; the dashed line is the floor."],
                "figures": [{"file": figures["sweep"], "caption": "sweep of each discount gene"}],
                "tables": [
                    {
                        "columns": ["gene", "value", "runs", "mean", "IQM", "min", "max"],
                        "rows": rows,
                    },
                    {
                        "columns": ["untrained floor: test games passed", "of", "fraction"],
                        "rows": [
                            [
                                sweep["floor"]["passed"],
                                sweep["floor"]["n_tests"],
                                sweep["floor"]["fraction"],
                            ]
                        ],
                    },
                ],
            }
        )
    ablation_keys = [
        key
        for ab in data["ablations"]
        for row in ab.get("rows", [])
        for key in (row["a"], row["b"])
    ]
    tables, text = [], []
    for ab in data["ablations"]:
        if ab["status"] == "run":
            caption = (
                f"{ab['name']} (`{ab['switch']}`), measured on the headline contrast at equal "
                f"total games ({ab['total_games_per_run']} training games per run):"
            )
            tables.append({"caption": caption, **_comparison_table(ab["rows"], first="setting")})
        else:
            text.append(f"{ab['name']}: {ab['status']} ({ab['why']}).")
    sections.append(
        {
            "title": "Ablations of the documented deviations",
            "provenance": _provenance(*_stages_of(data, ablation_keys))
            if ablation_keys
            else {"scale": [data["plan"]["ablation_scale"]]},
            "text": text,
            "figures": [],
            "tables": tables,
        }
    )
    return sections


STATISTIC_COLUMNS = [
    ("runs", ("runs",)),
    ("mean", ("mean",)),
    ("mean 95 % CI low", ("mean_ci95", "low")),
    ("mean 95 % CI high", ("mean_ci95", "high")),
    ("median", ("median",)),
    ("IQM", ("iqm",)),
    ("IQM 95 % CI low", ("iqm_ci95", "low")),
    ("IQM 95 % CI high", ("iqm_ci95", "high")),
]


def _dig(block: Any, path: tuple[str, ...]) -> Any:
    for key in path:
        block = block.get(key) if isinstance(block, dict) else None
    return block


def _is_statistic(value: Any) -> bool:
    return isinstance(value, dict) and "runs" in value and "mean" in value


def _altruism_tables(block: dict[str, Any]) -> list[dict[str, Any]]:
    """The repeat summary's altruism block as tables: the measures over runs (a row each, an
    agent's share one row per agent), then the counts; what fits neither, as measure = value."""
    stats_rows, scalar_rows = [], []
    for name, value in block.items():
        if name == "definition":
            continue
        if _is_statistic(value):
            stats_rows.append([name, *(_dig(value, p) for _, p in STATISTIC_COLUMNS)])
        elif isinstance(value, dict) and value and all(_is_statistic(v) for v in value.values()):
            for sub, stat in value.items():
                stats_rows.append(
                    [f"{name}: {sub}", *(_dig(stat, p) for _, p in STATISTIC_COLUMNS)]
                )
        else:
            scalar_rows += [[k, v] for k, v in A.flat_scalars(value, name).items()]
    tables = []
    if stats_rows:
        columns = ["measure (over runs)", *(c for c, _ in STATISTIC_COLUMNS)]
        tables.append({"columns": columns, "rows": stats_rows})
    if scalar_rows:
        tables.append({"columns": ["measure", "value"], "rows": scalar_rows})
    return tables


def _altruism_section(data: dict[str, Any]) -> dict[str, Any]:
    """Who the altruist is and at what cost: the found study's block in full, and the main
    measures of every study that carries one (the repeat summaries' ``altruism`` blocks)."""
    found = data["studies"][data["found"]]
    alt = found["altruism"]
    keys = [k for k, s in data["studies"].items() if s["role"] in ("found", "weights", "contrast")]
    section: dict[str, Any] = {
        "title": "Altruism: who gives up what",
        "provenance": _provenance(*_stages_of(data, keys)),
        "figures": [],
    }
    if not alt["available"]:
        return {**section, "text": [f"{NOT_AVAILABLE}: {alt['why']}."], "tables": []}
    definition = alt["values"].get("definition")
    text = [f"Found genes: read from `{alt['source']}`."]
    if definition:
        text.append(f"Definitions: {definition}.")
    tables = _altruism_tables(alt["values"])
    agents = data["agents"]
    rows = []
    for key in keys:
        study = data["studies"][key]
        block = study["altruism"].get("values") if study["altruism"]["available"] else None
        if block is None:
            rows.append([study["label"], *([None] * (4 + len(agents)))])
            continue
        rows.append(
            [
                study["label"],
                _dig(block, ("runs_measured",)),
                _dig(block, ("altruism_rate", "mean")),
                *(_dig(block, ("share", a, "mean")) for a in agents),
                _dig(block, ("mean_cost_per_altruist_role", "mean")),
                _dig(block, ("mean_benefit_per_altruist_role", "mean")),
            ]
        )
    columns = ["study", "runs measured", "altruism rate (mean)"]
    columns += [f"{a}'s share of altruist roles (mean)" for a in agents]
    columns += ["cost per altruist role (mean)", "benefit per altruist role (mean)"]
    caption = "Every study's main measures (a dash: not measured, or nothing to measure):"
    tables.append({"caption": caption, "columns": columns, "rows": rows})
    return {**section, "text": text, "tables": tables}


def _measure_text(game: str) -> list[str]:
    if game == "hallway":
        return [
            "Final gap: |x_sharon - x_diana| at the end of the control step in which the first "
            "agent crossed (or at the time limit); finish time: that step's end, over the games "
            "with a crossing (control-period resolution). Both replayed from the saved weights."
        ]
    if game == "stag_hunt":
        return [
            "Goals: the fraction of test games (all runs) in which each agent committed to "
            "the stag, the berries or neither."
        ]
    if game == "room":
        return [
            "Robots are ranked by their start distance to the door (1 = nearest). Waits: the "
            "fraction of games in which the robot of that rank chose stop at least once; exit "
            "position: its mean place in the exit order (1 = first out), over the games it left."
        ]
    return []


# --- markdown ------------------------------------------------------------------------------------


def _provenance_line(p: dict[str, Any]) -> str:
    parts = [f"scale {', '.join(p['scale'])}"]
    if "date" in p:
        parts += [
            f"finished {p['date']}",
            f"commit {', '.join(p['commit'])}",
            f"machine {'; '.join(p['machine'])}",
        ]
    return "*" + " · ".join(parts) + "*"


def render_markdown(data: dict[str, Any]) -> str:
    lines = [
        f"# Reproduction of the {data['game']} study at scale {data['scale']}",
        "",
        f"Root seed {data['seed']}. Written by `altruism-mj reproduce`; every number below is "
        f"read from `{R.RESULT_JSON}` in this folder, which is read from the run folders "
        "beside it.",
        "",
        "| session started | commit | machine |",
        "|---|---|---|",
        *(
            f"| {s['date']} | {s['commit']} | {s['machine']} |"
            for s in data["provenance"]["sessions"]
        ),
        "",
    ]
    for number, section in enumerate(data["sections"], 1):
        lines += [f"## {number}. {section['title']}", "", _provenance_line(section["provenance"])]
        lines.append("")
        for paragraph in section["text"]:
            lines += [paragraph, ""]
        for figure in section["figures"]:
            lines += [f"![{figure['caption']}]({figure['file']})", ""]
        for table in section["tables"]:
            if table.get("caption"):
                lines += [table["caption"], ""]
            lines.append("| " + " | ".join(table["columns"]) + " |")
            lines.append("|" + "---|" * len(table["columns"]))
            lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in table["rows"]]
            lines.append("")
    return "\n".join(lines)


def write_reproduction(rep: R.Reproduction, found: dict[str, float]) -> Path:
    """``reproduction.json``, the figures, then ``reproduction.md`` (last: it marks the end)."""
    data = build_record(rep, found)
    figures = draw_figures(rep.path, data)
    data["figures"] = figures
    data["video"] = render_found(rep.path, data)
    data["sections"] = build_sections(data, figures)
    write_json(rep.path / R.RESULT_JSON, data)
    md = rep.path / R.RESULT_MD
    atomic_write_text(md, render_markdown(data) + "\n")
    return md


def headline(path: Path) -> str:
    """The end-of-command screen: genes, IQM and IQR, each comparison's P(A > B)."""
    data = json.loads((Path(path) / R.RESULT_JSON).read_text())
    found = data["studies"][data["found"]]["stats"]
    genes = ", ".join(f"{g} {v:.4g}" for g, v in data["tune"]["best_genes"].items())
    lines = [
        f"{data['game']} at scale {data['scale']}: found {genes}",
        f"  repeat: {found['runs']} runs, IQM {found['iqm']:.3f} "
        f"[{found['iqm_ci95_low']:.3f}, {found['iqm_ci95_high']:.3f}], IQR {found['iqr']:.3f}",
    ]
    lines += [
        f"  P({c['a_label']} > {c['b_label']}) = {c['p_a_gt_b']:.3f}" for c in data["comparisons"]
    ]
    return "\n".join(lines)
