"""train / evaluate / report / render stag_hunt through the CLI at tiny scale."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.conftest import run_cli


@pytest.fixture(scope="module")
def stag_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("stag")
    out = root / "train"
    result = run_cli(
        "train",
        "stag_hunt",
        "--config",
        "quick",  # the shipped config by its scale (test_room_cli gives a path)
        "--set",
        "train.episodes=40",
        "--set",
        "train.runs=2",
        "--set",
        "learner.games_per_run=4",
        "--set",
        f"learner.llp.cache={root / 'llp'}",
        "--seed",
        "1",
        "--out",
        str(out),
    )
    assert result.returncode == 0, result.stderr
    return out


def test_train_writes_a_stag_hunt_run_folder(stag_run):
    summary = json.loads((stag_run / "summary.json").read_text())
    assert summary["game"] == "stag_hunt" and summary["n_tests"] == 30 and summary["runs"] == 2
    assert 0.0 <= summary["fitness"] <= 1.0
    with np.load(stag_run / "weights.npz") as weights:
        assert weights["actor"].shape == (2, 3, 4096)
        assert weights["success"].shape == (2, 40)


def test_evaluate_recomputes_the_saved_fitness(stag_run):
    result = run_cli("evaluate", str(stag_run))
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout.strip().splitlines()[-1])["matches_summary"] is True


def test_report_and_render(stag_run, tmp_path):
    result = run_cli("report", str(stag_run), "--test", "1")
    assert result.returncode == 0, result.stderr
    assert (stag_run / "test_1_paths.png").stat().st_size > 10_000
    assert (stag_run / "test_1_hlp.png").stat().st_size > 10_000
    report = (stag_run / "report.md").read_text()
    assert "stag_hunt" in report and "test_1_paths.png" in report
    video = tmp_path / "stag.mp4"
    result = run_cli(
        "render", str(stag_run), "--test", "1", "--out", str(video), "--camera", "top",
        "--fps", "8", "--width", "320", "--height", "240",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    import imageio.v2 as imageio

    with imageio.get_reader(video) as reader:
        first = reader.get_data(0)
        count = reader.count_frames()
    assert first.shape == (240, 320, 3) and first.std() > 5.0 and count > 10


def test_bad_stag_hunt_config_is_one_line(tmp_path):
    result = run_cli(
        "train", "stag_hunt", "--set", "game.decision_period=0.2", "--out", str(tmp_path / "x")
    )
    assert result.returncode == 2
    assert "decision_period (0.2) must be a positive multiple" in result.stderr
    assert "Traceback" not in result.stderr
