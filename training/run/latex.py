"""``altruism-mj report DIR --latex``: the folder's tables as booktabs ``.tex`` files.

Each file is a complete document (``pdflatex table_ga.tex`` compiles it, with nothing but the
``booktabs`` package), and its ``table`` environment is what a paper pastes, with
``\\usepackage{booktabs}`` in its preamble. Every number is read from the folder's own files,
as the report's are: a GA (tune) folder gives its iterations and its best genes, a repeat
folder its statistics over runs and its altruism over runs, a train folder its genes and its
altruism measures.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from training.run.folder import RunFolder, atomic_write_text

_SPECIAL = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
    "±": r"$\pm$",
    "–": "--",
    "≤": r"$\leq$",
    "≥": r"$\geq$",
}


def escape(text: Any) -> str:
    """``text`` with LaTeX's special characters escaped (names like ``gamma_sharon``)."""
    return "".join(_SPECIAL.get(c, c) for c in str(text))


def _number(value: Any, digits: int = 4, signed: bool = False) -> str:
    if value is None:
        return "--"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if signed:  # in math mode, so that the sign is a minus, not a hyphen
        return "$0.000$" if abs(value) < 1e-9 else f"${value:+.3f}$"
    return f"{value:.{digits}f}"


def table(
    caption: str,
    label: str,
    header: Sequence[str],
    rows: Sequence[Sequence[str]],
    align: str,
    source: str,
) -> str:
    """A standalone document holding one booktabs table; cells are LaTeX already."""
    if len(align) != len(header) or any(len(r) != len(header) for r in rows):
        raise ValueError(f"table '{label}': every row needs {len(header)} cells")
    body = "\n".join("    " + " & ".join(r) + r" \\" for r in rows)
    return "\n".join(
        [
            f"% Written by altruism-mj report --latex from {source}.",
            "% Compiles on its own (pdflatex); in a paper, paste the table environment and add",
            "% \\usepackage{booktabs} to the preamble.",
            r"\documentclass{article}",
            r"\usepackage{booktabs}",
            r"\begin{document}",
            r"\begin{table}[htbp]",
            r"  \centering",
            f"  \\caption{{{caption}}}",
            f"  \\label{{{label}}}",
            f"  \\begin{{tabular}}{{{align}}}",
            r"    \toprule",
            "    " + " & ".join(header) + r" \\",
            r"    \midrule",
            body,
            r"    \bottomrule",
            r"  \end{tabular}",
            r"\end{table}",
            r"\end{document}",
            "",
        ]
    )


def _label(*parts: str) -> str:
    return "tab:" + "-".join(re.sub(r"[^A-Za-z0-9]+", "-", p).strip("-") for p in parts)


def genes_rows(folder: RunFolder, genes: dict[str, float]) -> list[list[str]]:
    """Each gene, and for a discount its value per learning step and its horizon."""
    discounts = folder.game.discounts(folder.experiment, genes) or {}
    rows = []
    for name, value in genes.items():
        d = discounts.get(name)
        if d is None:
            rows.append([escape(name), f"{value:.6g}", "--", "--"])
            continue
        horizon = d["horizon_seconds"]
        rows.append(
            [
                escape(name),
                f"{value:.6g} per {d['per_seconds']:g} s",
                f"{d['per_learning_step']:.6g} per {d['learning_step_seconds']:g} s",
                "none" if horizon is None else f"{horizon:.4g}",
            ]
        )
    return rows


_GENES_HEADER = ["Gene", "Value", "Per learning step", "Horizon (s)"]


def ga_tables(folder: RunFolder) -> dict[str, str]:
    summary, records = folder.summary(), folder.records()
    game, source = escape(summary["game"]), str(folder.path)
    rows = [
        [
            str(r["iteration"]),
            _number(r["mean_fitness"]),
            _number(r["max_fitness"]),
            _number(r["best"]["fitness"]),
        ]
        for r in records
    ]
    caption = (
        f"GA on \\texttt{{{game}}}: {summary['iterations']} iterations of "
        f"{summary['population']} members, seed {summary['seed']}; fitness is the fraction of "
        "test games passed."
    )
    out = {
        "table_ga.tex": table(
            caption,
            _label("ga", summary["game"]),
            ["Iteration", "Mean fitness", "Max fitness", "Best so far"],
            rows,
            "rrrr",
            source,
        )
    }
    best = folder.sub("best")
    genes = best.genes if best is not None else summary.get("best", {})
    if genes:
        out["table_ga_genes.tex"] = table(
            f"The GA's best genes on \\texttt{{{game}}} (best fitness "
            f"{summary['best_fitness']:.4f}, mean of {summary['best_evals']} training(s)).",
            _label("ga", summary["game"], "genes"),
            _GENES_HEADER,
            genes_rows(folder, genes),
            "lrrr",
            source,
        )
    return out


def _ci(ci: dict[str, Any]) -> str:
    return f"{_number(ci['low'])}--{_number(ci['high'])}"


def _statistic(stat: dict[str, Any], signed: bool = False) -> list[str]:
    """Mean, IQM, the bootstrap CI of the mean and the runs with a value, as cells."""
    if not stat or stat.get("mean") is None:
        return ["--", "--", "--", "0"]
    return [
        _number(stat["mean"], signed=signed),
        _number(stat["iqm"], signed=signed),
        _ci(stat["mean_ci95"]),
        str(stat["runs"]),
    ]


