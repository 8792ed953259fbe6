"""Every figure that is not one game's own: GA fitness, the repeat histogram, the training curve,
the altruism scatter and the frames strip.

A game's test-game figures live in ``training/games/<game>/figures.py`` and may call these.
Figures are drawn on their own ``Figure`` (no pyplot state, safe in worker processes) and
written atomically, so a kill never leaves half a PNG beside a finished run.
"""

from __future__ import annotations

import contextlib
import contextvars
import io
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import matplotlib
import matplotlib.style
import numpy as np
from cycler import cycler
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from altruism_mj.scene import AGENT_COLORS
from training.run.folder import atomic_write_bytes

SIZE = (6.4, 4.0)  # inches; with DPI the 768 x 480 of every generic figure
DPI = 120
#: vector formats a figure is also written in (``report --format``); PNG is always written
VECTOR_FORMATS = ("pdf", "svg")
#: lines that are not agents (means, runs, references) are drawn in neutral tones, so that a
#: colour always means an agent (``AGENT_COLORS``, the robots' colours in the videos)
NEUTRAL = ("#222222", "#7a7a7a", "#b0b0b0", "#4d4d4d", "#999999")

#: the one style of every figure. Figures are built on their own ``Figure`` objects, which read
#: rcParams as their artists are made, so the style is set once, here, for every producer.
STYLE: dict[str, Any] = {
    "font.family": "DejaVu Sans",
    "font.size": 9.0,
    "axes.titlesize": 9.5,
    "axes.labelsize": 9.0,
    "legend.fontsize": 8.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.grid": False,
    "grid.alpha": 0.3,
    "lines.linewidth": 1.8,
    "legend.frameon": False,
    "axes.prop_cycle": cycler(color=list(NEUTRAL)),
    "savefig.dpi": DPI,
    "pdf.fonttype": 42,  # TrueType in PDFs: the text stays text (journals ask for it)
    "svg.fonttype": "path",  # the same glyphs in every viewer
}
matplotlib.style.use(STYLE)

_FORMAT: contextvars.ContextVar[str] = contextvars.ContextVar("figure_format", default="png")


def agent_colour(index: int) -> tuple[float, float, float]:
    """Agent ``index``'s colour, the same in every figure and video."""
    r, g, b, _ = AGENT_COLORS[index % len(AGENT_COLORS)]
    return (r, g, b)


@contextlib.contextmanager
def figure_format(name: str) -> Iterator[None]:
    """Within the block, :func:`save_figure` also writes each figure as ``name`` (pdf, svg)."""
    if name not in ("png", *VECTOR_FORMATS):
        raise ValueError(f"unknown figure format '{name}' (png, pdf or svg)")
    token = _FORMAT.set(name)
    try:
        yield
    finally:
        _FORMAT.reset(token)


def vector_of(path: str | Path) -> Path | None:
    """The vector copy of a figure written in the current format, if it exists."""
    name = _FORMAT.get()
    if name == "png":
        return None
    vector = Path(path).with_suffix(f".{name}")
    return vector if vector.is_file() else None


def new_figure(size: tuple[float, float] = SIZE) -> Figure:
    """A figure of its own in the project's size and resolution (no pyplot state, so it is safe
    in worker processes); games' figure modules use it too."""
    fig = Figure(figsize=size, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, path: Path) -> str:
    """Write ``fig`` as a PNG atomically (a kill never leaves half a figure), and as PDF or SVG
    too inside :func:`figure_format`; returns the PNG's path. The vector files carry no date,
    so the same figure writes the same bytes."""
    path = Path(path)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=DPI)
    atomic_write_bytes(path, buffer.getvalue())
    name = _FORMAT.get()
    if name in VECTOR_FORMATS:
        vector = io.BytesIO()
        metadata = {"CreationDate": None} if name == "pdf" else {"Date": None}
        fig.savefig(vector, format=name, metadata=metadata)
        atomic_write_bytes(path.with_suffix(f".{name}"), vector.getvalue())
    return str(path)


