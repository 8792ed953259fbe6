"""examples/merge, a fourth game registered from outside the package, through every verb.

Nothing here imports the example into this process: the registries of the test session stay
the project's own (other tests iterate over every registered game). Each check runs the CLI,
or pytest, in a subprocess with ``ALTRUISM_MJ_PLUGINS=examples.merge``, as a user would.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import ROOT

TINY = ROOT / "examples" / "merge" / "configs" / "tiny.toml"
PLUGIN = {"ALTRUISM_MJ_PLUGINS": "examples.merge"}


def _run(*args: str, plugin: bool = True, timeout: float = 180) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    env.pop("ALTRUISM_MJ_PLUGINS", None)
    if plugin:
        env.update(PLUGIN)
    return subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, cwd=ROOT, env=env, timeout=timeout
    )


def cli(*args: str, plugin: bool = True) -> subprocess.CompletedProcess:
    return _run("-m", "training.cli", *args, plugin=plugin)


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> Path:
    """A train, a tune and a repeat folder of the merge at the tests' scale."""
    root = tmp_path_factory.mktemp("merge")
    result = cli(
        "train", "merge", "--config", str(TINY), "--seed", "0", "--out", str(root / "train")
    )
    assert result.returncode == 0, result.stderr
    small = ["--set", "train.episodes=100"]
    result = cli(
        "tune", "merge", "--config", str(TINY), *small, "--executor", "process", "--workers", "2",
        "--out", str(root / "tune"),
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    result = cli(
        "repeat", "merge", "--from", str(root / "tune"), "--executor", "serial",
        "--out", str(root / "repeat"),
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    return root


def test_the_game_exists_only_through_the_plugin():
    result = cli("train", "merge", "--config", str(TINY), plugin=False)
    assert result.returncode == 2 and "unknown game 'merge'" in result.stderr


def test_quick_train_learns_to_merge(runs):
    summary = json.loads((runs / "train" / "summary.json").read_text())
    assert summary["game"] == "merge" and summary["n_tests"] == 40
    # measured: 0.700 at seed 0 (400 games, tiny.toml; untrained agents stand still: 0.0)
    assert summary["fitness"] >= 0.65
    result = cli("evaluate", str(runs / "train"))
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout.strip().splitlines()[-1])["matches_summary"] is True


def test_its_run_folders_reopen_without_the_plugin_variable(runs):
    config = json.loads((runs / "train" / "config.json").read_text())
    assert config["plugins"] == ["examples.merge"]
    result = cli("evaluate", str(runs / "train"), plugin=False)  # config.json names the plugin
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout.strip().splitlines()[-1])["matches_summary"] is True


def test_tune_runs_on_worker_processes_and_finishes_with_its_video(runs):
    summary = json.loads((runs / "tune" / "summary.json").read_text())
    assert summary["game"] == "merge" and 0.0 <= summary["best_fitness"] <= 1.0
    assert set(summary["best"]) == {"gamma_ada", "gamma_bo", "w", "sigma"}
    history = (runs / "tune" / "history.jsonl").read_text().splitlines()
    assert len(history) == 1
    best = runs / "tune" / "best"
    assert (best / "done.json").is_file() and list(best.glob("test_*.mp4"))


def test_repeat_and_report_every_folder_kind(runs):
    summary = json.loads((runs / "repeat" / "summary.json").read_text())
    assert summary["runs"] == 2 and summary["game"] == "merge"
    for kind in ("train", "tune", "repeat"):
        result = cli("report", str(runs / kind), "--test", "1", "--contrast-runs", "1")
        assert result.returncode == 0, result.stderr
        assert (runs / kind / "report.md").is_file()
    for figure in ("test_1_position.png", "test_1_gap.png", "training_curve.png"):
        assert (runs / "train" / figure).stat().st_size > 10_000, figure
    assert "`merge`" in (runs / "repeat" / "report.md").read_text()


def test_bench_measures_the_outside_game(tmp_path):
    out = tmp_path / "bench.json"
    result = cli(
        "bench", "--games", "merge", "--seconds", "0.1", "--workers", "1", "--json", str(out)
    )
    assert result.returncode == 0, result.stderr
    row = json.loads(out.read_text())["games"]["merge"]
    assert row["limit_steps_per_s"] > 0 and row["train_steps_per_s"] > 0
    assert row["paper_ga_cpu_hours"] is not None  # examples/merge/configs/paper.toml
    assert set(row["missing"]) == {"naive"}  # it declares no GameLearning.naive module


def test_the_conformance_suites_and_the_pettingzoo_checks_pass_on_it():
    result = _run(
        "-m", "pytest", "-q", "-p", "no:cacheprovider", "tests/conformance", "tests/test_envs.py",
        "-k", "merge",
    )  # fmt: skip
    assert result.returncode == 0, result.stdout[-3000:]
    passed = int(result.stdout.strip().splitlines()[-1].split()[0])
    assert passed >= 10, result.stdout[-500:]  # 6 core-contract checks and 4 PettingZoo ones


ALTRUISM = """
import json
from altruism_mj.altruism import measure_scripted
from altruism_mj.games import game_spec
spec = game_spec("merge")
starts = spec.test_starts(1)
found = measure_scripted(spec, spec.config_type(), starts, spec.altruist)
altruists = found.altruists[0]
print(json.dumps({"per_game": altruists.sum(axis=-1).tolist(),
                  "altruist": altruists.argmax(axis=-1).tolist(),
                  "behind": starts.argmin(axis=-1).tolist(),
                  "cost": float(found.cost[0][altruists].mean()),
                  "benefit": float(found.benefit[0][altruists].mean())}))
"""


def test_the_scripted_yield_is_altruistic_under_the_altruism_measures():
    result = _run("-c", ALTRUISM)
    assert result.returncode == 0, result.stderr
    found = json.loads(result.stdout.strip().splitlines()[-1])
    assert found["per_game"] == [1] * 40  # one altruist in every game: the agent behind
    assert found["altruist"] == found["behind"]
    assert found["cost"] == pytest.approx(4.0)  # the first place it gave up: 10 - 6
    assert found["benefit"] == pytest.approx(4.0)  # the leader's first place instead of second
