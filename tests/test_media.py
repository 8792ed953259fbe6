"""Videos, GIFs, key frames, vector figures and LaTeX tables, read back from the files (issue 16).

One tiny hallway run (trained in about a second) is rendered at small sizes, except where the
size is the point; the HUD is checked against the same frames rendered without it, and the
labels against MuJoCo's own segmentation of the frame.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest
from PIL import Image

from altruism_mj.captions import Played, captions_of
from altruism_mj.errors import AltruismError
from altruism_mj.games import game_spec
from altruism_mj.games.stag_hunt.captions import goals as stag_hunt_goals
from altruism_mj.gl import offscreen_renderer
from altruism_mj.hud import SIZES, Painter, View, font
from altruism_mj.play import play
from altruism_mj.video import anchors, frames, key_frames, parse_size, video_clock, write
from training.config import load_experiment
from training.games import get_game
from training.games.hallway.learning import GENES, HallwayExperiment
from training.run.commands import train_run
from training.run.latex import write_latex
from training.run.plots import figure_format, plot_ga_fitness
from training.run.report import write_report
from training.run.video import Options, panels, play_test, render_test

SMALL = (320, 180)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A trained hallway folder: 2 runs of 30 episodes, with its summary and altruism block."""
    exp = load_experiment(
        HallwayExperiment,
        None,
        ["train.episodes=30", "train.runs=2", "game.max_episode_seconds=20.0"],
    )
    out = tmp_path_factory.mktemp("media") / "train"
    genes = {g: float(getattr(exp.hyper, g)) for g in GENES}
    return train_run(get_game("hallway"), exp, genes, 3, out, show_progress=False)


def _panels(folder, test=1, compare=None, agent=None):
    game, exp = folder.game, folder.experiment
    games, titles = play_test(game, exp, folder.weights()["actor"][0], test, compare, agent)
    return panels(game, exp, games, titles, test, 0, agent)


def _meta(path: Path) -> dict:
    with imageio.get_reader(path) as reader:
        meta = reader.get_meta_data()
        meta["count"] = reader.count_frames()
        meta["first"] = reader.get_data(0)
    return meta


def test_sizes_are_parsed_or_refused_in_one_line():
    assert parse_size("1280x720") == (1280, 720) and parse_size(" 640X360 ") == (640, 360)
    for bad, needle in (
        ("1280", "is not WIDTHxHEIGHT"),
        ("1281x720", "must be even"),
        ("32x32", "out of range"),
        ("9000x720", "out of range"),
    ):
        with pytest.raises(AltruismError, match=needle) as error:
            parse_size(bad)
        assert "\n" not in str(error.value)


def test_cli_defaults_and_one_line_errors(run, tmp_path, capsys):
    from training.cli import build_parser, main

    args = build_parser().parse_args(["render", "x"])
    assert (args.size, args.fps, args.hud, args.trails, args.compare) == (
        "1280x720", 30, True, False, None,
    )  # fmt: skip
    for extra, needle in (
        (["--size", "big"], "--size 'big' is not WIDTHxHEIGHT"),
        (["--camera", "nowhere"], "camera 'nowhere' (available: top, angled, follow, frame)"),
        (["--compare", "selfish", "--agent", "bob"], "--agent 'bob' is not an agent"),
    ):
        code = main(["render", str(run.path), "--test", "1", "--size", "160x90", *extra,
                     "--out", str(tmp_path / "x.mp4")])  # fmt: skip
        lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
        assert code == 2 and len(lines) == 1 and needle in lines[0], lines
    assert not (tmp_path / "x.mp4").exists()


def test_mp4_is_h264_yuv420p_of_the_asked_size_and_length(run, tmp_path):
    out = tmp_path / "hud.mp4"
    written = render_test(run.game, run.experiment, run.weights()["actor"][0], 1, out,
                          Options(size=SMALL, fps=10))  # fmt: skip
    laid = _panels(run)
    expected = len(video_clock(laid, 10, Options().hold))
    meta = _meta(out)
    assert meta["codec"] == "h264" and meta["pix_fmt"].startswith("yuv420p")
    assert meta["size"] == SMALL and meta["first"].shape == (SMALL[1], SMALL[0], 3)
    assert meta["count"] == written.frames == expected
    assert meta["first"].std() > 5.0  # a rendered scene, not a blank frame


