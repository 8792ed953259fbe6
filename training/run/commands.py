"""The train, evaluate, render and report commands, and the end of a tune run.

Each works on a run folder: ``config.json`` (game, seed, resolved experiment),
``environment.json``, ``weights.npz`` (actor and critic per run and agent),
``summary.json`` and the figures and videos made from them.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import time
from pathlib import Path
from typing import Any

import numpy as np

from altruism_mj.config import from_mapping, to_dict
from altruism_mj.errors import RunFolderError
from training.config import load_experiment
from training.games import GameLearning, get_game
from training.run.folder import (
    environment_info,
    load_arrays,
    new_run_dir,
    read_json,
    require_run_dir,
    save_arrays,
    write_json,
)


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
    run_dir: Path,
    show_progress: bool = True,
) -> dict[str, Any]:
    """Train ``exp.train.runs`` seeds of ``genes`` as one batch, test them, write the run folder."""
    runs = exp.train.runs
    write_json(
        run_dir / "config.json",
        {"game": game.name, "seed": seed, "genes": genes, "experiment": to_dict(exp)},
    )
    write_json(run_dir / "environment.json", environment_info(seed))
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
    fitness = rollout.passed.mean(axis=1)
    save_arrays(
        run_dir / "weights.npz",
        actor=trained.actor,
        critic=trained.critic,
        together=trained.together,
    )
    best = int(np.argmax(fitness))
    summary = {
        "game": game.name,
        "fitness": float(fitness.mean()),
        "fitness_per_run": [float(f) for f in fitness],
        "best_run": best,
        "n_tests": int(rollout.passed.shape[1]),
        "passed": rollout.passed.astype(int).tolist(),
        "episodes": exp.train.episodes,
        "runs": runs,
        "genes": genes,
        "seed": seed,
        "wall_seconds": round(trained.wall_seconds + test_seconds, 3),
        "train_seconds": round(trained.wall_seconds, 3),
        "test_seconds": round(test_seconds, 3),
        "env_steps": int(trained.env_steps),
        "env_steps_per_second": round(trained.env_steps / trained.wall_seconds, 1),
        "test_version": exp.test_version,
    }
    write_json(run_dir / "summary.json", summary)
    return summary


def load_run(run_dir: str | Path) -> tuple[Path, GameLearning, Any, dict[str, Any]]:
    """The folder, game, experiment and config of a train run folder."""
    path = require_run_dir(run_dir)
    config = read_json(path / "config.json")
    if not isinstance(config, dict) or "game" not in config or "experiment" not in config:
        raise RunFolderError(f"{path / 'config.json'} is not an altruism-mj run config")
    game = get_game(config["game"])
    exp = from_mapping(game.experiment, config["experiment"], str(path / "config.json"))
    return path, game, exp, config


def _best_run(path: Path, requested: int | None, runs: int) -> int:
    if requested is not None:
        if not 0 <= requested < runs:
            raise RunFolderError(
                f"--run {requested} is out of range: the folder holds runs 0..{runs - 1}"
            )
        return requested
    summary_path = path / "summary.json"
    return int(read_json(summary_path).get("best_run", 0)) if summary_path.exists() else 0


def _check_test(test: int, n_tests: int) -> None:
    if not 0 <= test < n_tests:
        raise RunFolderError(
            f"--test {test} is out of range: there are {n_tests} test games (0..{n_tests - 1})"
        )


def _print_summary(summary: dict[str, Any], run_dir: Path) -> None:
    per_run = ", ".join(f"{f:.3f}" for f in summary["fitness_per_run"])
    print(
        f"{summary['game']}: fitness {summary['fitness']:.3f} (per run: {per_run}) "
        f"on {summary['n_tests']} test games\n"
        f"  {summary['runs']} run(s) x {summary['episodes']} episodes "
        f"in {summary['wall_seconds']:.1f} s, {summary['env_steps_per_second']:.0f} env-steps/s\n"
        f"  wrote {run_dir}"
    )


def train_command(args: argparse.Namespace) -> int:
    game = get_game(args.game)
    exp = load_experiment(game.experiment, args.config, args.overrides)
    game.check(exp)
    run_dir = new_run_dir(args.out, "train", game.name)
    seed = 0 if args.seed is None else args.seed
    summary = train_run(game, exp, hyper_genes(game, exp), seed, run_dir)
    _print_summary(summary, run_dir)
    return 0


def evaluate_command(args: argparse.Namespace) -> int:
    path, game, exp, _ = load_run(args.run_dir)
    weights = load_arrays(path / "weights.npz")
    rollout = game.evaluate(exp, weights["actor"])
    fitness = rollout.passed.mean(axis=1)
    result = {"fitness": float(fitness.mean()), "fitness_per_run": [float(f) for f in fitness]}
    saved = path / "summary.json"
    if saved.exists():
        recorded = read_json(saved).get("fitness_per_run")
        result["matches_summary"] = recorded == result["fitness_per_run"]
    print(json.dumps(result))
    return 0


def render_test(
    game: GameLearning,
    exp: Any,
    actor: np.ndarray,
    test: int,
    out: Path,
    camera: str,
    fps: int,
    size: tuple[int, int],
) -> Path:
    """Replay test game ``test`` with ``actor`` (2, n_rules) and write it as MP4."""
    from altruism_mj.render import render_frames, resample, write_mp4

    if game.replay is None:
        raise RunFolderError(f"game '{game.name}' cannot be rendered (it has no replay)")
    rollout = game.evaluate(exp, actor[None], record=True)
    _check_test(test, rollout.passed.shape[1])
    model, times, qpos = game.replay(exp, rollout, test)
    frames_q = resample(times, qpos, fps) if len(times) > 1 else qpos
    hold = np.tile(frames_q[-1:], (max(1, fps // 2), 1))  # half a second on the last frame
    frames_q = np.concatenate([frames_q, hold])
    frames = render_frames(model, frames_q, camera=camera, width=size[0], height=size[1])
    return write_mp4(frames, out, fps=fps)


def render_command(args: argparse.Namespace) -> int:
    path, game, exp, _ = load_run(args.run_dir)
    actor = load_arrays(path / "weights.npz")["actor"]
    run = _best_run(path, args.run, actor.shape[0])
    out = Path(args.out) if args.out else path / f"test_{args.test}.mp4"
    written = render_test(
        game, exp, actor[run], args.test, out, args.camera, args.fps, (args.width, args.height)
    )
    print(f"wrote {written}")
    return 0


def report_run(path: Path, game: GameLearning, exp: Any, test: int, run: int) -> list[str]:
    from training.games.hallway.figures import plot_training_curve

    weights = load_arrays(path / "weights.npz")
    rollout = game.evaluate(exp, weights["actor"][run : run + 1], record=True)
    _check_test(test, rollout.passed.shape[1])
    written = game.report(exp, rollout, test, path) if game.report else []
    if "together" in weights:
        curve = path / "training_curve.png"
        written.append(plot_training_curve(weights["together"], curve, outcome=game.outcome))
    return written


def report_command(args: argparse.Namespace) -> int:
    from training.run.report import folder_kind, write_report

    path = require_run_dir(args.run_dir)
    contrast = None
    if folder_kind(path) == "repeat" and not args.no_contrast:
        w = float(read_json(path / "config.json")["genes"]["w"])
        contrast = args.contrast_w if args.contrast_w is not None else (0.0 if w == 1.0 else 1.0)
    report = write_report(
        path, test=args.test, contrast_w=contrast, contrast_runs=args.contrast_runs
    )
    print(f"wrote {report}")
    return 0


def finish_tune(
    run_dir: Path,
    game_name: str,
    exp: Any,
    best_genes: dict[str, float],
    seed: int,
    media: Path | None = None,
) -> list[str]:
    """After a GA: train the best genes once more, plot its test game and render a video.

    Everything lands in ``run_dir/best``; with ``media`` the figures and the video are also
    copied to ``media/<game>/`` (the demo uses the repository's curated ``media/``).
    """
    game = get_game(game_name)
    best_dir = run_dir / "best"
    if best_dir.exists():
        shutil.rmtree(best_dir)
    best_dir.mkdir(parents=True)
    one_run = dataclasses.replace(exp, train=dataclasses.replace(exp.train, runs=1))
    summary = train_run(game, one_run, best_genes, seed, best_dir, show_progress=True)
    actor = load_arrays(best_dir / "weights.npz")["actor"]
    passed = summary["passed"][0]
    test = int(np.argmax(passed)) if any(passed) else 0  # show a passed game when there is one
    written = report_run(best_dir, game, one_run, test, 0)
    video = render_test(
        game, one_run, actor[0], test, best_dir / f"test_{test}.mp4", "angled", 30, (640, 480)
    )
    written.append(str(video))
    if media is not None:
        target = Path(media) / game_name
        target.mkdir(parents=True, exist_ok=True)
        for file in [*written, str(run_dir / "fitness.png")]:
            if Path(file).exists():
                shutil.copy2(file, target / Path(file).name)
    write_json(best_dir / BEST_DONE, {"files": [Path(f).name for f in written]})
    return written


BEST_DONE = "done.json"


def finished_best(run_dir: Path) -> bool:
    """True when ``finish_tune`` ran to its end: it writes ``best/done.json`` last."""
    return (Path(run_dir) / "best" / BEST_DONE).is_file()