def repeat_tables(folder: RunFolder) -> dict[str, str]:
    summary = folder.summary()
    game, source = escape(summary["game"]), str(folder.path)
    mci, ici = summary["mean_ci95"], summary["iqm_ci95"]
    floor = summary.get("floor")
    rows = [
        ["Runs", str(summary["runs"])],
        ["Mean", f"{_number(summary['mean'])} (95\\,\\% CI {_ci(mci)}, {escape(mci['method'])})"],
        ["Median", _number(summary["median"])],
        ["IQM", f"{_number(summary['iqm'])} (95\\,\\% CI {_ci(ici)}, {escape(ici['method'])})"],
        [f"IQR ({escape(summary['iqr_interpolation'])})", _number(summary["iqr"])],
        ["Minimum", _number(summary["min"])],
        ["5th percentile", _number(summary["p05"])],
        ["Runs below 0.8", str(summary["below_0_8"])],
    ]
    if floor:
        rows.append(
            ["Floor (untrained)", f"{floor['passed']}/{floor['n_tests']} ({floor['fraction']:.4f})"]
        )
    caption = (
        f"Repeatability of \\texttt{{{game}}}: fitness of {summary['runs']} independent runs "
        f"(root seed {summary['seed']})."
    )
    out = {
        "table_repeat.tex": table(
            caption, _label("repeat", summary["game"]), ["Statistic", "Value"], rows, "ll", source
        ),
        "table_repeat_genes.tex": _genes_table(
            f"The genes of the repeat study of \\texttt{{{game}}}.",
            _label("repeat", summary["game"], "genes"),
            folder,
            summary["genes"],
            source,
        ),
    }
    block = summary.get("altruism")
    if block and "unavailable" not in block:
        stats = [
            ("Altruism rate", block["altruism_rate"], False),
            ("Mean cost per altruist role", block["mean_cost_per_altruist_role"], True),
            ("Mean benefit per altruist role", block["mean_benefit_per_altruist_role"], True),
            ("Mean cost over passed games", block["mean_cost_over_passed_games"], True),
            ("Mean benefit over passed games", block["mean_benefit_over_passed_games"], True),
            *(
                (f"Share of the altruist roles: {escape(a)}", s, False)
                for a, s in block["share"].items()
            ),
        ]
        out["table_repeat_altruism.tex"] = table(
            f"Altruism over the runs of \\texttt{{{game}}} (selfish counterfactual "
            f"\\texttt{{{escape(block['selfish_policy'])}}}); mean, interquartile mean and "
            "bootstrap 95\\,\\% CI of the mean over the runs with a value.",
            _label("repeat", summary["game"], "altruism"),
            ["Measure", "Mean", "IQM", "95\\,\\% CI", "Runs"],
            [[name, *_statistic(stat, signed)] for name, stat, signed in stats],
            "lrrrr",
            source,
        )
    return out


def _genes_table(caption: str, label: str, folder: RunFolder, genes: Any, source: str) -> str:
    """The genes of a run folder as a table (the train and the repeat tables share it)."""
    return table(caption, label, _GENES_HEADER, genes_rows(folder, genes), "lrrr", source)


def train_tables(folder: RunFolder) -> dict[str, str]:
    summary = folder.summary()
    game, source = escape(summary["game"]), str(folder.path)
    out = {
        "table_genes.tex": _genes_table(
            f"Genes of the training of \\texttt{{{game}}} (fitness {summary['fitness']:.4f} on "
            f"{summary['n_tests']} test games).",
            _label("train", summary["game"], "genes"),
            folder,
            summary["genes"],
            source,
        )
    }
    block = summary.get("altruism")
    if block and "unavailable" not in block:
        agents = block["agents"]
        passed = block["over_passed_games"]
        cost, benefit = passed.get("cost_by_agent") or {}, passed.get("benefit_by_agent") or {}
        share = block["share"]
        rows = [
            [
                escape(a),
                _number(share.get(a)),
                _number(cost.get(a), signed=True),
                _number(benefit.get(a), signed=True),
            ]
            for a in agents
        ]
        out["table_altruism.tex"] = table(
            f"Altruism of run {block['run']} of \\texttt{{{game}}}: {block['passed']} of "
            f"{block['n_tests']} test games passed, altruism rate "
            f"{_number(block['altruism_rate'])}; share of the altruist roles, and mean cost and "
            "benefit over the passed games (selfish counterfactual "
            f"\\texttt{{{escape(block['selfish_policy'])}}}).",
            _label("train", summary["game"], "altruism"),
            ["Agent", "Share of roles", "Mean cost", "Mean benefit"],
            rows,
            "lrrr",
            source,
        )
    return out


def write_latex(path: str | Path) -> list[Path]:
    """Write the folder's tables as ``table_*.tex`` beside its report; returns their paths."""
    folder = RunFolder.open(path)
    kind = folder.kind
    tables = {"tune": ga_tables, "repeat": repeat_tables}.get(kind, train_tables)(folder)
    written = []
    for name, text in tables.items():
        out = folder.path / name
        atomic_write_text(out, text)
        written.append(out)
    return written
