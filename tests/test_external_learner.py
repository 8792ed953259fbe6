"""The external learner of docs/extending.md: ARS through the PettingZoo API, no fuzzy code."""

from __future__ import annotations

import ast
import csv
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from tests.conftest import ROOT

EXAMPLE = ROOT / "examples" / "pettingzoo_learner"


# two iterations of two directions, on 10-second episodes: enough to run every code path
TINY_RUN = ["--iterations", "2", "--directions", "2", "--top", "1"]
TINY_RUN += ["--set", "max_episode_seconds=10"]


def _run_python(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, cwd=ROOT, env=env, timeout=timeout
    )


def test_ars_improves_the_hallway_team_return():
    from altruism_mj import envs
    from examples.pettingzoo_learner import ARSConfig, evaluate, train

    env = envs.make("hallway", max_episode_seconds=20.0)
    result = train(env, ARSConfig(iterations=10, seed=0))
    history = np.array(result.history)
    assert history.shape == (10,) and np.isfinite(history).all()
    assert np.ptp(history) > 0
    assert not np.array_equal(result.theta, result.theta0)
    assert result.episodes == 10 * 2 * 8 and result.env_steps > 0
    # Measured with seed 0: the first three iterations average 6.3, the last three 15.3; the
    # starting parameters score 0.02 on these ten starts, the learned ones 21.8.
    assert history[-3:].mean() > history[:3].mean() + 5.0
    seeds = list(range(1_000_000, 1_000_010))
    before, after = evaluate(env, result, seeds, initial=True), evaluate(env, result, seeds)
    assert before < 1.0 and after > 15.0


@pytest.mark.parametrize(
    ("name", "action_kind"), [("stag_hunt", "Box"), ("room", "Discrete")], ids=["stag", "room"]
)
def test_ars_speaks_the_api_of_every_game(name, action_kind):
    from altruism_mj import envs
    from examples.pettingzoo_learner import ARSConfig, train

    env = envs.make(name, max_episode_seconds=15.0)
    assert type(env.action_space(env.possible_agents[0])).__name__ == action_kind
    result = train(env, ARSConfig(iterations=3, directions=4, top=2, seed=0))
    history = np.array(result.history)
    assert history.shape == (3,) and np.isfinite(history).all()
    assert np.ptp(history) > 0
    assert not np.array_equal(result.theta, result.theta0)
    assert result.agents == env.possible_agents


def test_the_example_imports_only_the_public_api():
    """Statically: the example imports the stdlib, numpy, gymnasium and altruism_mj.envs only."""
    for path in sorted(EXAMPLE.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [f"{node.module}.{alias.name}" for alias in node.names]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                allowed = top in sys.stdlib_module_names or top in {"numpy", "gymnasium"}
                allowed |= name.startswith(("altruism_mj.envs", "examples.pettingzoo_learner"))
                assert allowed, f"{path.name} imports {name}"


def test_the_cli_trains_without_ever_importing_training(tmp_path):
    """In a fresh interpreter: run the command line, then look at ``sys.modules``."""
    out = tmp_path / "history.json"
    argv = [
        "--env",
        "hallway",
        *TINY_RUN,
        "--eval",
        "2",
        "--out",
        str(out),
    ]
    code = (
        "import json, sys\n"
        "from examples.pettingzoo_learner.__main__ import main\n"
        f"rc = main({argv!r})\n"
        "bad = [m for m in sys.modules if m == 'training' or m.startswith('training.')]\n"
        "print(json.dumps(bad))\n"
        "sys.exit(rc)\n"
    )
    proc = _run_python("-c", code)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout.strip().splitlines()[-1]) == []
    saved = json.loads(out.read_text())
    assert len(saved["history"]) == 2 and all(np.isfinite(saved["history"]))
    assert saved["env_kwargs"] == {"max_episode_seconds": 10}
    assert saved["episodes"] == 2 * 2 * 2 and np.isfinite(saved["eval_after"])


def test_python_dash_m_writes_a_csv_history(tmp_path):
    out = tmp_path / "history.csv"
    proc = _run_python(
        "-m",
        "examples.pettingzoo_learner",
        "--env",
        "stag_hunt-v0",
        *TINY_RUN,
        "--eval",
        "0",
        "--out",
        str(out),
    )
    assert proc.returncode == 0, proc.stderr
    assert "iteration   1" in proc.stdout
    rows = list(csv.reader(out.open()))
    assert rows[0] == ["iteration", "mean_team_return"] and len(rows) == 3
    assert all(np.isfinite(float(r[1])) for r in rows[1:])
