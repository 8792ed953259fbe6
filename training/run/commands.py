"""The train, evaluate, render and report commands.

Each works on a run folder (:class:`training.run.folder.RunFolder`): ``config.json`` (command,
game, seed, resolved experiment), ``environment.json``, ``weights.npz`` (actor and critic per
run and agent, and ``success`` per training episode), ``summary.json`` and the figures and
videos made from them. Tune's ending, which trains and renders into ``best/``, is
:mod:`training.study.tune_finish`.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from altruism_mj.errors import RunFolderError
from training.config import load_game_experiment
from training.games import GameLearning, get_game, summary_measures
from training.learners.trained import fitness
from training.run.folder import RunFolder
from training.run.report import write_report


def _progress_bar(total: int, desc: str):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="ep", mininterval=1.0, dynamic_ncols=True)


def hyper_genes(game: GameLearning, exp: Any) -> dict[str, float]:
    return {g: float(getattr(exp.hyper, g)) for g in game.genes}


def train_run(
    game: GameLearning,
    exp: Any,
    genes: dict[str, float],
    seed: int,
    run_dir: Path | None,
    show_progress: bool = True,
) -> RunFolder:
    """Train ``exp.train.runs`` seeds of ``genes`` as one batch, test them, write the run folder.

    ``run_dir`` must be empty or absent (None: a new ``runs/train-<game>-<time>``).
    """
    runs = exp.train.runs
    folder = RunFolder.create(run_dir, "train", game.name, seed, exp, genes=genes)
    seeds = np.random.SeedSequence(seed).spawn(runs)
    bar = _progress_bar(runs * exp.train.episodes, f"train {game.name}") if show_progress else None
    try:
        trained = game.train(exp, [genes] * runs, seeds, progress=bar.update if bar else None)
    finally:
        if bar is not None:
            bar.close()
    test_start = time.perf_counter()
    rollout = game.evaluate(exp, trained.actor)
    test_seconds = time.perf_counter() - test_start
    scores = fitness(rollout)
    folder.write_weights(actor=trained.actor, critic=trained.critic, success=trained.success)
    best_run = int(np.argmax(scores))
    measures = summary_measures(game, exp, trained.actor, best_run, genes.get("w"))
    summary = {
        "game": game.name,
        "fitness": float(scores.mean()),
        "fitness_per_run": [float(f) for f in scores],
        "best_run": best_run,
        "n_tests": int(rollout.passed.shape[1]),
        "passed": rollout.passed.astype(int).tolist(),
        "floor": measures["floor"],
        "episodes": exp.train.episodes,
        "runs": runs,
        "genes": genes,
        "discounts": game.discounts(exp, genes),
        "seed": seed,
        "wall_seconds": round(trained.wall_seconds + test_seconds, 3),
        "train_seconds": round(trained.wall_seconds, 3),
        "test_seconds": round(test_seconds, 3),
        "measure_seconds": measures["seconds"],
        "env_steps": int(trained.env_steps),
        "env_steps_per_second": round(trained.env_steps / trained.wall_seconds, 1),
        "test_version": exp.test_version,
        "altruism": measures["altruism"],
    }
    folder.write_summary(summary)  # last: its presence means the run is complete
    return folder


def altruism_line(block: dict[str, Any] | None) -> str:
    """One line of a summary's altruism block, for the end-of-command screen."""
    if not block:
        return "altruism: not measured (a folder from before the measures)"
    if "unavailable" in block:
        return f"altruism: not measured ({block['unavailable']})"
    rate = block["altruism_rate"]
    roles = block["over_altruist_roles"]
    share = ", ".join(
        f"{a} {v:.2f}" if v is not None else f"{a} -" for a, v in block["share"].items()
    )
    mean = (
        f"mean cost {roles['mean_cost']:+.3f}, benefit {roles['mean_benefit']:+.3f} per role"
        if roles["mean_cost"] is not None
        else "no altruist"
    )
    rate_text = "-" if rate is None else f"{rate:.3f}"
    return (
        f"altruism (run {block['run']}): rate {rate_text} over {block['passed']} passed games, "
        f"{mean}; share {share}"
    )


def floor_line(record: dict[str, Any] | None) -> str:
    if not record:
        return "floor: not measured"
    certified = {True: "certified for this experiment", False: "NOT certified for it"}
    tail = (
        f", test set v{record['test_version']} {certified[record['certified']]}"
        if (record.get("certified") is not None)
        else ""
    )
    return f"floor: {record['passed']}/{record['n_tests']} passed untrained{tail}"


def _print_summary(summary: dict[str, Any], run_dir: Path) -> None:
    per_run = ", ".join(f"{f:.3f}" for f in summary["fitness_per_run"])
    print(
        f"{summary['game']}: fitness {summary['fitness']:.3f} (per run: {per_run}) "
        f"on {summary['n_tests']} test games\n"
        f"  {floor_line(summary.get('floor'))}\n"
        f"  {altruism_line(summary.get('altruism'))}\n"
        f"  {summary['runs']} run(s) x {summary['episodes']} episodes "
        f"in {summary['wall_seconds']:.1f} s, {summary['env_steps_per_second']:.0f} env-steps/s\n"
        f"  wrote {run_dir}"
    )


def train_command(args: argparse.Namespace) -> int:
    game = get_game(args.game)
    exp = load_game_experiment(game, args.config, args.overrides)
    game.check(exp)
    seed = 0 if args.seed is None else args.seed
    folder = train_run(game, exp, hyper_genes(game, exp), seed, args.out)
    _print_summary(folder.summary(), folder.path)
    return 0


