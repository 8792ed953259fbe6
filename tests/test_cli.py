"""The CLI end to end at tiny scale, and its one-line errors for bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.conftest import run_cli


@pytest.fixture(scope="module")
def trained_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "train"
    result = run_cli(
        "train",
        "hallway",
        "--set",
        "train.episodes=30",
        "--set",
        "train.runs=2",
        "--seed",
        "3",
        "--out",
        str(out),
    )
    assert result.returncode == 0, result.stderr
    return out


def test_train_writes_a_complete_run_folder(trained_run):
    summary = json.loads((trained_run / "summary.json").read_text())
    for key in ("game", "fitness", "n_tests", "episodes", "wall_seconds", "env_steps_per_second"):
        assert key in summary
    assert summary["game"] == "hallway" and summary["n_tests"] == 48 and summary["runs"] == 2
    assert 0.0 <= summary["fitness"] <= 1.0
    assert summary["env_steps_per_second"] > 0
    config = json.loads((trained_run / "config.json").read_text())
    assert config["experiment"]["train"]["episodes"] == 30
    with np.load(trained_run / "weights.npz") as weights:
        assert weights["actor"].shape == (2, 2, 2401)
        assert np.abs(weights["actor"]).sum() > 0  # training changed the weights


def test_same_seed_gives_bit_identical_fitness_and_weights(trained_run, tmp_path):
    again = tmp_path / "again"
    result = run_cli(
        "train",
        "hallway",
        "--set",
        "train.episodes=30",
        "--set",
        "train.runs=2",
        "--seed",
        "3",
        "--out",
        str(again),
    )
    assert result.returncode == 0, result.stderr
    first = json.loads((trained_run / "summary.json").read_text())
    second = json.loads((again / "summary.json").read_text())
    assert first["fitness_per_run"] == second["fitness_per_run"]
    assert first["passed"] == second["passed"]
    with np.load(trained_run / "weights.npz") as a, np.load(again / "weights.npz") as b:
        np.testing.assert_array_equal(a["actor"], b["actor"])
        np.testing.assert_array_equal(a["critic"], b["critic"])


def test_evaluate_recomputes_the_saved_fitness(trained_run):
    result = run_cli("evaluate", str(trained_run))
    assert result.returncode == 0, result.stderr
    payload = json.loads(result.stdout.strip().splitlines()[-1])
    assert payload["matches_summary"] is True


def test_report_and_render_write_pngs_and_a_non_blank_mp4(trained_run, tmp_path):
    result = run_cli("report", str(trained_run), "--test", "1")
    assert result.returncode == 0, result.stderr
    assert (trained_run / "test_1_position.png").stat().st_size > 10_000
    assert (trained_run / "test_1_velocity.png").stat().st_size > 10_000
    video = tmp_path / "game.mp4"
    result = run_cli(
        "render",
        str(trained_run),
        "--test",
        "1",
        "--out",
        str(video),
        "--width",  # the pre-HUD flags still work (hidden); --size 320x240 is the new form
        "320",
        "--height",
        "240",
    )
    assert result.returncode == 0, result.stderr
    import imageio.v2 as imageio

    with imageio.get_reader(video) as reader:
        first = reader.get_data(0)
        count = reader.count_frames()
    assert first.shape == (240, 320, 3)
    assert first.std() > 5.0  # not a blank frame
    assert count > 10


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--set", "game.bogus=1"], "unknown key 'game.bogus'"),
        (["--set", "hyper.gamma_sharon=1.5"], "'hyper.gamma_sharon' = 1.5 is out of range"),
        (["--set", "game.timestep=-0.01"], "'game.timestep' = -0.01 is out of range"),
        (["--set", "train.episodes=many"], "'train.episodes' must be an integer"),
        (["--config", "/nonexistent/quick.toml"], "config file not found: /nonexistent/quick.toml"),
    ],
)
def test_bad_input_gives_one_line_and_exit_2(args, needle, tmp_path):
    result = run_cli("train", "hallway", *args, "--out", str(tmp_path / "out"))
    assert result.returncode == 2
    lines = [line for line in result.stderr.strip().splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert needle in lines[0]
    assert "Traceback" not in result.stderr


@pytest.mark.parametrize(
    ("game", "period"), [("room", 0.1), ("stag_hunt", 0.2)], ids=["room", "stag_hunt"]
)
def test_a_decision_period_off_the_control_clock_is_one_line(game, period, tmp_path):
    args = ["--set", f"game.decision_period={period}", "--out", str(tmp_path / "x")]
    result = run_cli("train", game, *args)
    assert result.returncode == 2
    assert f"decision_period ({period}) must be a positive multiple" in result.stderr
    assert "Traceback" not in result.stderr


def test_unknown_game_and_malformed_toml(tmp_path):
    result = run_cli("train", "chess")
    assert result.returncode == 2 and "unknown game 'chess'" in result.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text("[game\ntimestep = 0.01\n")
    result = run_cli("train", "hallway", "--config", str(bad))
    assert (
        result.returncode == 2 and "malformed TOML" in result.stderr and str(bad) in result.stderr
    )


def test_unreadable_run_folder_is_refused(tmp_path):
    result = run_cli("evaluate", str(tmp_path / "missing"))
    assert result.returncode == 2 and "run folder not found" in result.stderr
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "config.json").write_text("{not json")
    result = run_cli("evaluate", str(tmp_path / "broken"))
    assert result.returncode == 2 and "corrupt JSON" in result.stderr


def test_a_folder_from_before_the_rename_still_loads_and_reports(trained_run, tmp_path):
    """Old train folders: ``together`` in weights.npz, no ``command`` in config.json."""
    import shutil

    old = tmp_path / "old"
    shutil.copytree(trained_run, old)
    with np.load(old / "weights.npz") as weights:
        arrays = {"actor": weights["actor"], "critic": weights["critic"]}
        curve = weights["success"]
    np.savez_compressed(old / "weights.npz", **arrays, together=curve)
    config = json.loads((old / "config.json").read_text())
    del config["command"]
    (old / "config.json").write_text(json.dumps(config))
    (old / "training_curve.png").unlink(missing_ok=True)
    result = run_cli("report", str(old), "--test", "1")
    assert result.returncode == 0, result.stderr
    assert "![training_curve.png](training_curve.png)" in (old / "report.md").read_text()
    assert (old / "training_curve.png").stat().st_size > 10_000
    result = run_cli("evaluate", str(old))
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout.strip().splitlines()[-1])["matches_summary"] is True


def test_evaluate_refuses_a_tune_folder_by_name(tmp_path):
    folder = tmp_path / "tune"
    folder.mkdir()
    (folder / "config.json").write_text('{"command": "tune", "game": "hallway", "experiment": {}}')
    result = run_cli("evaluate", str(folder))
    assert result.returncode == 2
    assert f"{folder}: not a train run (command 'tune')" in result.stderr
