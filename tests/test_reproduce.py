"""``reproduce --scale smoke`` end to end in a subprocess (issue 15's acceptance).

The hallway in full: the document must be its JSON (every table of ``reproduction.md`` checked
cell by cell against ``reproduction.json``'s sections, every other number in it found in the
JSON, and the headline numbers equal to the sub-folders' own: the found study's
``summary.json``, and ``stats.compare`` of two studies' ``results.jsonl``); every linked image
must be a real PNG; a second ``--resume`` must touch nothing; a run killed twice and resumed
must give the same JSON as one never killed (timing and provenance aside). The stag hunt once,
with the same document checks (the room's smoke reproduction takes minutes, so it is left to
the command line). And the medium plan of every game, without training.
"""

from __future__ import annotations

import json
import os
import re
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from tests.conftest import ROOT
from training.study.stats import compare

ARGS = ["reproduce", "hallway", "--scale", "smoke", "--executor", "serial"]
VOLATILE = {"provenance", "wall_seconds"}
NUMBER = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def _cli(*args: str, timeout: float = 240) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "training.cli", *args]
    return subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)


def _stable(data: Any) -> Any:
    """``data`` without the keys that say when, where and how long."""
    if isinstance(data, dict):
        return {k: _stable(v) for k, v in data.items() if k not in VOLATILE}
    if isinstance(data, list):
        return [_stable(v) for v in data]
    return data


def _cell(value: Any) -> str:
    """The document's cell format, written out again here (not imported) on purpose."""
    if value is None:
        return "–"
    if value is True or value is False:
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4f}"
    return str(value)


def _tables(md: str) -> list[list[list[str]]]:
    """Every markdown table (rows of cells, the separator row dropped), in order."""
    tables, current = [], None
    for line in md.splitlines():
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if current is None:
                current = []
                tables.append(current)
            if not all(re.fullmatch(r"-+", c) for c in cells):
                current.append(cells)
        else:
            current = None
    return tables