def new_axes(size: tuple[float, float] = SIZE) -> tuple[Figure, Any]:
    """A figure with one axes, as :func:`new_figure`."""
    fig = new_figure(size)
    return fig, fig.add_subplot()


def played(rollout: Any, trace: str, run: int, test: int) -> tuple[np.ndarray, np.ndarray]:
    """The clock and one recorded trace of a test game, up to the frame after its last step."""
    end = int(rollout.steps[run, test]) + 1
    return rollout.time[:end], getattr(rollout, trace)[run, test][:end]


def save_field_figure(
    fig: Figure, ax: Any, path: Path, title: str, legend: dict[str, Any] | None = None
) -> str:
    """The common ending of a game's figure on its field: metre axes, grid, legend, PNG."""
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(**(legend or {}))
    return save_figure(fig, path)


def plot_ga_fitness(records: Sequence[dict[str, Any]], path: Path) -> str:
    """Mean and max fitness per GA iteration, and the best so far (from ``history.jsonl``)."""
    iterations = [r["iteration"] for r in records]
    fig = new_figure()
    ax = fig.add_subplot()
    ax.plot(iterations, [r["mean_fitness"] for r in records], "o-", color=NEUTRAL[1], label="mean")
    ax.plot(iterations, [r["max_fitness"] for r in records], "s-", color=NEUTRAL[0], label="max")
    best = [r["best"]["fitness"] for r in records]
    ax.plot(iterations, best, "--", color=NEUTRAL[0], lw=1, label="best so far")
    ax.set_xlabel("GA iteration")
    ax.set_ylabel("fitness (fraction of tests passed)")
    ax.set_ylim(-0.02, 1.02)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.grid(alpha=0.3)
    ax.legend()
    return save_figure(fig, path)


def plot_histogram(scores: Sequence[float], n_tests: int, path: Path, game: str) -> str:
    """The repeat study's fitness histogram, one bin per achievable score k / n_tests."""
    counts = np.bincount(np.rint(np.asarray(scores) * n_tests).astype(int), minlength=n_tests + 1)
    grid = np.arange(n_tests + 1) / n_tests
    fig = new_figure()
    ax = fig.add_subplot()
    ax.bar(grid, counts, width=0.9 / n_tests, color=NEUTRAL[1], edgecolor="black", linewidth=0.3)
    ax.set_xlabel(f"fitness (fraction of {n_tests} test games passed)")
    ax.set_ylabel("runs")
    ax.set_xlim(-0.5 / n_tests, 1 + 0.5 / n_tests)
    ax.set_title(f"{game}: {len(scores)} runs")
    ax.grid(axis="y", alpha=0.3)
    return save_figure(fig, path)


def plot_training_curve(success: np.ndarray, path: Path, outcome: str, window: int = 100) -> str:
    """Rate of the game's good outcome (``outcome`` labels it) over training, one line per run.

    ``success[r, k]`` is whether run r's training episode k ended well; the line is its moving
    mean over ``window`` episodes.
    """
    fig = new_figure()
    ax = fig.add_subplot()
    window = max(1, min(window, success.shape[1]))
    kernel = np.ones(window) / window
    shades = matplotlib.colormaps["Greys"](np.linspace(0.9, 0.45, max(success.shape[0], 1)))
    for r, row in enumerate(success.astype(float)):
        smooth = np.convolve(row, kernel, mode="valid")
        label = f"run {r}" if r < 8 else None
        x = np.arange(window, len(row) + 1)
        ax.plot(x, smooth, linewidth=1, color=shades[r], label=label)
    ax.set_xlabel("training episode")
    ax.set_ylabel(f"{outcome} (moving mean over {window})")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    if success.shape[0] <= 8:
        ax.legend()
    return save_figure(fig, path)


