"""SIGKILL `tune` and `repeat` at random moments, 5 times each; resumed runs must be identical.

The config is small but real: 200 quick-scale episodes per run, enough that fitness differs
between members, so the GA's selection has something to select on.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import ROOT

QUICK = str(ROOT / "configs" / "hallway" / "quick.toml")
SMALL = ["--set", "train.episodes=200", "--executor", "serial"]
TUNE = [*SMALL, "--set", "ga.population=4", "--set", "ga.iterations=3"]
TUNE += ["--set", "ga.members_per_batch=2", "--set", "ga.mutation_rate=0.5", "--no-video"]
REPEAT = [*SMALL, "--params", "gamma_sharon=0.995,gamma_diana=0.995,w=0.5,sigma=0.5"]
REPEAT += ["--runs", "12", "--set", "repeat.runs_per_batch=2"]
TIMING = {"wall_seconds", "elapsed_seconds", "batch_seconds", "altruism_seconds"}
FINAL_PLOT = {"tune": "fitness.png", "repeat": "histogram.png"}


def _start(args: list[str], log: Path) -> subprocess.Popen:
    """Start the CLI with stderr to ``log``, a file: progress bars never fill an unread pipe."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "training.cli", *args]
    with log.open("wb") as stderr:  # the child keeps its own descriptor
        return subprocess.Popen(cmd, env=env, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=stderr)


def _records(path: Path) -> list[dict]:
    records = [json.loads(line) for line in path.read_text().splitlines()]
    records = [{k: v for k, v in r.items() if k not in TIMING} for r in records]
    return sorted(records, key=lambda r: r.get("iteration", r.get("run")))


def _killed_run(command: str, args: list[str], out: Path, seed: int) -> int:
    """Run, SIGKILL at random moments up to 5 times, resume until finished; return kills."""
    rng = np.random.default_rng(seed)
    log = out.parent / f"{out.name}.stderr"  # the latest process's stderr
    resume = [command, "hallway", "--resume", str(out), "--executor", "serial"]
    proc = _start([command, "hallway", "--config", QUICK, *args, "--out", str(out)], log)
    kills = 0
    while True:
        delay = rng.uniform(0.5, 2.5)  # 5 kills stay well inside the ~12-18 s of work
        try:
            proc.wait(timeout=delay)
        except subprocess.TimeoutExpired:
            if kills < 5:
                proc.send_signal(signal.SIGKILL)
                proc.wait()
                kills += 1
            else:
                proc.wait(timeout=300)
        if (out / "summary.json").exists():
            if proc.returncode == -signal.SIGKILL:  # killed after the marker, while exiting
                proc = _start(resume, log)
                proc.wait(timeout=300)
            assert proc.returncode == 0, log.read_text()
            assert (out / FINAL_PLOT[command]).is_file()  # written before the summary marker
            return kills
        if proc.returncode not in (0, -signal.SIGKILL):
            raise AssertionError(log.read_text())
        if not (out / "config.json").exists():  # killed before the folder existed: start again
            for child in out.glob("*"):
                child.unlink()
            proc = _start([command, "hallway", "--config", QUICK, *args, "--out", str(out)], log)
        else:
            proc = _start(resume, log)
        time.sleep(0.01)


@pytest.mark.parametrize(
    "command,args,log",
    [("tune", TUNE, "history.jsonl"), ("repeat", REPEAT, "results.jsonl")],
)
def test_random_kills_resume_to_an_identical_run(command, args, log, tmp_path):
    reference = tmp_path / "reference"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "training.cli",
            command,
            "hallway",
            "--config",
            QUICK,
            *args,
            "--out",
            str(reference),
        ],
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    killed = tmp_path / "killed"
    kills = _killed_run(command, args, killed, seed=7)
    assert kills == 5
    assert _records(killed / log) == _records(reference / log)
    if command == "tune":
        fitness = {m["fitness"] for r in _records(reference / log) for m in r["members"]}
        assert len(fitness) > 1  # members really differ, so selection was exercised
    else:
        for run in range(12):
            a = np.load(reference / "weights" / f"run_{run:04d}.npz")["actor"]
            b = np.load(killed / "weights" / f"run_{run:04d}.npz")["actor"]
            np.testing.assert_array_equal(a, b)
