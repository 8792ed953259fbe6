"""``tune`` end to end on a tiny hallway: executors agree, kills resume, folders are checked."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from altruism_mj.errors import ConfigError
from training.config import load_experiment
from training.games.hallway.learning import GENES, HallwayExperiment
from training.run.folder import read_jsonl
from training.study.executors import SerialExecutor, TaskFailed, batches, make_executor
from training.study.tune import run_tune

REPO = Path(__file__).resolve().parents[1]
TIMING = ("wall_seconds", "elapsed_seconds")

# A GA that takes ~2 s serially: 3 iterations x 4 members in chunks of 2, with short episodes.
# The gene ranges are given explicitly: a [ga] table replaces the game's default GA section.
TINY = f"""
[train]
episodes = 10

[game]
max_episode_seconds = 10.0

[ga]
population = 4
iterations = 3
members_per_batch = 2
seed_extremes = true
mutation_rate = 0.5
genes = {{ {", ".join(f"{g} = [0.0, 1.0]" for g in GENES)} }}
"""


def _records(run_dir: Path) -> list[dict[str, Any]]:
    lines = (run_dir / "history.jsonl").read_text().splitlines()
    return [{k: v for k, v in json.loads(line).items() if k not in TIMING} for line in lines]


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    cmd = [sys.executable, "-m", "training.cli", "tune", "hallway", *args]
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, HallwayExperiment]:
    path = tmp_path_factory.mktemp("config") / "tiny.toml"
    path.write_text(TINY)
    return path, load_experiment(HallwayExperiment, path)


@pytest.fixture(scope="module")
def serial_run(tmp_path_factory: pytest.TempPathFactory, tiny: tuple[Path, Any]) -> Path:
    run_dir = tmp_path_factory.mktemp("serial") / "run"
    with make_executor("serial") as executor:
        run_tune("hallway", tiny[1], 5, run_dir, executor, progress=False)
    return run_dir


def test_serial_run_writes_the_folder(serial_run: Path, tiny: tuple[Path, Any]) -> None:
    exp = tiny[1]
    names = {p.name for p in serial_run.iterdir()}
    expected = {"config.json", "environment.json", "history.jsonl", "checkpoint.json"}
    assert expected | {"summary.json", "fitness.png"} <= names
    records = _records(serial_run)
    assert [r["iteration"] for r in records] == [0, 1, 2]
    assert all(len(r["members"]) == exp.ga.population for r in records)
    summary = json.loads((serial_run / "summary.json").read_text())
    assert summary["game"] == "hallway" and summary["iterations"] == 3
    assert set(summary["best"]) == set(GENES) and 0.0 <= summary["best_fitness"] <= 1.0
    assert summary["best"] == records[-1]["best"]["genes"]
    assert (serial_run / summary["history"]).is_file()
    checkpoint = json.loads((serial_run / "checkpoint.json").read_text())
    assert checkpoint["state"]["iteration"] == 3
    config = json.loads((serial_run / "config.json").read_text())
    assert config["seed"] == 5 and config["experiment"]["ga"]["population"] == 4
    first = records[0]["members"]  # seeded extremes, then random members
    assert first[0]["genes"] == dict.fromkeys(GENES, 0.0)
    assert first[1]["genes"] == dict.fromkeys(GENES, 1.0)
    assert (serial_run / "fitness.png").read_bytes()[:4] == b"\x89PNG"


def test_process_executor_gives_the_same_history(
    serial_run: Path, tiny: tuple[Path, Any], tmp_path: Path
) -> None:
    with make_executor("process", workers=2) as executor:
        run_tune("hallway", tiny[1], 5, tmp_path / "run", executor, progress=False)
    assert _records(tmp_path / "run") == _records(serial_run)


def test_batches_fill_the_workers_within_the_memory_bound() -> None:
    sizes = lambda *args: [len(r) for r in batches(*args)]  # noqa: E731
    assert sizes(8, 2, 4) == [4, 4] and sizes(8, 2, 100) == [4, 4]
    assert sizes(20, 64, 10) == [1] * 20  # a paper GA on 64 cores: every member its own batch
    assert sizes(50, 2, 5) == [5] * 10  # the bound wins
    assert sizes(7, 2, 100) == [4, 3] and sizes(0, 2, 4) == []
    assert [r.start for r in batches(12, 5, 3)] == [0, 3, 6, 8, 10]


def test_the_batch_cut_changes_no_history(
    serial_run: Path, tiny: tuple[Path, Any], tmp_path: Path
) -> None:
    """The whole population in one batch (bound 4, one worker) against the serial run's two
    batches of 2: a member's result never depends on its batch-mates."""
    exp = tiny[1]
    whole = replace(exp, ga=replace(exp.ga, members_per_batch=exp.ga.population))
    with make_executor("serial") as executor:
        run_tune("hallway", whole, 5, tmp_path / "run", executor, progress=False)
    assert _records(tmp_path / "run") == _records(serial_run)


