"""The altruism measures in every summary (issue 14, phase 2): train, evaluate, repeat, report.

The blocks written by the commands are recomputed here from the saved weights with
:func:`altruism_mj.altruism.measure` called directly (not through the code that wrote them),
and must agree exactly; the hierarchical games' selfish counterfactuals keep the learned
low-level steering.
"""

from __future__ import annotations

import json
import shutil
from importlib import import_module

import numpy as np
import pytest

from altruism_mj.altruism import measure, run_of_env
from altruism_mj.games import game_spec
from altruism_mj.play import play
from tests.conftest import run_cli
from training.config import load_game_experiment
from training.games import get_game
from training.run.commands import hyper_genes, train_run
from training.run.folder import RunFolder
from training.run.report import write_report

TINY = {"hallway": 300, "stag_hunt": 400, "room": 40}  # episodes: enough to pass some games


def _normal(data):
    return json.loads(json.dumps(data))


@pytest.fixture(scope="module", params=sorted(TINY))
def trained(request, tmp_path_factory):
    """A tiny train folder of each game, two runs."""
    game = get_game(request.param)
    exp = load_game_experiment(game, "quick", [f"train.episodes={TINY[game.name]}", "train.runs=2"])
    out = tmp_path_factory.mktemp(game.name) / "train"
    train_run(game, exp, hyper_genes(game, exp), 5, out, show_progress=False)
    return RunFolder.open(out)


def _recompute(folder: RunFolder):
    """The measures from the saved weights, by altruism.measure and the game's own modules."""
    game, exp = folder.game, folder.experiment
    module = import_module(f"training.games.{game.name}.learning")
    spec = game_spec(game.name)
    actor = folder.weights()["actor"]
    starts = spec.test_starts(exp.test_version)
    runs = actor.shape[0]

    def make_policy(n):
        return module.greedy_policy(exp, actor[run_of_env(n, runs, len(starts))])

    selfish = getattr(module, "selfish_policy", None)
    return measure(
        spec,
        exp.game,
        starts,
        make_policy,
        w=exp.hyper.w,
        runs=runs,
        make_selfish=None if selfish is None else (lambda n: selfish(exp, n)),
        selfish_name=spec.selfish
        if selfish is None
        else f"{spec.selfish} (with the learned low-level steering)",
        nthread=1,
    )


def test_the_train_summary_holds_the_measures_of_its_saved_weights(trained):
    summary = trained.summary()
    block = summary["altruism"]
    again = _recompute(trained)
    run = summary["best_run"]
    assert block["run"] == run
    assert _normal({k: v for k, v in block.items() if k not in ("run", "per_run")}) == _normal(
        again.to_dict(run)
    )
    assert [a["altruism_rate"] for a in block["per_run"]] == [
        _normal(again.aggregate(r))["altruism_rate"] for r in range(2)
    ]
    # the actual games of the measure are the test games the fitness counts
    assert again.passed.astype(int).tolist() == summary["passed"]
    assert block["passed"] == sum(summary["passed"][run])
    # every agent's cost and benefit, by term, for every test game
    game = block["games"][0]
    assert len(block["games"]) == summary["n_tests"]
    assert set(game["cost_terms"]) == set(game_spec(trained.game.name).individual_terms)
    assert set(summary["measure_seconds"]) == {"altruism", "floor"}


def test_the_floor_is_an_untrained_learner_on_the_test_set(trained):
    summary = trained.summary()
    floor = summary["floor"]
    zero = np.zeros_like(trained.weights()["actor"][:1])
    passed = trained.game.evaluate(trained.experiment, zero).passed
    assert floor["passed"] == int(passed.sum()) == 0  # every shipped set: 0 of N untrained
    assert floor["n_tests"] == summary["n_tests"]
    assert floor["test_version"] == summary["test_version"]
    assert floor["certified"] is (True if trained.game.name == "room" else None)


def test_a_room_robot_turned_selfish_keeps_the_learned_go_path():
    """An untrained HLP sends everyone along the learned go LLP: exactly the selfish
    counterpart, so every counterfactual replays the actual game (cost 0, no altruist); had the
    counterfactual driven the straight path, the games would differ."""
    from training.games import measure_altruism
    from training.games.room.learning import make_grid

    game = get_game("room")
    exp = load_game_experiment(game, "quick")
    zero = np.zeros((1, make_grid(exp).n_rules))
    measured = measure_altruism(game, exp, zero)
    np.testing.assert_array_equal(measured.cost, 0.0)
    np.testing.assert_array_equal(measured.benefit, 0.0)
    assert not measured.altruists.any() and not measured.passed.any()
    spec = game_spec("room")
    starts = spec.test_starts(exp.test_version)
    straight = play(spec.core, exp.game, starts, spec.policy("all_go", exp.game), nthread=1)
    assert not np.array_equal(straight.individual, measured.actual[0])


def test_the_stag_hunts_selfish_counterpart_steers_with_the_learned_llps():
    from altruism_mj.games.stag_hunt import BERRIES, STAG
    from training.games.stag_hunt import learning

    exp = load_game_experiment(get_game("stag_hunt"), "quick")
    llps = learning.low_level_policies(exp)
    xy = np.random.default_rng(0).uniform(0.0, 50.0, (7, 3, 2))
    targets = np.random.default_rng(1).choice([STAG, BERRIES], (7, 3))
    rows = np.where(targets == STAG, learning.STAG_LLP, learning.BERRIES_LLP)
    np.testing.assert_array_equal(learning.llp_steer(exp)(xy, targets), llps.heading(rows, xy))


