"""The run-folder type, the config resolver and the generic plots, without training anything."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from altruism_mj.errors import ConfigError, RunFolderError
from tests.conftest import ROOT, run_cli
from training.config import (
    config_scales,
    configs_root,
    load_experiment,
    load_game_experiment,
    resolve_config,
)
from training.games import get_game
from training.run.folder import RunFolder, save_arrays
from training.run.plots import plot_ga_fitness, plot_histogram, plot_training_curve

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def hallway():
    return get_game("hallway")


def _folder(tmp_path: Path, hallway, kind: str = "train", **kw) -> RunFolder:
    exp = load_experiment(hallway.experiment, None, ["train.episodes=7"])
    return RunFolder.create(tmp_path / kind, kind, "hallway", 3, exp, **kw)


def test_created_folder_reads_back_the_same(tmp_path, hallway):
    genes = {g: 0.5 for g in hallway.genes}
    made = _folder(tmp_path, hallway, genes=genes)
    opened = RunFolder.open(made.path, kind="train")
    assert opened.kind == "train" and opened.seed == 3 and opened.genes == genes
    assert opened.game.name == "hallway"
    assert opened.experiment == made.experiment
    assert opened.experiment.train.episodes == 7
    assert json.loads((made.path / "environment.json").read_text())["seed"] == 3
    assert not opened.finished
    opened.write_summary({"best_run": 0})
    assert opened.finished and opened.summary() == {"best_run": 0}
    with pytest.raises(RunFolderError, match="output folder is not empty"):
        _folder(tmp_path, hallway)


def test_bad_folders_fail_with_one_line(tmp_path, hallway):
    with pytest.raises(RunFolderError, match="run folder not found"):
        RunFolder.open(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(RunFolderError, match=r"not a run folder \(no config.json\)"):
        RunFolder.open(tmp_path / "empty")
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "config.json").write_text("{not json")
    with pytest.raises(RunFolderError, match="corrupt JSON"):
        RunFolder.open(broken)
    (broken / "config.json").write_text('{"seed": 1}')
    with pytest.raises(RunFolderError, match="is not an altruism-mj run config"):
        RunFolder.open(broken)
    (broken / "config.json").write_text('{"command": "bake", "game": "hallway", "experiment": {}}')
    with pytest.raises(RunFolderError, match="unknown run folder kind 'bake'"):
        RunFolder.open(broken)
    tune = _folder(tmp_path, hallway, kind="tune")
    with pytest.raises(RunFolderError, match=r"not a train run \(command 'tune'\)"):
        RunFolder.open(tune.path, kind="train")
    with pytest.raises(RunFolderError, match="missing file"):
        tune.summary()


def test_a_train_folder_without_a_command_is_a_train_folder(tmp_path, hallway):
    """Train folders written before the run-folder type had no ``command`` in config.json."""
    folder = _folder(tmp_path, hallway, genes={g: 0.5 for g in hallway.genes})
    config = json.loads((folder.path / "config.json").read_text())
    del config["command"]
    (folder.path / "config.json").write_text(json.dumps(config))
    assert RunFolder.open(folder.path, kind="train").kind == "train"


def test_a_folder_from_before_a_setting_existed_resumes_at_its_default(tmp_path, hallway):
    """A setting added since the folder was written (here learner.clip_exploration) compares
    at its default, the behaviour the folder ran with; another value is still refused."""
    made = _folder(tmp_path, hallway)
    config = json.loads((made.path / "config.json").read_text())
    del config["experiment"]["learner"]["clip_exploration"]
    (made.path / "config.json").write_text(json.dumps(config))
    folder = RunFolder.open(made.path, kind="train")
    exp = load_experiment(hallway.experiment, None, ["train.episodes=7"])
    folder.check_experiment(exp)
    unclipped = load_experiment(
        hallway.experiment, None, ["train.episodes=7", "learner.clip_exploration=false"]
    )
    with pytest.raises(RunFolderError, match=r"'learner\.clip_exploration' is True in the folder"):
        folder.check_experiment(unclipped)


def test_old_weights_key_together_reads_as_success(tmp_path, hallway):
    folder = _folder(tmp_path, hallway)
    curve = np.array([[True, False, True]])
    save_arrays(folder.path / "weights.npz", actor=np.zeros((1, 2, 3)), together=curve)
    weights = folder.weights()
    assert "together" not in weights
    np.testing.assert_array_equal(weights["success"], curve)


def test_resume_checks_name_the_difference(tmp_path, hallway):
    folder = _folder(tmp_path, hallway, kind="repeat", genes={g: 0.5 for g in hallway.genes})
    folder.check_resume("hallway", 3)
    folder.check_resume("hallway", None)
    with pytest.raises(RunFolderError, match="run folder is for game 'hallway', not 'room'"):
        folder.check_resume("room")
    with pytest.raises(RunFolderError, match="run folder has seed 3, not 4"):
        folder.check_resume("hallway", 4)
    folder.check_experiment(folder.experiment_with([]))
    with pytest.raises(RunFolderError, match=r"'train\.episodes' is 7 in the folder, 8 given"):
        folder.check_experiment(folder.experiment_with(["train.episodes=8"]))
    with pytest.raises(RunFolderError, match=r"'repeat\.runs' is 20 in the folder, 5 given"):
        folder.check_experiment(folder.experiment_with([], runs=5))
    with pytest.raises(RunFolderError, match=r"--run 2 is out of range: .* runs 0..1"):
        folder.best_run(2, 2)


def test_a_scale_names_the_shipped_config(hallway):
    shipped = ROOT / "configs" / "hallway" / "quick.toml"
    assert configs_root() == ROOT / "configs"  # a source checkout: the repository's folder
    assert resolve_config(hallway, "quick") == shipped
    assert {"quick", "paper"} <= set(config_scales(hallway))
    assert load_game_experiment(hallway, "quick") == load_experiment(hallway.experiment, shipped)
    assert resolve_config(hallway, None) is None
    assert resolve_config(hallway, str(shipped)) == shipped  # a path stays a path
    assert resolve_config(hallway, "elsewhere/quick.toml") == Path("elsewhere/quick.toml")
    with pytest.raises(ConfigError, match=r"unknown config 'quik' for game 'hallway' \(scales: "):
        resolve_config(hallway, "quik")


def test_a_game_may_bring_its_own_config_folder(tmp_path, hallway):
    (tmp_path / "tiny.toml").write_text("[train]\nepisodes = 3\n")
    game = dataclasses.replace(hallway, name="outside", configs=tmp_path)
    assert resolve_config(game, "tiny") == tmp_path / "tiny.toml"
    assert load_game_experiment(game, "tiny").train.episodes == 3
    with pytest.raises(ConfigError, match=r"\(scales: tiny; or give the path of a TOML file\)"):
        resolve_config(game, "quick")


def test_an_unknown_scale_is_one_line_listing_the_scales(tmp_path):
    result = run_cli("train", "hallway", "--config", "huge", "--out", str(tmp_path / "o"))
    assert result.returncode == 2
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "unknown config 'huge'" in lines[0]
    assert f"(scales: {', '.join(config_scales(get_game('hallway')))};" in lines[0]
    assert not (tmp_path / "o").exists()


def test_generic_plots_write_pngs(tmp_path):
    records = [
        {"iteration": i, "mean_fitness": 0.1 * i, "max_fitness": 0.2 * i, "best": {"fitness": i}}
        for i in range(3)
    ]
    outputs = [
        plot_ga_fitness(records, tmp_path / "fitness.png"),
        plot_histogram([0.5, 0.75, 0.75, 1.0], 4, tmp_path / "histogram.png", "hallway"),
        plot_training_curve(
            np.random.default_rng(0).random((2, 50)) < 0.5,
            tmp_path / "curve.png",
            outcome="finished together",
            window=10,
        ),
    ]
    for path in outputs:
        data = Path(path).read_bytes()
        assert data[:8] == PNG and len(data) > 5_000, path
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "curve.png",
        "fitness.png",
        "histogram.png",
    ]
