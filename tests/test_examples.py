"""The worked example of docs/extending.md: a robot and a game variant added from outside."""

from __future__ import annotations

import json

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from tests.conftest import ROOT, run_cli


@pytest.fixture(scope="module")
def heavy():
    import examples.heavy_hallway as heavy

    heavy.register()
    return heavy


def test_example_robot_and_env_pass_the_conformance_suite(heavy):
    from altruism_mj import envs

    assert "heavy_hallway-v0" in envs.registered()
    env = envs.make("heavy_hallway")
    parallel_api_test(env, num_cycles=200)
    np.testing.assert_allclose(env._batch.sim.model.body_mass[1:], 2.0, atol=0.01)


def test_example_game_keeps_the_altruism_tests_meaningful(heavy):
    from altruism_mj.games.hallway import HallwayBatch, full_speed, wait_for_partner
    from altruism_mj.games.hallway.testset import hallway_tests
    from altruism_mj.play import play

    config = heavy.heavy_config()
    starts = hallway_tests()
    assert play(HallwayBatch, config, starts, wait_for_partner).success.mean() >= 0.95
    assert play(HallwayBatch, config, starts, full_speed).success.mean() == 0.0


def test_example_game_trains_through_the_registry(heavy):
    from training.config import load_game_experiment
    from training.games import get_game, train_and_test

    game = get_game("heavy_hallway")
    # through the config loader, as the CLI reads it (it resolves the experiment's annotations)
    exp = load_game_experiment(game, None, ["train.episodes=300"])
    assert exp.game.robot == heavy.ROBOT and exp.train.episodes == 300
    genes = {"gamma_sharon": 0.995, "gamma_diana": 0.995, "w": 0.5, "sigma": 0.5}
    results = train_and_test("heavy_hallway", exp, [genes], np.random.SeedSequence(1).spawn(1))
    assert 0.0 <= results[0].fitness <= 1.0 and results[0].env_steps > 0


def test_a_user_robot_file_drives_the_builtin_game_from_the_cli(tmp_path):
    robot = ROOT / "examples" / "heavy_hallway" / "heavy_slider.xml"
    out = tmp_path / "run"
    args = ["--set", f"game.robot={robot!s}", "--set", "train.episodes=20", "--out", str(out)]
    result = run_cli("train", "hallway", *args)
    assert result.returncode == 0, result.stderr
    config = json.loads((out / "config.json").read_text())
    assert config["experiment"]["game"]["robot"] == str(robot)
