"""The learning side of the game contract, checked for every registered game.

Every game's ``GameLearning`` trains, tests and reports through the same calls; a game
registered from outside (``ALTRUISM_MJ_PLUGINS=examples.merge``) is checked by these tests
unchanged. Tiny runs use the smallest config the game ships (smoke, tiny, then quick; its
defaults when it ships none) with few episodes.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from tests.conftest import run_cli
from training.config import load_game_experiment, shipped_config
from training.games import game_names, get_game, train_and_test

GAMES = [get_game(name) for name in game_names()]
IDS = [g.name for g in GAMES]
TINY = ["train.episodes=12", "train.runs=2"]

#: Quick-config fitness at seed 0 (``altruism-mj train GAME --config quick --seed 0``), measured
#: on the 2-core development machine, mujoco 4.0.1; training is deterministic on one machine
#: and one MuJoCo version, so these are exact. The room is on test set v2 (certified against
#: the learned go LLP; 0.673 on v1 with the same weights).
PINNED_QUICK = {"hallway": 47 / 48, "stag_hunt": 26 / 30, "room": 30 / 55}


#: the configs tiny runs start from, smallest first (the built-ins ship smoke, merge tiny)
SMALLEST_FIRST = ("smoke", "tiny", "quick")


def _smallest_scale(game) -> str | None:
    return next((s for s in SMALLEST_FIRST if shipped_config(game, s) is not None), None)


def _tiny(game):
    return load_game_experiment(game, _smallest_scale(game), TINY)


def _genes(game, exp):
    return {g: float(getattr(exp.hyper, g)) for g in game.genes}


@pytest.mark.parametrize("game", GAMES, ids=IDS)
def test_train_and_test_round_trip_and_shapes(game):
    exp = _tiny(game)
    genes = _genes(game, exp)
    seeds = np.random.SeedSequence(7).spawn(2)
    results = train_and_test(game.name, exp, [genes, genes], seeds, keep_weights=True)
    assert len(results) == 2
    actor = np.stack([r.actor for r in results])
    rollout = game.evaluate(exp, actor)
    n_tests = rollout.passed.shape[1]
    assert rollout.passed.shape == (2, n_tests) and n_tests > 0
    for r, passed in zip(results, rollout.passed, strict=True):
        assert r.passed == passed.tolist()
        assert r.fitness == pytest.approx(passed.mean())
        assert r.env_steps > 0 and np.isfinite(r.actor).all()


@pytest.mark.parametrize("game", GAMES, ids=IDS)
def test_a_run_depends_only_on_its_genes_and_seed(game):
    exp = _tiny(game)
    genes = _genes(game, exp)
    other = {**genes, "w": 1.0 - genes["w"]} if "w" in genes else genes
    seeds = np.random.SeedSequence(11).spawn(2)
    pair = train_and_test(game.name, exp, [other, genes], seeds, keep_weights=True)
    alone = train_and_test(game.name, exp, [genes], seeds[1:], keep_weights=True)
    again = train_and_test(game.name, exp, [genes], seeds[1:], keep_weights=True)
    np.testing.assert_array_equal(pair[1].actor, alone[0].actor)
    np.testing.assert_array_equal(alone[0].actor, again[0].actor)
    assert pair[1].passed == alone[0].passed == again[0].passed


@pytest.mark.parametrize("game", GAMES, ids=IDS)
def test_the_cli_trains_evaluates_reports_and_renders_a_tiny_run(game, tmp_path):
    out = tmp_path / "run"
    smallest = _smallest_scale(game)
    scale = ["--config", smallest] if smallest is not None else []
    tiny = [arg for pair in (("--set", s) for s in TINY) for arg in pair]
    done = run_cli("train", game.name, *scale, *tiny, "--seed", "3", "--out", str(out))
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["game"] == game.name and summary["runs"] == 2
    with np.load(out / "weights.npz") as weights:
        assert weights["actor"].shape[0] == 2 and np.isfinite(weights["actor"]).all()
        assert weights["success"].shape == (2, 12)
    evaluated = run_cli("evaluate", str(out))
    assert evaluated.returncode == 0, evaluated.stderr
    result = json.loads(evaluated.stdout.strip().splitlines()[-1])
    assert result["matches_summary"] is True and result["fitness"] == summary["fitness"]
    # One contrast run is enough to cover the selfish contrast; the folder has two.
    reported = run_cli("report", str(out), "--contrast-runs", "1")
    assert reported.returncode == 0, reported.stderr
    report = (out / "report.md").read_text()
    images = re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", report)
    assert images, "the report links no figure"
    for image in images:
        assert (out / image).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", image
    _check_render(game, out, tmp_path / "test_1.mp4")


def _check_render(game, run, video) -> None:
    """A game with a replay renders a test game to a non-blank MP4 of the asked size; one
    without says so in one line."""
    args = ["render", str(run), "--test", "1", "--out", str(video), "--fps", "5"]
    rendered = run_cli(*args, "--size", "160x120")
    if game.replay is None:
        assert rendered.returncode == 2 and "has no replay" in rendered.stderr
        return
    assert rendered.returncode == 0, rendered.stderr
    import imageio.v2 as imageio

    with imageio.get_reader(video) as reader:
        first, count = reader.get_data(0), reader.count_frames()
    assert first.shape == (120, 160, 3) and first.std() > 5.0 and count > 2


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(PINNED_QUICK))
def test_quick_training_at_seed_0_gives_the_pinned_fitness(name):
    """Also the learning acceptance of each game's quick config (the hallway's >= 0.9 at seed 0,
    `altruism-mj train hallway --config quick --seed 0`): the exact value, not a bound."""
    game = get_game(name)
    exp = load_game_experiment(game, "quick")
    genes = _genes(game, exp)
    [result] = train_and_test(name, exp, [genes], [np.random.SeedSequence(0).spawn(1)[0]])
    assert result.fitness == pytest.approx(PINNED_QUICK[name], abs=1e-12)