def test_ray_executor_gives_the_same_history(
    serial_run: Path, tiny: tuple[Path, Any], tmp_path: Path
) -> None:
    ray = pytest.importorskip("ray")
    with make_executor("ray", workers=2) as executor:
        assert ray.is_initialized()
        run_tune("hallway", tiny[1], 5, tmp_path / "run", executor, progress=False)
    assert not ray.is_initialized()  # the local instance it started is shut down
    assert _records(tmp_path / "run") == _records(serial_run)


def test_sigkill_then_resume_gives_the_same_history(
    serial_run: Path, tiny: tuple[Path, Any], tmp_path: Path
) -> None:
    run_dir = tmp_path / "run"
    args = ["--executor", "serial", "--config", str(tiny[0]), "--seed", "5", "--no-video"]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    cmd = [sys.executable, "-m", "training.cli", "tune", "hallway", *args, "--out", str(run_dir)]
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=env, stderr=subprocess.DEVNULL)
    history = run_dir / "history.jsonl"
    deadline = time.monotonic() + 60
    while not (history.exists() and history.read_bytes().count(b"\n") >= 1):
        assert proc.poll() is None and time.monotonic() < deadline, "tune ended before a line"
        time.sleep(0.005)
    proc.send_signal(signal.SIGKILL)
    assert proc.wait(timeout=30) == -signal.SIGKILL
    assert not (run_dir / "summary.json").exists()
    assert len(read_jsonl(history)) < 3  # (read_jsonl tolerates a line torn by the kill)

    done = _cli("--resume", str(run_dir), "--executor", "serial", "--no-video", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert str(run_dir) in done.stdout and "best fitness" in done.stdout
    assert _records(run_dir) == _records(serial_run)


def test_resume_after_checkpoint_and_torn_line(
    serial_run: Path, tiny: tuple[Path, Any], tmp_path: Path
) -> None:
    """Interrupted inside iteration 1 (checkpoint at 1), with half a line appended by a kill."""

    class StopSecondIteration(SerialExecutor):
        calls = 0

        def map(self, fn: Any, tasks: Any, on_done: Any = None, describe: Any = None) -> Any:
            StopSecondIteration.calls += 1
            if StopSecondIteration.calls == 2:
                raise KeyboardInterrupt
            return super().map(fn, tasks, on_done, describe)

    run_dir = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        run_tune("hallway", tiny[1], 5, run_dir, StopSecondIteration(1), progress=False)
    assert json.loads((run_dir / "checkpoint.json").read_text())["state"]["iteration"] == 1
    with (run_dir / "history.jsonl").open("a") as handle:
        handle.write('{"iteration":1,"members":[{"id"')
    summary = run_tune("hallway", tiny[1], 5, run_dir, SerialExecutor(1), False, resume=True)
    assert _records(run_dir) == _records(serial_run)
    assert summary["best"] == json.loads((serial_run / "summary.json").read_text())["best"]
    assert len(json.loads((run_dir / "environment.json").read_text())["resumes"]) == 1


def test_resuming_a_finished_run_does_nothing(serial_run: Path, tmp_path: Path) -> None:
    before = {p.name: p.read_bytes() for p in serial_run.iterdir()}
    done = _cli("--resume", str(serial_run), "--executor", "serial", "--no-video", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "nothing to do" in done.stdout
    assert {p.name: p.read_bytes() for p in serial_run.iterdir()} == before


def test_resume_redoes_a_best_stage_that_a_kill_cut_short(serial_run: Path, tmp_path: Path) -> None:
    """The GA finished (summary.json) but the retrain-and-render stage did not (no done.json)."""
    run_dir = tmp_path / "run"
    shutil.copytree(serial_run, run_dir)
    (run_dir / "best").mkdir()
    (run_dir / "best" / "weights.npz").write_bytes(b"torn")  # what a kill mid-stage leaves
    history = (run_dir / "history.jsonl").read_bytes()
    done = _cli("--resume", str(run_dir), "--executor", "serial", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "redoing it" in done.stdout
    listed = json.loads((run_dir / "best" / "done.json").read_text())["files"]
    videos = [name for name in listed if name.endswith(".mp4")]
    assert len(videos) == 1 and (run_dir / "best" / videos[0]).stat().st_size > 10_000
    assert all((run_dir / "best" / name).is_file() for name in listed)
    best = json.loads((run_dir / "best" / "summary.json").read_text())  # a train folder's
    assert best["altruism"]["n_tests"] == best["floor"]["n_tests"] == best["n_tests"]
    assert (run_dir / "history.jsonl").read_bytes() == history
    again = _cli("--resume", str(run_dir), "--executor", "serial", cwd=tmp_path)
    assert again.returncode == 0 and "nothing to do" in again.stdout


def test_mismatched_config_is_refused(
    serial_run: Path, tiny: tuple[Path, Any], tmp_path: Path
) -> None:
    before = (serial_run / "history.jsonl").read_bytes()
    for extra in (
        ["--set", "train.episodes=11"],
        ["--config", str(tiny[0]), "--set", "ga.elites=0"],
    ):
        done = _cli("--resume", str(serial_run), "--executor", "serial", *extra, cwd=tmp_path)
        assert done.returncode == 2
        assert "does not match" in done.stderr and len(done.stderr.strip().splitlines()) == 1
    assert (
        "'train.episodes' is 10 in the folder, 11 given"
        in _cli("--resume", str(serial_run), "--set", "train.episodes=11", cwd=tmp_path).stderr
    )
    done = _cli("--resume", str(serial_run), "--seed", "6", cwd=tmp_path)
    assert done.returncode == 2 and "seed 5" in done.stderr
    done = _cli("--config", str(tiny[0]), "--out", str(serial_run), cwd=tmp_path)
    assert done.returncode == 2 and "not empty" in done.stderr
    assert (serial_run / "history.jsonl").read_bytes() == before


def _flaky(counter: str, fail_times: int, value: int) -> int:
    """Fails the first ``fail_times`` calls (counted in a file, so it works across processes)."""
    path = Path(counter)
    calls = int(path.read_text()) if path.exists() else 0
    path.write_text(str(calls + 1))
    if calls < fail_times:
        raise RuntimeError(f"boom {calls}")
    return value * 2


@pytest.mark.parametrize("kind", ["serial", "process"])
def test_executor_retries_then_names_the_failed_task(kind: str, tmp_path: Path) -> None:
    with make_executor(kind, workers=1) as executor:
        tasks = [(str(tmp_path / "a"), 2, 1), (str(tmp_path / "b"), 0, 2)]
        assert executor.map(_flaky, tasks) == [2, 4]  # two failures, then success (retries=2)
        with pytest.raises(TaskFailed, match=r"batch of seed 7 failed 3 time\(s\).*boom 2"):
            executor.map(
                _flaky,
                [(str(tmp_path / "c"), 5, 3)],
                describe=lambda i, t: f"batch of seed {7 + i}",
            )


def test_executor_order_and_errors() -> None:
    with make_executor("serial") as executor:
        seen: list[int] = []
        assert executor.map(np.add, [(1, 2), (3, 4)], on_done=lambda i, r: seen.append(i)) == [3, 7]
        assert seen == [0, 1]
    with pytest.raises(ConfigError, match="unknown executor"):
        make_executor("threads")
    with pytest.raises(ConfigError, match="--address"):
        make_executor("process", address="ray://x:10001")


def _exit_once(counter: str) -> int:
    """Kills its worker process the first time (like a segfault), then returns 42."""
    path = Path(counter)
    if not path.exists():
        path.write_text("1")
        os._exit(3)
    return 42


def test_process_executor_survives_a_dead_worker(tmp_path: Path) -> None:
    with make_executor("process", workers=1) as executor:
        assert executor.map(_exit_once, [(str(tmp_path / "x"),), (str(tmp_path / "x"),)]) == [
            42,
            42,
        ]


def test_a_failing_batch_names_its_members_and_seeds(
    tiny: tuple[Path, Any], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def broken(*args: Any) -> Any:
        raise FloatingPointError("nan in the critic")

    monkeypatch.setattr("training.study.tune.train_and_test", broken)
    with pytest.raises(TaskFailed) as info:
        run_tune("hallway", tiny[1], 5, tmp_path / "run", SerialExecutor(1), progress=False)
    message = str(info.value)
    assert "GA iteration 0 batch 0" in message and "nan in the critic" in message
    assert "member 1 {'gamma_sharon': 1.0" in message  # the seeded all-hi extreme
    assert "SeedSequence(5, spawn_key=(0, 1, 1))" in message
    assert not (tmp_path / "run" / "history.jsonl").exists()  # never a silent fitness of 0
