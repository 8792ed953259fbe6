"""The learning side's CLI round trip for every registered game: train, evaluate, report and
render a tiny run from the smallest config the game ships."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from tests.conformance import GAMES, IDS, TINY, smallest_scale
from tests.conftest import run_cli


@pytest.mark.parametrize("game", GAMES, ids=IDS)
def test_the_cli_trains_evaluates_reports_and_renders_a_tiny_run(game, tmp_path):
    out = tmp_path / "run"
    smallest = smallest_scale(game)
    scale = ["--config", smallest] if smallest is not None else []
    tiny = [arg for pair in (("--set", s) for s in TINY) for arg in pair]
    done = run_cli("train", game.name, *scale, *tiny, "--seed", "3", "--out", str(out))
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["game"] == game.name and summary["runs"] == 2
    with np.load(out / "weights.npz") as weights:
        assert weights["actor"].shape[0] == 2 and np.isfinite(weights["actor"]).all()
        assert weights["success"].shape == (2, 12)
    evaluated = run_cli("evaluate", str(out))
    assert evaluated.returncode == 0, evaluated.stderr
    result = json.loads(evaluated.stdout.strip().splitlines()[-1])
    assert result["matches_summary"] is True and result["fitness"] == summary["fitness"]
    # One contrast run is enough to cover the selfish contrast; the folder has two.
    reported = run_cli("report", str(out), "--contrast-runs", "1")
    assert reported.returncode == 0, reported.stderr
    report = (out / "report.md").read_text()
    images = re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", report)
    assert images, "the report links no figure"
    for image in images:
        assert (out / image).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", image
    _check_render(game, out, tmp_path / "test_1.mp4")


def _check_render(game, run, video) -> None:
    """A game with a replay renders a test game to a non-blank MP4 of the asked size; one
    without says so in one line."""
    args = ["render", str(run), "--test", "1", "--out", str(video), "--fps", "5"]
    rendered = run_cli(*args, "--size", "160x120")
    if game.replay is None:
        assert rendered.returncode == 2 and "has no replay" in rendered.stderr
        return
    assert rendered.returncode == 0, rendered.stderr
    import imageio.v2 as imageio

    with imageio.get_reader(video) as reader:
        first, count = reader.get_data(0), reader.count_frames()
    assert first.shape == (120, 160, 3) and first.std() > 5.0 and count > 2
