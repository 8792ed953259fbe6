"""train / evaluate / report / render room through the CLI at tiny scale."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.conftest import run_cli


@pytest.fixture(scope="module")
def room_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("room")
    out = root / "train"
    result = run_cli(
        "train", "room", "--config", "configs/room/quick.toml",
        "--set", "train.episodes=16", "--set", "train.runs=2",
        "--set", "learner.games_per_run=4", "--set", "learner.llp.episodes=200",
        "--set", f"learner.llp.cache={root / 'llp'}", "--seed", "1", "--out", str(out),
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    return out


def test_train_writes_a_room_run_folder(room_run):
    summary = json.loads((room_run / "summary.json").read_text())
    assert summary["game"] == "room" and summary["n_tests"] == 55 and summary["runs"] == 2
    assert 0.0 <= summary["fitness"] <= 1.0
    with np.load(room_run / "weights.npz") as weights:
        assert weights["actor"].shape == (2, 7776)
        assert weights["success"].shape == (2, 16)


def test_evaluate_report_and_render(room_run, tmp_path):
    result = run_cli("evaluate", str(room_run))
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout.strip().splitlines()[-1])["matches_summary"] is True
    result = run_cli("report", str(room_run), "--test", "2")
    assert result.returncode == 0, result.stderr
    assert (room_run / "test_2_paths.png").stat().st_size > 10_000
    assert (room_run / "test_2_decisions.png").stat().st_size > 5_000
    video = tmp_path / "room.mp4"
    result = run_cli(
        "render", str(room_run), "--test", "2", "--out", str(video), "--camera", "top",
        "--fps", "5", "--width", "320", "--height", "240",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    import imageio.v2 as imageio

    with imageio.get_reader(video) as reader:
        first = reader.get_data(0)
        count = reader.count_frames()
    assert first.shape == (240, 320, 3) and first.std() > 5.0 and count > 10


def test_bad_room_config_is_one_line(tmp_path):
    result = run_cli("train", "room", "--set", "game.decision_period=0.1", "--out", str(tmp_path))
    assert result.returncode == 2
    assert "decision_period (0.1) must be a positive multiple" in result.stderr
    assert "Traceback" not in result.stderr
