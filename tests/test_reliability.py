"""Faults: diverging training, concurrent writers, and the config parser on arbitrary input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from altruism_mj.config import apply_overrides, from_mapping
from altruism_mj.errors import ConfigError, RunFolderError
from tests.conftest import run_cli
from training.config import load_experiment
from training.games.hallway.learning import HallwayExperiment, train
from training.learners.facl import TrainingDiverged
from training.run.folder import RunLock


def test_non_finite_values_stop_training_naming_the_run_and_step():
    exp = load_experiment(HallwayExperiment, None, ["train.episodes=5"])
    good = {"gamma_sharon": 0.9, "gamma_diana": 0.9, "w": 0.5, "sigma": 0.5}
    bad = dict(good, sigma=float("nan"))
    with pytest.raises(TrainingDiverged, match=r"run 1 \(genes .*'sigma': nan.*control step 0"):
        train(exp, [good, bad], np.random.SeedSequence(0).spawn(2))


def test_second_writer_is_refused_with_a_clear_message(tmp_path):
    folder = tmp_path / "run"
    folder.mkdir()
    with (
        RunLock(folder),
        pytest.raises(RunFolderError, match="in use by another process"),
        RunLock(folder),
    ):
        pass
    with RunLock(folder):  # released after use
        pass


def test_cli_refuses_a_folder_held_by_another_process(tmp_path):
    out = tmp_path / "tune"
    args = ["--set", "train.episodes=5", "--set", "ga.population=4", "--set", "ga.iterations=1"]
    first = run_cli(
        "tune", "hallway", *args, "--executor", "serial", "--no-video", "--out", str(out)
    )
    assert first.returncode == 0, first.stderr
    (out / "summary.json").unlink()  # pretend it is unfinished
    with RunLock(out):
        result = run_cli("tune", "hallway", "--resume", str(out), "--executor", "serial")
    assert result.returncode == 2
    assert "in use by another process" in result.stderr


KEYS = st.sampled_from(
    [
        "game.timestep",
        "game.bogus",
        "hyper.w",
        "hyper.sigma",
        "train.episodes",
        "ga.population",
        "learner.mfs",
        "learner.position_range",
        "test_version",
        "nope.x",
    ]
)
VALUES = st.one_of(
    st.integers(-10, 10_000),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
    st.booleans(),
    st.lists(st.floats(-5, 5), max_size=3),
)


@settings(max_examples=300, deadline=None)
@given(key=KEYS, value=VALUES)
def test_property_config_parser_accepts_or_names_the_key(key, value):
    data = apply_overrides({}, [])
    node = data
    *parents, leaf = key.split(".")
    for p in parents:
        node = node.setdefault(p, {})
    node[leaf] = value
    try:
        exp = from_mapping(HallwayExperiment, data, "prop.toml")
    except ConfigError as exc:
        message = str(exc)
        assert message.startswith("prop.toml: ") and "\n" not in message
        parts = key.split(".")
        named = [f"'{'.'.join(parts[:i])}" for i in range(1, len(parts) + 1)]
        assert any(n in message for n in named) or f"[{parts[0]}]" in message, message
    else:
        section = getattr(exp, parents[0]) if parents else exp
        stored = getattr(section, leaf)
        assert stored == (tuple(value) if isinstance(value, list) else value)


def test_non_finite_values_stop_hierarchical_training_naming_the_run():
    from training.games.stag_hunt.learning import StagHuntExperiment
    from training.games.stag_hunt.learning import train as train_stag

    exp = load_experiment(StagHuntExperiment, None, ["train.episodes=4"])
    good = {"gamma_nora": 1.0, "gamma_jean": 1.0, "gamma_ivan": 1.0, "w": 0.0, "sigma": 0.5}
    bad = dict(good, sigma=float("nan"))
    with pytest.raises(
        TrainingDiverged, match=r"run 1 \(genes .*'sigma': nan.*non-finite HLP output"
    ):
        train_stag(exp, [good, bad], np.random.SeedSequence(0).spawn(2))


@pytest.mark.parametrize(
    "game,args,needle",
    [
        ("hallway", ["--set", "ga.population=3"], "'ga.population' = 3 is out of range"),
        ("stag_hunt", ["--set", "game.decision_period=0.1"], "[game]"),
        ("stag_hunt", ["--set", "game.robot=tank"], "unknown robot model 'tank'"),
        ("hallway", ["--set", "game.robot=/nonexistent/robot.xml"], "unknown robot model"),
    ],
)
def test_tune_rejects_bad_input_with_one_line(game, args, needle, tmp_path):
    result = run_cli("tune", game, *args, "--executor", "serial", "--out", str(tmp_path / "out"))
    assert result.returncode == 2, result.stderr
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and needle in lines[0], result.stderr


def test_malformed_robot_file_is_named(tmp_path):
    robot = tmp_path / "broken.xml"
    robot.write_text("<mujoco><worldbody><body name='base'>")
    result = run_cli(
        "train", "hallway", "--set", f"game.robot={robot!s}", "--out", str(tmp_path / "o")
    )
    assert result.returncode == 2
    assert "robot 'broken.xml' is malformed MJCF" in result.stderr