def plot_altruism(block: dict[str, Any], path: Path, title: str = "") -> str:
    """Cost against benefit of every agent in every test game (an ``altruism`` block's games).

    One point per test game and agent, in the agent's colour (``AGENT_COLORS``): filled where
    the game passed, hollow where it failed; a star marks an altruist (cost and benefit both
    above the tolerance, the shaded quadrant). Points on the axes gave nothing up or gave nobody
    anything.
    """
    agents = block["agents"]
    games = block["games"]
    cost = np.array([[np.nan if v is None else v for v in g["cost"]] for g in games])
    benefit = np.array([[np.nan if v is None else v for v in g["benefit"]] for g in games])
    passed = np.array([g["passed"] for g in games], dtype=bool)
    altruist = np.array([[a in g["altruists"] for a in agents] for g in games], dtype=bool)
    fig = new_figure((6.4, 5.0))
    ax = fig.add_subplot()
    finite = np.isfinite(cost) & np.isfinite(benefit)
    largest = np.abs(np.concatenate([cost[finite], benefit[finite]])).max(initial=0.0)
    span = max(1.0, float(largest))
    pad = 0.08 * span
    ax.fill_between([0.0, span + pad], 0.0, span + pad, color="0.85", alpha=0.5, lw=0)
    ax.axhline(0.0, color="0.4", lw=0.8)
    ax.axvline(0.0, color="0.4", lw=0.8)
    ax.text(0.98, 0.98, "altruism: cost > 0, benefit > 0", transform=ax.transAxes, ha="right",
            va="top", fontsize=8, color="0.3")  # fmt: skip
    for a, agent in enumerate(agents):
        colour = agent_colour(a)
        for mask, marker, size in ((~altruist[:, a], "o", 36), (altruist[:, a], "*", 140)):
            for ok, face in ((passed, colour), (~passed, "none")):
                pick = mask & ok
                if not pick.any():
                    continue
                ax.scatter(
                    cost[pick, a], benefit[pick, a], s=size, marker=marker, facecolors=face,
                    edgecolors=colour, linewidths=1.2, alpha=0.85,
                )  # fmt: skip
        ax.scatter([], [], s=36, marker="o", color=colour, label=agent)
    ax.scatter([], [], s=36, marker="o", facecolors="0.5", edgecolors="0.5", label="passed")
    ax.scatter([], [], s=36, marker="o", facecolors="none", edgecolors="0.5", label="failed")
    ax.scatter([], [], s=140, marker="*", color="0.5", label="altruist")
    ax.set_xlim(-span - pad, span + pad)
    ax.set_ylim(-span - pad, span + pad)
    ax.set_xlabel("cost to the agent: R_ind(selfish) - R_ind(actual)")
    ax.set_ylabel("benefit to the others: sum of R_ind(actual) - R_ind(selfish)")
    rate = block.get("altruism_rate")
    rate_text = "no passed game" if rate is None else f"altruism rate {rate:.3f}"
    ax.set_title(f"{title}{block['passed']}/{block['n_tests']} passed, {rate_text}", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left", ncol=2)
    return save_figure(fig, path)


def frames_strip(
    model: Any, times: np.ndarray, qpos: np.ndarray, path: Path, count: int = 4, camera: str = "top"
) -> str:
    """``count`` rendered frames evenly spaced over a recorded game, with their times (SPEC 5)."""
    from altruism_mj.render import render_frames

    picks = np.unique(np.linspace(0, len(times) - 1, count).round().astype(int))
    frames = render_frames(model, qpos[picks], camera=camera, width=480, height=360)
    fig = new_figure((3.2 * len(picks), 2.6))
    axes = fig.subplots(1, len(picks), squeeze=False)[0]
    for ax, frame, t in zip(axes, frames, times[picks], strict=True):
        ax.imshow(frame)
        ax.set_title(f"t = {t:.1f} s", fontsize=9)
        ax.axis("off")
    return save_figure(fig, path)