@pytest.fixture(scope="module")
def done(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("reproduce") / "hallway"
    result = _cli(*ARGS, "--out", str(out))  # about 30 s on the 2-core machine
    assert result.returncode == 0, result.stderr[-3000:]
    assert f"wrote {out / 'reproduction.md'}" in result.stdout
    return out


def test_the_folder_holds_every_part(done: Path) -> None:
    data = json.loads((done / "reproduction.json").read_text())
    assert (done / "tune" / "summary.json").is_file()
    roles = {s["role"] for s in data["studies"].values()}
    assert roles == {"found", "weights", "contrast", "sweep", "ablation"}
    for key in data["studies"]:
        assert (done / "studies" / key / "summary.json").is_file()
    sweep = data["sweep"]["genes"]
    assert set(sweep) == {"gamma_sharon", "gamma_diana"}
    assert [p["value"] for p in sweep["gamma_sharon"]] == [0.0, 0.03, 0.3, 0.7, 0.9, 0.99, 1.0]
    assert data["comparisons"][1]["a_label"] == "w = 0.2"
    assert data["comparisons"][1]["b_label"] == "w = 0.8"
    ablations = {a["name"]: a["status"] for a in data["ablations"]}
    assert ablations["games side by side, updates summed"] == "not applicable"
    assert ablations["shared HLP: synchronous update of all robots against a sequential one"] == (
        "not applicable"
    )
    assert ablations["clipping of exploration"] == "run"
    (clip,) = [a for a in data["ablations"] if a["status"] == "run"]
    assert [row["setting"] for row in clip["rows"]] == [True, False]
    unclipped = clip["rows"][1]["a"]
    assert unclipped.startswith("smoke-clip_exploration_false-")
    config = json.loads((done / "studies" / unclipped / "config.json").read_text())
    assert config["experiment"]["learner"]["clip_exploration"] is False


def _check_document(folder: Path) -> None:
    """Every table of reproduction.md is its JSON's, cell by cell; every other number in it
    is in the JSON; the headline numbers are the sub-folders' own."""
    data = json.loads((folder / "reproduction.json").read_text())
    md = (folder / "reproduction.md").read_text()
    sessions = data["provenance"]["sessions"]
    expected = [[["session started", "commit", "machine"]]]
    expected[0] += [[s["date"], s["commit"], s["machine"]] for s in sessions]
    for section in data["sections"]:
        for table in section["tables"]:
            expected.append([table["columns"], *([_cell(v) for v in r] for r in table["rows"])])
    assert _tables(md) == expected
    text = json.dumps(data, ensure_ascii=False)
    prose = "\n".join(line for line in md.splitlines() if not line.startswith("|"))
    for number in NUMBER.findall(prose):
        assert number in text, f"{number!r} in the prose of reproduction.md is not in the JSON"
    found = data["studies"][data["found"]]
    summary = json.loads((folder / found["folder"] / "summary.json").read_text())
    assert found["stats"]["iqm"] == summary["iqm"] and found["stats"]["iqr"] == summary["iqr"]
    assert f"| {_cell(summary['iqm'])} |" in md
    for c in data["comparisons"]:
        scores = []
        for key in (c["a"], c["b"]):
            lines = (folder / "studies" / key / "results.jsonl").read_text().splitlines()
            records = sorted((json.loads(line) for line in lines), key=lambda r: r["run"])
            scores.append([r["fitness"] for r in records])
        assert c["p_a_gt_b"] == compare(*scores)["probability_of_improvement"]


def _check_images(folder: Path) -> None:
    md = (folder / "reproduction.md").read_text()
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert len(links) >= 4  # GA, histogram, contrasts, sweep
    for link in links:
        data = (folder / link).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR", link
        width, height = struct.unpack(">II", data[16:24])
        assert width > 100 and height > 100, link
    videos = re.findall(r"\]\(([^)]+\.mp4)\)", md)
    assert len(videos) == 1  # the found genes' typical run, beside its selfish counterfactual
    data = (folder / videos[0]).read_bytes()
    assert data[4:8] == b"ftyp" and len(data) > 10_000, videos[0]


def test_every_number_in_the_document_is_the_jsons(done: Path) -> None:
    _check_document(done)


def test_every_linked_image_is_a_png(done: Path) -> None:
    _check_images(done)


def test_a_second_resume_does_nothing(done: Path) -> None:
    before = {p: (p.read_bytes(), p.stat().st_mtime_ns) for p in done.rglob("*") if p.is_file()}
    result = _cli("reproduce", "hallway", "--resume", str(done), "--executor", "serial")
    assert result.returncode == 0, result.stderr[-3000:]
    assert "nothing to do" in result.stdout
    after = {p: (p.read_bytes(), p.stat().st_mtime_ns) for p in done.rglob("*") if p.is_file()}
    assert after == before


def test_redraw_writes_the_same_document_from_the_run_folders(done: Path, tmp_path: Path) -> None:
    """--redraw trains nothing: the studies stay byte-identical, the JSON is the same but for
    the session it adds, and the document still reads every number from it."""
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(done, copy)
    studies = {p: p.read_bytes() for p in (copy / "studies").rglob("*") if p.is_file()}
    (copy / "reproduction.md").write_text("stale")
    result = _cli("reproduce", "hallway", "--resume", str(copy), "--redraw")
    assert result.returncode == 0, result.stderr[-3000:]
    assert (copy / "reproduction.md").read_text() != "stale"
    assert {p: p.read_bytes() for p in (copy / "studies").rglob("*") if p.is_file()} == studies
    again = json.loads((copy / "reproduction.json").read_text())
    whole = json.loads((done / "reproduction.json").read_text())
    assert _stable(again) == _stable(whole)
    assert len(again["provenance"]["sessions"]) == len(whole["provenance"]["sessions"]) + 1
    _check_document(copy)
    _check_images(copy)
    refused = _cli("reproduce", "hallway", "--redraw")
    assert refused.returncode == 2 and "--redraw needs --resume DIR" in refused.stderr


def _kill_when(proc: subprocess.Popen, ready: Any) -> None:
    deadline = time.monotonic() + 120
    while not ready():
        assert proc.poll() is None, "reproduce ended before it could be killed"
        assert time.monotonic() < deadline
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    assert proc.wait(timeout=30) == -signal.SIGKILL


def test_kill_and_resume_gives_the_same_json(done: Path, tmp_path: Path) -> None:
    """Killed inside the GA, resumed, killed again among the studies, resumed to the end."""
    out = tmp_path / "killed"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    start = [sys.executable, "-m", "training.cli", *ARGS, "--out", str(out)]
    resume = [sys.executable, "-m", "training.cli", "reproduce", "hallway", "--resume", str(out)]
    resume += ["--executor", "serial"]
    history, studies = out / "tune" / "history.jsonl", out / "studies"

    def in_tune() -> bool:
        return history.is_file() and history.read_bytes().count(b"\n") >= 1

    def among_studies() -> bool:
        return studies.is_dir() and len(list(studies.glob("*/results.jsonl"))) >= 3

    for cmd, ready in ((start, in_tune), (resume, among_studies)):
        with (tmp_path / "stderr").open("wb") as log:
            proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=log)
        _kill_when(proc, ready)
        assert not (out / "reproduction.md").exists()
    result = _cli("reproduce", "hallway", "--resume", str(out), "--executor", "serial")
    assert result.returncode == 0, result.stderr[-3000:]
    killed = json.loads((out / "reproduction.json").read_text())
    whole = json.loads((done / "reproduction.json").read_text())
    assert _stable(killed) == _stable(whole)
    assert len(killed["provenance"]["sessions"]) == 3