def test_the_default_size_is_1280x720_and_the_labels_are_large_enough(run, tmp_path):
    """The size is the point here: a key frame at the default size, every HUD text at least
    16 px high there (the fonts scale with the frame's height)."""
    laid = _panels(run)
    regions: list = []
    [frame] = list(frames(laid, Options().size, 30, "follow", True, False, 1.5, regions, [-1]))
    assert frame.shape == (720, 1280, 3) and len(regions[0]) > 8
    assert min(SIZES.values()) >= 16
    assert [Painter(1280, 720).px(v) for v in SIZES.values()] == list(SIZES.values())
    assert font(Painter(640, 360).px(SIZES["tag_state"])).size == SIZES["tag_state"] // 2


def test_hud_differs_from_no_hud_only_inside_its_boxes(run, tmp_path):
    """Key frames (PNG, lossless) with and without the HUD: the pixels that differ all lie in
    the boxes the HUD reported drawing, and the HUD did draw (names, clock, verdict)."""
    laid = _panels(run)
    clock = video_clock(laid, 10, 1.5)
    pick = [0, len(clock) // 2, len(clock) - 1]
    regions: list = []
    on = list(frames(laid, SMALL, 10, "follow", True, False, 1.5, regions, pick))
    off = list(frames(laid, SMALL, 10, "follow", False, False, 1.5, None, pick))
    for name, images in (("hud", on), ("plain", off)):
        Image.fromarray(key_frames(images, gap=0)).save(tmp_path / f"{name}.png")
    hud = np.asarray(Image.open(tmp_path / "hud.png"))
    plain = np.asarray(Image.open(tmp_path / "plain.png"))
    changed = (hud != plain).any(axis=2)
    allowed = np.zeros_like(changed)
    columns = 2
    for i, boxes in enumerate(regions):
        r, c = divmod(i, columns)
        for x0, y0, x1, y1 in boxes:
            top, left = r * SMALL[1], c * SMALL[0]
            allowed[top + y0 : top + y1, left + x0 : left + x1] = True
    assert changed.sum() > 500  # the HUD is there
    assert not (changed & ~allowed).any(), "the HUD changed pixels outside its boxes"


def test_labels_sit_on_their_bodies_as_mujoco_draws_them(run):
    """The HUD's projection puts each agent's anchor on a pixel that MuJoCo's segmentation
    render says belongs to that agent's body."""
    laid = _panels(run)
    panel = laid[0]
    model, qpos = panel.model, panel.qpos[len(panel.qpos) // 2]
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    points = anchors(model, qpos[None], panel.agents)[0]
    for camera in ("angled", "top"):
        with offscreen_renderer(model, SMALL[1] * 2, SMALL[0] * 2) as renderer:
            renderer.update_scene(data, camera=camera)
            view = View.of(renderer.scene, SMALL[0] * 2, SMALL[1] * 2)
            renderer.enable_segmentation_rendering()
            segment = renderer.render()[..., 0]
        uv, inside = view.project(points)
        assert inside.all()
        for agent, (u, v) in zip(panel.agents, uv, strict=True):
            geom = segment[int(v), int(u)]
            body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[geom])
            assert body.startswith(f"{agent}/"), (camera, agent, body)


def test_compare_is_two_panels_on_one_clock_and_the_measures_counterfactual(run, tmp_path):
    out = tmp_path / "compare.mp4"
    actor = run.weights()["actor"]
    summary = run.summary()
    best = summary["best_run"]
    written = render_test(run.game, run.experiment, actor[best], 1, out,
                          Options(size=SMALL, fps=5, compare="selfish"))  # fmt: skip
    meta = _meta(out)
    assert meta["size"] == (2 * SMALL[0], SMALL[1]) and meta["count"] == written.frames
    assert meta["codec"] == "h264" and meta["pix_fmt"].startswith("yuv420p")
    # with one agent made selfish, the second panel is that agent's counterfactual in the
    # summary's altruism measures: the same R_ind for every agent
    record = summary["altruism"]["games"][1]
    for i, agent in enumerate(run.game.agents):
        games, titles = play_test(run.game, run.experiment, actor[best], 1, "selfish", agent)
        assert titles[1] == f"Selfish counterfactual: {agent} only"
        assert games[0].success == bool(summary["passed"][best][1])
        np.testing.assert_allclose(games[0].individual, record["r_ind"], rtol=0, atol=1e-9)
        assert games[1].individual[i] == pytest.approx(record["r_ind_selfish"][i], abs=1e-9)


def test_gif_is_small_and_strip_holds_the_key_frames(run, tmp_path):
    gif, strip = tmp_path / "game.gif", tmp_path / "game_frames.png"
    options = Options(size=SMALL, fps=5, gif=gif, gif_width=240, gif_fps=5, strip=strip)
    actor = run.weights()["actor"][0]
    render_test(run.game, run.experiment, actor, 1, tmp_path / "game.mp4", options)
    assert gif.stat().st_size < 500_000
    with Image.open(gif) as image:
        assert image.format == "GIF" and image.size[0] == 240 and image.n_frames > 5
    with Image.open(strip) as image:  # four key frames, two to a row
        assert image.size == (2 * SMALL[0] + 8, 2 * SMALL[1] + 8)


def test_write_streams_and_refuses_nothing_half_written(tmp_path):
    """A stream of plain frames: the MP4 has them all and no temp file is left behind."""
    ramp = (np.arange(64 * 96 * 3) % 251).astype(np.uint8).reshape(64, 96, 3)
    written = write((ramp for _ in range(7)), tmp_path / "ramp.mp4", fps=7)
    assert written.frames == 7 and _meta(tmp_path / "ramp.mp4")["count"] == 7
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ramp.mp4"]


def test_room_crashes_are_marked_where_they_happen_and_states_read_out():
    """Every robot going straight: the games that crash mark each crash inside the room, the
    crashed robots read "crashed" from then on, the others "exited #k"."""
    spec = game_spec("room")
    config = spec.config_type()
    starts = spec.test_starts(spec.test_version)[:6]
    played = play(spec.core, config, starts, spec.policy("all_go", config), record=True)
    model = spec.build_model(config)
    crashed = 0
    for env in range(len(starts)):
        game = Played.of(played, env)
        game.trace = {k: v[: game.frames] for k, v in game.trace.items()}
        caption = captions_of(spec).caption(game, config, model, spec.agents)
        rank, crash = game.outcome["exit_rank"], game.outcome["crash_step"]
        assert len(caption.events) == int((crash >= 0).sum())
        for when, mark in caption.events:
            assert mark.ring and 0 <= mark.pos[0] <= 10 and 0 <= mark.pos[1] <= 10.4
            assert 0 < when <= game.time[-1] + config.control_period
        last = caption.states[-1]
        for a in range(len(spec.agents)):
            expected = f"exited #{rank[a] + 1}" if rank[a] >= 0 else "crashed"
            if rank[a] >= 0 or crash[a] >= 0:
                assert last[a] == expected
        crashed += int((crash >= 0).any())
        assert caption.verdict[0] == game.success
    assert crashed > 0


def test_stag_hunt_goals_are_the_scripted_targets():
    """Straight-line scripts: the goal read from each heading is the script's target."""
    from altruism_mj.games.stag_hunt.core import nearest_two_hunt

    spec = game_spec("stag_hunt")
    config = spec.config_type()
    starts = spec.test_starts(spec.test_version)[:8]
    played = play(spec.core, config, starts, spec.policy("nearest_two_hunt", config), record=True)
    targets = nearest_two_hunt(config, starts)
    for env in range(len(starts)):
        game = Played.of(played, env)
        goals = stag_hunt_goals(game, config)[: game.steps]
        np.testing.assert_array_equal(goals, np.broadcast_to(targets[env], goals.shape))


def _booktabs(text: str) -> None:
    """The table parses as a booktabs tabular in a standalone document."""
    assert text.count("{") == text.count("}") and text.count("$") % 2 == 0
    assert r"\documentclass{article}" in text and r"\usepackage{booktabs}" in text
    match = re.search(r"\\begin\{tabular\}\{([lrc]+)\}(.*?)\\end\{tabular\}", text, re.S)
    assert match, "no tabular"
    columns, body = len(match[1]), match[2]
    rules = [r"\toprule", r"\midrule", r"\bottomrule"]
    positions = [body.index(rule) for rule in rules]
    assert positions == sorted(positions)
    rows = [r for r in re.split(r"\\\\\s*", body) if "&" in r or r.strip(" \n").isalnum()]
    for row in rows:
        cells = re.sub(r"\\(toprule|midrule|bottomrule)", "", row).split("&")
        assert len(cells) == columns, row
    assert not re.search(r"(?<!\\)[_%#]", re.sub(r"^%.*$", "", text, flags=re.M))


def _compiles(path: Path) -> None:
    if shutil.which("pdflatex") is None:
        return  # no TeX on this machine: the structure check above stands in
    done = subprocess.run(
        ["pdflatex", "-interaction=nonstopmode", "-halt-on-error", path.name],
        cwd=path.parent, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout[-2000:]


@pytest.fixture(scope="module")
def tune_folder(tmp_path_factory):
    """A GA of 2 iterations x 4 members of 10 episodes (about a second, serially)."""
    from training.study.executors import make_executor
    from training.study.tune import run_tune

    exp = load_experiment(
        HallwayExperiment,
        None,
        ["train.episodes=10", "game.max_episode_seconds=10.0", "ga.population=4",
         "ga.iterations=2", "ga.members_per_batch=4", "ga.elites=1"],
    )  # fmt: skip
    run_dir = tmp_path_factory.mktemp("tune") / "run"
    with make_executor("serial") as executor:
        run_tune("hallway", exp, 1, run_dir, executor, progress=False)
    return run_dir


GA_RECORDS = [
    {"iteration": i, "mean_fitness": 0.1 * i, "max_fitness": 0.2 * i, "best": {"fitness": 0.2 * i}}
    for i in range(3)
]


def test_pdf_and_svg_figures_and_latex_tables_of_a_train_folder(run):
    write_report(run.path, test=1, contrast=False, figure_format="pdf")
    report = (run.path / "report.md").read_text()
    pngs = re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", report)
    assert pngs
    for png in pngs:
        pdf = (run.path / png).with_suffix(".pdf")
        data = pdf.read_bytes()
        assert data.startswith(b"%PDF-") and data.rstrip().endswith(b"%%EOF"), pdf
        assert f"[{pdf.name}]({pdf.name})" in report
    with figure_format("svg"):  # the same writer, the other vector format
        svg = Path(plot_ga_fitness(GA_RECORDS, run.path / "ga.png")).with_suffix(".svg")
    assert ET.parse(svg).getroot().tag.endswith("svg")
    tables = write_latex(run.path)
    assert {t.name for t in tables} == {"table_genes.tex", "table_altruism.tex"}
    for table in tables:
        _booktabs(table.read_text())
        _compiles(table)


def test_latex_tables_of_the_ga(tune_folder):
    tables = write_latex(tune_folder)
    assert {t.name for t in tables} == {"table_ga.tex", "table_ga_genes.tex"}
    text = (tune_folder / "table_ga.tex").read_text()
    assert text.count(r" \\") == 3  # the header and two iterations
    for table in tables:
        _booktabs(table.read_text())
        _compiles(table)
    assert r"gamma\_sharon" in (tune_folder / "table_ga_genes.tex").read_text()


@pytest.fixture(scope="module")
def repeat_folder(tmp_path_factory):
    """A repeat study of 3 runs of 10 episodes (in-process, serially)."""
    from training.run.folder import RunFolder
    from training.study.executors import make_executor
    from training.study.repeat import COMMAND, run_repeat

    overrides = ["train.episodes=10", "game.max_episode_seconds=10.0", "repeat.runs=3",
                 "repeat.runs_per_batch=3"]  # fmt: skip
    exp = load_experiment(HallwayExperiment, None, overrides)
    genes = {g: float(getattr(exp.hyper, g)) for g in GENES}
    out = tmp_path_factory.mktemp("repeat") / "study"
    folder = RunFolder.create(out, COMMAND, "hallway", 2, exp, genes=genes)
    with make_executor("serial") as executor:
        run_repeat(folder, executor, progress=False)
    return out


def test_latex_tables_of_the_repeat_study(repeat_folder):
    tables = write_latex(repeat_folder)
    names = {t.name for t in tables}
    assert {"table_repeat.tex", "table_repeat_genes.tex", "table_repeat_altruism.tex"} == names
    for table in tables:
        _booktabs(table.read_text())
        _compiles(table)
    assert "Runs below 0.8" in (repeat_folder / "table_repeat.tex").read_text()
