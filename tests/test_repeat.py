"""The repeatability study: results, resume after SIGKILL, report and compare."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time

import pytest

from tests.conftest import ROOT, run_cli

PARAMS = "gamma_sharon=0.995,gamma_diana=0.995,w=0.5,sigma=0.5"
TINY = ["--set", "train.episodes=40", "--set", "repeat.runs_per_batch=2", "--executor", "serial"]


def results(folder):
    lines = (folder / "results.jsonl").read_text().splitlines()
    records = sorted((json.loads(line) for line in lines), key=lambda r: r["run"])
    return [(r["run"], r["seed"], r["fitness"], r["passed"], r["env_steps"]) for r in records]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("repeat") / "study"
    result = run_cli(
        "repeat", "hallway", "--params", PARAMS, "--runs", "6", *TINY, "--out", str(out)
    )
    assert result.returncode == 0, result.stderr
    return out


def test_repeat_writes_one_line_per_run_and_the_statistics(study):
    rows = results(study)
    assert [r[0] for r in rows] == list(range(6))
    assert len({json.dumps(r[1]) for r in rows}) == 6  # independent seeds
    assert all(len(r[3]) == 48 for r in rows)
    summary = json.loads((study / "summary.json").read_text())
    fitness = [r[2] for r in rows]
    assert summary["runs"] == 6
    assert summary["mean"] == pytest.approx(sum(fitness) / 6)
    assert summary["min"] == min(fitness)
    for key in ("median", "iqm", "iqr", "p05", "below_0_8", "iqm_ci95", "mean_ci95"):
        assert key in summary
    assert (study / "histogram.png").stat().st_size > 5_000


def test_resume_after_sigkill_gives_identical_results(study, tmp_path):
    out = tmp_path / "killed"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    args = ["repeat", "hallway", "--params", PARAMS, "--runs", "6", *TINY, "--out", str(out)]
    proc = subprocess.Popen(
        [sys.executable, "-m", "training.cli", *args],
        env=env,
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.time() + 120
    path = out / "results.jsonl"
    while time.time() < deadline and proc.poll() is None:
        if path.exists() and path.read_text().count("\n") >= 2:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (out / "summary.json").exists()
    resumed = run_cli("repeat", "hallway", "--resume", str(out))
    assert resumed.returncode == 0, resumed.stderr
    assert results(out) == results(study)
    again = run_cli("repeat", "hallway", "--resume", str(out))
    assert again.returncode == 0 and "already finished" in again.stdout


def test_torn_last_line_is_dropped_and_redone(study, tmp_path):
    import shutil

    out = tmp_path / "torn"
    shutil.copytree(study, out)
    (out / "summary.json").unlink()
    text = (out / "results.jsonl").read_text().splitlines(keepends=True)
    (out / "results.jsonl").write_text("".join(text[:3]) + text[3][: len(text[3]) // 2])
    resumed = run_cli("repeat", "hallway", "--resume", str(out))
    assert resumed.returncode == 0, resumed.stderr
    assert results(out) == results(study)


def test_report_numbers_match_the_summary(study):
    result = run_cli("report", str(study), "--contrast-runs", "1")
    assert result.returncode == 0, result.stderr
    report = (study / "report.md").read_text()
    summary = json.loads((study / "summary.json").read_text())
    assert f"| mean | {summary['mean']:.4f}" in report
    assert f"| IQM (25 % trimmed mean) | {summary['iqm']:.4f}" in report
    assert f"| runs below 0.8 | {summary['below_0_8']} |" in report
    for image in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", report):
        data = (study / image).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5_000, image
    assert "Mean actor weight per agent" in report and "w = 1" in report


def test_render_shows_the_study_s_typical_run_or_the_one_asked(study, tmp_path):
    """A repeat study renders like a train run: by default the run nearest the median fitness
    (not the luckiest), with the run's own altruism block choosing the test game."""
    from training.run.video import typical_run

    records = [json.loads(line) for line in (study / "results.jsonl").read_text().splitlines()]
    typical = typical_run(records)
    fitness = sorted(r["fitness"] for r in records)
    median = (fitness[2] + fitness[3]) / 2
    nearest = min(abs(r["fitness"] - median) for r in records)
    assert abs(records[typical]["fitness"] - median) == nearest
    video = tmp_path / "typical.mp4"
    shown = run_cli("render", str(study), "--out", str(video), "--size", "160x120", "--fps", "5")
    assert shown.returncode == 0, shown.stderr
    assert f"of run {typical}:" in shown.stdout and video.stat().st_size > 10_000
    missing = run_cli("render", str(study), "--run", "6", "--out", str(video))
    assert missing.returncode == 2 and "finished runs 0..5" in missing.stderr


def test_compare_prints_probability_of_improvement(study):
    result = run_cli("compare", str(study), str(study))
    assert result.returncode == 0, result.stderr
    assert "P(study > study) = 0.500" in result.stdout


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--params", "gamma_sharon=0.9"], "missing gene(s)"),
        (
            ["--params", "gamma_sharon=x,gamma_diana=1,w=1,sigma=1"],
            "'gamma_sharon' must be a number",
        ),
        (["--params", PARAMS, "--runs", "0"], "--runs must be at least 1"),
        ([], "exactly one of --from"),
    ],
)
def test_bad_repeat_input(args, needle, tmp_path):
    result = run_cli("repeat", "hallway", *args, "--out", str(tmp_path / "x"))
    assert result.returncode == 2
    assert needle in result.stderr