def evaluate_command(args: argparse.Namespace) -> int:
    """Recompute fitness, floor and altruism from the saved weights; a summary without the
    measures (a folder from before them) gets them added, every other key unchanged."""
    folder = RunFolder.open(args.run_dir, kind="train")
    game, exp = folder.game, folder.experiment
    actor = folder.weights()["actor"]
    rollout = game.evaluate(exp, actor)
    scores = fitness(rollout)
    result: dict[str, Any] = {
        "fitness": float(scores.mean()),
        "fitness_per_run": [float(f) for f in scores],
    }
    summary = folder.summary() if folder.finished else None
    run = int(summary.get("best_run", 0)) if summary else int(np.argmax(scores))
    w = summary["genes"].get("w") if summary and "genes" in summary else None
    measures = summary_measures(game, exp, actor, run, w)
    result["floor"] = measures["floor"]
    block = measures["altruism"]
    result["altruism"] = {k: v for k, v in block.items() if k not in ("games", "per_run")}
    if summary is not None:
        result["matches_summary"] = summary.get("fitness_per_run") == result["fitness_per_run"]
        if "altruism" in summary:
            result["altruism_matches_summary"] = _normal(summary["altruism"]) == _normal(block)
        else:
            folder.write_summary({**summary, "floor": measures["floor"], "altruism": block})
            result["added_to_summary"] = ["floor", "altruism"]
    same = {True: " (as in summary.json)", False: " (DIFFERS from summary.json)", None: ""}
    print(
        f"{game.name}: fitness {result['fitness']:.3f}{same[result.get('matches_summary')]}\n"
        f"  {floor_line(result['floor'])}\n  {altruism_line(block)}"
    )
    print(json.dumps(result))  # last: the machine-readable line
    return 0


def _normal(data: Any) -> Any:
    """``data`` as it reads back from JSON, so a fresh block compares with a saved one."""
    return json.loads(json.dumps(data))


def _train_run(folder: RunFolder, requested: int | None) -> tuple[np.ndarray, int, list, dict]:
    """A train folder's actor of the asked run (default: the best), its passed games and its
    altruism block (the summary's, when it is this run's)."""
    actor = folder.weights()["actor"]
    run = folder.best_run(requested, actor.shape[0])
    summary = folder.summary() if folder.finished else {}
    passed = summary.get("passed", [])
    block = summary.get("altruism") or {}
    mine = block if block.get("run") == run else {}
    return actor[run], run, passed[run] if run < len(passed) else [], mine


def render_command(args: argparse.Namespace) -> int:
    from altruism_mj.video import check_size, parse_size
    from training.run.video import Options, shown_by_default, study_run
    from training.run.video import render_test as render

    folder = RunFolder.open(args.run_dir)
    if folder.kind not in ("train", "repeat"):
        raise RunFolderError(
            f"{folder.path}: a {folder.kind} folder has no trained weights to render; "
            "give a train or repeat folder (a tune's best run is DIR/best)"
        )
    width, height = parse_size(args.size)
    width, height = args.width or width, args.height or height  # the old --width / --height
    check_size(width, height)
    if args.agent is not None and args.compare is None:
        raise RunFolderError("--agent needs --compare selfish (it names the selfish agent)")
    if args.also_learned is not None and args.compare is None:
        raise RunFolderError("--also-learned needs --compare selfish")
    if args.fps < 1 or args.fps > 240:
        raise RunFolderError(f"--fps {args.fps} is out of range (1..240)")
    pick = _train_run if folder.kind == "train" else study_run
    actor, run, passed, block = pick(folder, args.run)
    test = shown_by_default(passed, block) if args.test is None else args.test
    name = f"test_{test}"
    if args.compare:
        name += f"_{args.compare}" + (f"_{args.agent}" if args.agent else "")
    out = Path(args.out) if args.out else folder.path / f"{name}.mp4"
    if out.suffix.lower() != ".mp4":
        raise RunFolderError(f"--out {out} must end in .mp4 (--gif and --strip add the others)")
    gif = None if args.gif is None else Path(args.gif) if args.gif else out.with_suffix(".gif")
    learned = None
    if args.also_learned is not None:
        alone = out.with_name(f"test_{test}.mp4")
        learned = Path(args.also_learned) if args.also_learned else alone
    strip = None
    if args.strip is not None:
        strip = Path(args.strip) if args.strip else out.with_name(f"{out.stem}_frames.png")
    options = Options(
        size=(width, height),
        fps=args.fps,
        camera=args.camera,
        hud=args.hud,
        trails=args.trails,
        speed=args.speed,
        compare=args.compare,
        agent=args.agent,
        gif=gif,
        gif_width=args.gif_width,
        strip=strip,
        learned=learned,
    )
    written = render(folder.game, folder.experiment, actor, test, out, options, run)
    panels = 2 if args.compare else 1
    print(
        f"test game {test} of run {run}: {written.frames} frames at {args.fps} fps, "
        f"{panels * width}x{height}"
    )
    for path in (learned, written.mp4, written.gif, written.strip):
        if path is not None:
            print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
    return 0


def report_command(args: argparse.Namespace) -> int:
    """Write report.md; the selfish contrast (the same genes at w = 1) is trained unless
    ``--no-contrast`` (``--contrast-runs``: default the folder's runs, 4 for a repeat study).
    ``--format pdf|svg`` adds vector copies of the figures, ``--latex`` the tables as .tex."""
    report = write_report(
        args.run_dir,
        test=args.test,
        contrast_w=args.contrast_w,
        contrast_runs=args.contrast_runs,
        contrast=not args.no_contrast,
        figure_format=getattr(args, "format", "png"),
    )
    print(f"wrote {report}")
    if getattr(args, "latex", False):
        from training.run.latex import write_latex

        for table in write_latex(args.run_dir):
            print(f"wrote {table}")
    return 0
