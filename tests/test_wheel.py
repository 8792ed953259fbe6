"""Every verb works from an installed wheel, in a fresh venv, run from a folder outside the
repository: the shipped configs, models and naive baselines travel inside the package.

The wheel is built from this checkout and installed with its dependencies from the registry
(pip's cache makes that quick) into a venv that has never seen the source tree: no editable
install, no ``PYTHONPATH``, and the commands run from an empty folder, so nothing can be read
from the repository by accident. The test checks that too.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
# 20 episodes, and test games cut at 10 s so that the videos are short
TINY = ["--set", "train.episodes=20", "--set", "game.max_episode_seconds=10", "--seed", "0"]
TINY_GA = [*TINY, "--set", "ga.population=4", "--set", "ga.iterations=1"]
TINY_GA += ["--set", "ga.members_per_batch=4", "--executor", "serial"]


def _run(cmd: list[str | Path], cwd: Path, env: dict[str, str], timeout: float = 300) -> str:
    done = subprocess.run(
        [str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
    )
    assert done.returncode == 0, f"{cmd}\n{done.stdout}\n{done.stderr}"
    return done.stdout


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, dict[str, str]]:
    """(venv bin folder, an empty work folder, the environment to run in)."""
    root = tmp_path_factory.mktemp("wheel")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["MPLBACKEND"] = "Agg"
    wheels = root / "dist"
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", wheels, ROOT], root, env)
    wheel = next(wheels.glob("altruism_mj-*.whl"))
    _run([sys.executable, "-m", "venv", root / "venv"], root, env)
    bin_dir = root / "venv" / "bin"
    _run([bin_dir / "python", "-m", "pip", "install", "-q", wheel], root, env, timeout=600)
    work = root / "elsewhere"
    work.mkdir()
    return bin_dir, work, env


@pytest.mark.slow
def test_the_package_is_the_installed_one(installed):
    bin_dir, work, env = installed
    script = (
        "import altruism_mj, training, training.config as c, altruism_mj.models as m;"
        "print(altruism_mj.__file__); print(training.__file__);"
        "print(c.configs_root()); print(m.models_root())"
    )
    lines = _run([bin_dir / "python", "-c", script], work, env).split()
    site = str(bin_dir.parent)
    assert len(lines) == 4 and all(line.startswith(site) for line in lines), lines
    assert not any(line.startswith(str(ROOT)) for line in lines)


@pytest.mark.slow
def test_every_verb_runs_from_an_installed_wheel(installed):
    bin_dir, work, env = installed
    cli = bin_dir / "altruism-mj"
    _run([cli, "train", "hallway", "--config", "quick", *TINY, "--out", "t"], work, env)
    config = json.loads((work / "t" / "config.json").read_text())
    assert config["experiment"]["train"]["episodes"] == 20
    assert config["experiment"]["game"]["timestep"] == 0.05  # from the shipped quick.toml
    evaluated = _run([cli, "evaluate", "t"], work, env).strip().splitlines()[-1]
    assert json.loads(evaluated)["matches_summary"] is True
    _run([cli, "render", "t", "--size", "160x120"], work, env)
    assert (work / "t" / "test_0.mp4").stat().st_size > 1_000
    _run([cli, "report", "t"], work, env)
    assert (work / "t" / "training_curve.png").is_file()

    _run([cli, "tune", "hallway", "--config", "quick", *TINY_GA, "--out", "g"], work, env)
    assert (work / "g" / "best" / "done.json").is_file()
    assert (work / "g" / "fitness.png").is_file()
    repeat = ["repeat", "hallway", "--from", "g", "--runs", "2", "--executor", "serial"]
    _run([cli, *repeat, "--out", "r"], work, env)
    _run([cli, "report", "r", "--no-contrast"], work, env)
    assert (work / "r" / "report.md").is_file()

    # the compile-time probe (a cold compile of every kernel) is test_bench's; here it would
    # only repeat it
    bench = [cli, "bench", "--seconds", "0.5", "--workers", "1", "--no-compile-time"]
    bench += ["--json", "bench.json"]
    _run(bench, work, env, timeout=600)
    report = json.loads((work / "bench.json").read_text())
    games = ["hallway", "room", "room_contact", "stag_hunt"]
    assert sorted(report["games"]) == games, report.get("skipped")
    shipped = bin_dir.parent / "lib"
    for name, row in report["games"].items():  # the shipped configs, from inside the venv
        assert Path(row["config"]).is_relative_to(shipped), row["config"]
        assert Path(row["config"]).parts[-2:] == (name, "quick.toml")
        assert row["train_steps_per_s"] > 0, name
        if name == "room_contact":  # no reference study: no paper config, no naive baseline
            continue
        assert Path(row["paper_config"]).parts[-2:] == (name, "paper.toml")
        assert row["naive_steps_per_s"] > 0, name
    assert sorted(os.listdir(work)) == ["bench.json", "g", "r", "t"]