def test_resume_refuses_another_scale(done: Path) -> None:
    result = _cli("reproduce", "hallway", "--resume", str(done), "--scale", "quick")
    assert result.returncode == 2
    assert "reproduce folder has --scale 'smoke', not 'quick'" in result.stderr


@pytest.mark.parametrize(
    ("game", "contrasts", "sweep", "ablation"),
    [("hallway", 3, 14, 1), ("stag_hunt", 2, 21, 2), ("room", 2, 7, 3)],
)
def test_the_plan_of_each_game(game: str, contrasts: int, sweep: int, ablation: int) -> None:
    """The medium plan: found genes at medium (50 runs), w = 0.9 and the contrasts at medium
    (10 runs), the sweep at quick (4 runs a point), each ablation at quick (10 runs a side; the
    config's own side is one study shared by every ablation)."""
    from training.config import load_game_experiment
    from training.games import get_game
    from training.study.reproduce import plan_studies, unique

    learning = get_game(game)
    found = {g: 0.5 for g in learning.genes}
    quick = load_game_experiment(learning, "quick")
    studies = plan_studies(learning, "medium", found, 50, quick)
    by_role: dict[str, list[Any]] = {}
    for study in studies:
        by_role.setdefault(study.role, []).append(study)
    assert [(s.scale, s.runs) for s in by_role["found"]] == [("medium", 50)]
    assert [(s.scale, s.runs, s.genes["w"]) for s in by_role["weights"]] == [("medium", 10, 0.9)]
    assert len(by_role["contrast"]) == contrasts
    assert {(s.scale, s.runs) for s in by_role["contrast"]} == {("medium", 10)}
    assert len(by_role["sweep"]) == sweep and {s.runs for s in by_role["sweep"]} == {4}
    ablations = by_role["ablation"]
    assert len(ablations) == 4 * ablation  # 2 settings x the 2 sides of the headline contrast
    switched = {s.overrides for s in ablations if s.overrides}
    expected = {
        "hallway": {("learner.clip_exploration=false",)},
        "stag_hunt": {("learner.games_per_run=1",), ("learner.clip_exploration=false",)},
        "room": {
            ("learner.games_per_run=1",),
            ('learner.hlp_update="sequential"',),
            ("learner.clip_exploration=false",),
        },
    }
    assert switched == expected[game]
    # the config's own side is one study per headline side, whichever ablation plans it
    assert len(unique(studies)) == len(studies) - 2 * (ablation - 1)


def test_the_stag_hunt_at_smoke_scale(tmp_path: Path) -> None:
    """The hierarchical side end to end (about 25 s), on the process executor: goals per agent
    and the games_per_run ablation, and the same checks of the document."""
    out = tmp_path / "stag"
    cache = f"learner.llp.cache={tmp_path / 'llp'}"
    args = ["reproduce", "stag_hunt", "--scale", "smoke", "--workers", "2", "--set", cache]
    result = _cli(*args, "--out", str(out))
    assert result.returncode == 0, result.stderr[-3000:]
    _check_document(out)
    _check_images(out)
    data = json.loads((out / "reproduction.json").read_text())
    goals = data["studies"][data["found"]]["measures"]["goal_fraction"]
    assert set(goals) == {"nora", "jean", "ivan"}
    assert all(sum(g.values()) == pytest.approx(1.0) for g in goals.values())
    run = {a["switch"]: a for a in data["ablations"] if a["status"] == "run"}
    assert set(run) == {"learner.games_per_run", "learner.clip_exploration"}
    assert [row["setting"] for row in run["learner.games_per_run"]["rows"]] == [8, 1]
    assert [row["setting"] for row in run["learner.clip_exploration"]["rows"]] == [True, False]
