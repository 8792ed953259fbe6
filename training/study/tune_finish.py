"""The end of a tune run: retrain the best genes in ``best/``, plot and render them.

``best/`` is an ordinary train folder. ``best/done.json`` is written last, so a kill during
this stage leaves a folder that ``tune --resume`` recognises and redoes (:func:`finished_best`).
"""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from training.games import get_game
from training.run.commands import train_run
from training.run.folder import write_json
from training.run.report import train_figures
from training.run.video import Options, render_test

BEST_DONE = "done.json"


def finish_tune(
    run_dir: Path,
    game_name: str,
    exp: Any,
    best_genes: dict[str, float],
    seed: int,
    media: Path | None = None,
) -> list[str]:
    """Train ``best_genes`` once more, plot a test game and render its video into ``best/``.

    With ``media`` the figures, the video and the GA plot are also copied to
    ``media/<game>/`` (the demo uses the repository's curated ``media/``).
    """
    game = get_game(game_name)
    best_dir = Path(run_dir) / "best"
    if best_dir.exists():
        shutil.rmtree(best_dir)
    one_run = dataclasses.replace(exp, train=dataclasses.replace(exp.train, runs=1))
    best = train_run(game, one_run, best_genes, seed, best_dir, show_progress=True)
    passed = best.summary()["passed"][0]
    test = int(np.argmax(passed)) if any(passed) else 0  # show a passed game when there is one
    written = train_figures(best, test, 0)
    actor = best.weights()["actor"]
    options = Options(size=(640, 480), fps=30, camera="angled")
    written.append(
        str(render_test(game, one_run, actor[0], test, best_dir / f"test_{test}.mp4", options).mp4)
    )
    if media is not None:
        target = Path(media) / game_name
        target.mkdir(parents=True, exist_ok=True)
        for file in [*written, str(Path(run_dir) / "fitness.png")]:
            if Path(file).exists():
                shutil.copy2(file, target / Path(file).name)
    write_json(best_dir / BEST_DONE, {"files": [Path(f).name for f in written], "test": test})
    return written


def finished_best(run_dir: Path) -> bool:
    """True when :func:`finish_tune` ran to its end: it writes ``best/done.json`` last."""
    return (Path(run_dir) / "best" / BEST_DONE).is_file()