def test_evaluate_and_report_show_the_block_and_old_folders_get_it(trained, tmp_path):
    old = tmp_path / "old"
    shutil.copytree(trained.path, old)
    summary = json.loads((old / "summary.json").read_text())
    expected = {k: summary.pop(k) for k in ("altruism", "floor")}
    (old / "summary.json").write_text(json.dumps(summary))
    # an old folder reports (the measures computed on the spot, and said so) ...
    report = write_report(old, test=0, contrast=False).read_text()
    assert "predates the measures" in report and "| altruism rate |" in report
    # ... and evaluate adds them to its summary, every other key unchanged
    result = run_cli("evaluate", str(old))
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout.splitlines()[-1])["added_to_summary"] == ["floor", "altruism"]
    after = json.loads((old / "summary.json").read_text())
    assert {k: after[k] for k in expected} == expected
    assert {k: v for k, v in after.items() if k not in expected} == summary
    again = run_cli("evaluate", str(old))
    assert json.loads(again.stdout.splitlines()[-1])["altruism_matches_summary"] is True


def test_report_shows_the_table_the_figure_and_the_selfish_contrast(trained):
    if trained.game.name != "hallway":
        pytest.skip("one game is enough for the report's shape")
    report = write_report(trained.path, test=0, contrast_runs=1).read_text()
    block = trained.summary()["altruism"]
    assert "### Altruism: who gave up what in every test game" in report
    assert f"| altruism rate | {block['altruism_rate']:.4f} |" in report
    assert "![altruism: cost against benefit](altruism.png)" in report
    data = (trained.path / "altruism.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert "| w = 0.5 (this folder) | 2 |" in report
    assert "| w = 1 (the same genes, 1 run(s)) | 1 |" in report
    contrast = json.loads((trained.path / "contrast_w1.json").read_text())
    assert contrast["key"]["genes"]["w"] == 1.0 and len(contrast["fitness_per_run"]) == 1
    # the contrast run 0 is the folder's run 0 retrained with w = 1 only: same seed
    game, exp = trained.game, trained.experiment
    genes = {**trained.summary()["genes"], "w": 1.0}
    again = game.train(exp, [genes], np.random.SeedSequence(trained.seed).spawn(1))
    assert contrast["fitness_per_run"][0] == float(game.evaluate(exp, again.actor).passed.mean())
    before = (trained.path / "contrast_w1.json").read_bytes()
    write_report(trained.path, test=0, contrast_runs=1)  # reused, not retrained
    assert (trained.path / "contrast_w1.json").read_bytes() == before


def test_a_repeat_records_every_run_and_aggregates_over_runs(tmp_path):
    out = tmp_path / "study"
    params = "gamma_sharon=0.995,gamma_diana=0.995,w=0.5,sigma=0.5"
    tiny = ["--set", "train.episodes=300", "--set", "repeat.runs_per_batch=2"]
    result = run_cli(
        "repeat", "hallway", "--params", params, "--runs", "3", *tiny,
        "--executor", "serial", "--out", str(out),
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    folder = RunFolder.open(out)
    records = sorted(folder.records(), key=lambda r: r["run"])
    summary = folder.summary()
    spec, exp = game_spec("hallway"), folder.experiment
    actors = np.stack([folder.run_actor(r["run"]) for r in records])
    from training.games.hallway.learning import greedy_policy

    starts = spec.test_starts(exp.test_version)
    again = measure(
        spec,
        exp.game,
        starts,
        lambda n: greedy_policy(exp, actors[run_of_env(n, 3, len(starts))]),
        w=0.5,
        runs=3,
        nthread=1,
    )
    for r, record in enumerate(records):
        assert _normal(record["altruism"]) == _normal(again.to_dict(r))
    block = summary["altruism"]
    assert block["runs_measured"] == 3
    rates = [r["altruism"]["altruism_rate"] for r in records if r["altruism"]["passed"]]
    assert block["altruism_rate"]["runs"] == len(rates)
    if rates:
        assert block["altruism_rate"]["mean"] == pytest.approx(np.mean(rates), abs=1e-12)
        assert {"low", "high", "method"} <= set(block["altruism_rate"]["mean_ci95"])
    costs = [r["altruism"]["over_passed_games"]["mean_cost"] for r in records]
    costs = [c for c in costs if c is not None]
    assert block["mean_cost_over_passed_games"]["runs"] == len(costs)
    assert summary["floor"]["passed"] == 0 and summary["floor"]["n_tests"] == 48
    reported = write_report(out, contrast=False).read_text()
    assert "### Altruism over runs" in reported and "| altruism rate |" in reported


def test_the_contact_rooms_selfish_counterpart_is_named_by_the_go_path_it_keeps():
    """The summaries and the videos say which go path the selfish counterfactual drives: the
    learned go LLP, or the scripted path (where it is the game's all-go itself)."""
    game = get_game("room_contact")
    spec = game_spec("room_contact")
    named = {
        go: game.selfish_name(load_game_experiment(game, "smoke", [f"learner.llp.go={go}"]))
        for go in ("recorded", "learned", "scripted")
    }
    assert named == {
        "recorded": f"{spec.selfish} (with the learned go LLP test set v2 records)",
        "learned": f"{spec.selfish} (with the learned go LLP)",
        "scripted": f"{spec.selfish} (with the scripted go path)",
    }
    assert get_game("room").selfish_name(load_game_experiment(get_game("room"), "smoke")) == (
        f"{game_spec('room').selfish} (with the learned low-level steering)"
    )
