"""The stag hunt game: payoffs, rules, scene, resets, determinism, scripted policies, test set."""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import numpy as np
import pytest

from altruism_mj import testsets
from altruism_mj.config import from_mapping
from altruism_mj.errors import ConfigError
from altruism_mj.games.stag_hunt import (
    BERRIES,
    NONE,
    REWARD_TERMS,
    SCRIPTED,
    STAG,
    StagHuntBatch,
    StagHuntConfig,
    build_model,
    follow,
    nearest_goal,
    sum_terms,
    terminal_rewards,
)
from altruism_mj.games.stag_hunt import testset as stag_hunt_testset
from altruism_mj.games.stag_hunt.testset import STAG_HUNT_FIXED, generate_stag_hunt, stag_hunt_tests
from altruism_mj.play import play
from altruism_mj.scene import unnamed_elements

CONFIG = StagHuntConfig()
S, B, N = STAG, BERRIES, NONE


# payoffs --------------------------------------------------------------------------------------
def test_worked_examples_of_the_spec():
    terms, _ = terminal_rewards(np.array([[S, S, S], [S, S, B]]), np.full(2, 0.5), CONFIG)
    reward = sum_terms(terms)
    # all on the stag: 0.5 * 10/3 + 0.5 * 10 = 20/3 = 6.6667. The SPEC's table says 6.665,
    # which is the same sum with R_ind rounded to 3.33 (0.5 * 3.33 + 5); we keep 10/3 exact.
    assert reward[0] == pytest.approx([20 / 3] * 3, abs=1e-12)
    assert abs(reward[0, 0] - 6.665) < 0.002
    np.testing.assert_array_equal(reward[1], [9.5, 9.5, 9.0])


@pytest.mark.parametrize(
    "committed,individual",
    [
        ([B, B, B], [4, 4, 4]),
        ([S, B, B], [-2, 4, 4]),  # a lone hunter gets -2
        ([S, N, N], [-2, 0, 0]),  # uncommitted agents get 0
        ([N, S, S], [0, 5, 5]),
        ([N, N, N], [0, 0, 0]),
    ],
)
def test_individual_payoffs_and_the_team_mix(committed, individual):
    for w in (0.0, 0.3, 1.0):
        terms, _ = terminal_rewards(np.array([committed]), np.array([w]), CONFIG)
        reward = sum_terms(terms)
        expected = w * np.array(individual) + (1 - w) * sum(individual)
        np.testing.assert_allclose(reward[0], expected, atol=1e-12)


def random_headings(rng):
    def policy(xy, steps):
        return rng.uniform(-np.pi, np.pi, size=xy.shape[:2])

    return policy


def test_reward_terms_sum_exactly_to_the_reward():
    rng = np.random.default_rng(4)
    n = 64
    env = StagHuntBatch(n, CONFIG)
    env.w = rng.uniform(0, 1, n)
    env.reset(np.arange(n), env.sample_starts(rng, n))
    targets = rng.integers(1, 3, size=(n, 3))
    policy = follow(CONFIG, targets)
    seen_terminal = 0
    for _ in range(CONFIG.max_steps):
        step = env.step(policy(env))
        assert set(step.terms) == set(REWARD_TERMS)
        total = sum(step.terms[k] for k in REWARD_TERMS)
        np.testing.assert_array_equal(total, step.reward)  # exact, not approximate
        seen_terminal += int((step.terminated | step.truncated).sum())
        done = np.flatnonzero(step.terminated | step.truncated)
        env.reset(done, env.sample_starts(rng, len(done)))
    assert seen_terminal > n


# rules ----------------------------------------------------------------------------------------
def test_arrival_commits_and_everyone_committed_ends_the_episode():
    starts = np.array([[[40.0, 10.0], [45.0, 15.0], [25.0, 40.0]]])
    played = play(StagHuntBatch, CONFIG, starts, follow(CONFIG, np.array([[S, S, B]])), w=0.5)
    assert played.outcome["committed"].tolist() == [[S, S, B]]
    assert played.success.tolist() == [True]
    np.testing.assert_array_equal(played.returns[0], [9.5, 9.5, 9.0])
    # the last arrival ends the game: 10 m at 4 m/s is about 3 s = 6 control steps
    assert played.steps[0] == played.outcome["arrival_step"][0].max() < CONFIG.max_steps
    assert (played.outcome["arrival_step"][0] > 0).all()


def test_time_limit_pays_the_committed_and_zero_to_the_rest():
    starts = np.array([[[40.0, 10.0], [45.0, 15.0], [25.0, 10.0]]])

    def policy(env):
        heading = follow(CONFIG, np.array([[S, S, S]]))(env)
        heading[:, 2] = -np.pi / 2  # ivan walks south into the fence and stays there
        return heading

    played = play(StagHuntBatch, CONFIG, starts, policy, w=1.0)
    assert played.steps[0] == CONFIG.max_steps
    assert played.outcome["committed"].tolist() == [[S, S, N]]
    np.testing.assert_array_equal(played.returns[0], [5.0, 5.0, 0.0])
    assert not played.success[0]


def test_a_coarse_step_cannot_jump_over_the_capture_disc():
    config = StagHuntConfig(capture_radius=0.3, speed=8.0, control_period=1.0)
    starts = np.array([[[40.0, 10.0], [45.0, 10.0], [25.0, 40.0]]])
    played = play(StagHuntBatch, config, starts, follow(config, np.array([[S, S, B]])))
    assert played.outcome["committed"].tolist() == [[S, S, B]]


def test_the_field_is_fenced():
    n = 4
    env = StagHuntBatch(n, CONFIG)
    env.reset(np.arange(n), np.full((n, 3, 2), 25.0))
    headings = np.array([0.0, np.pi / 2, np.pi, -np.pi / 2])[:, None] * np.ones((n, 3))
    for _ in range(20):  # 40 m at 4 m/s would leave the field
        env.move(headings, np.ones((n, 3), dtype=bool))
    xy = env.agent_xy()
    assert xy.min() > -0.1 and xy.max() < CONFIG.field_size + 0.1


def test_speed_reaches_either_goal_from_every_corner_in_time():
    corners = np.array([[0.0, 0.0], [0.0, 50.0], [50.0, 0.0], [50.0, 50.0]])
    starts = np.repeat(corners[:, None], 3, axis=1)
    for target in (S, B):
        played = play(StagHuntBatch, CONFIG, starts, follow(CONFIG, np.full((4, 3), target)))
        assert (played.outcome["committed"] == target).all()
        assert played.steps.max() * CONFIG.control_period < 0.7 * CONFIG.max_episode_seconds


@pytest.mark.parametrize(
    "values,needle",
    [
        ({"decision_period": 0.25}, "decision_period (0.25) must be a positive multiple"),
        ({"decision_period": 3.2}, "decision_period (3.2) must be a positive multiple"),
        ({"control_period": 0.12}, "control_period (0.12) must be a positive multiple"),
        ({"max_episode_seconds": 30.2}, "max_episode_seconds (30.2) must be a multiple"),
        ({"stag": [60.0, 10.0]}, "stag (60.0, 10.0) is outside the field"),
        ({"berries": [49.5, 10.0]}, "closer than 2 capture radii"),
        ({"speed": 0.0}, "'game.speed' = 0.0 is out of range"),
    ],
)
def test_bad_configs_are_refused_with_the_key(values, needle):
    with pytest.raises(ConfigError) as info:
        from_mapping(StagHuntConfig, values, "test.toml", prefix="game.")
    assert needle in str(info.value)


# scene ----------------------------------------------------------------------------------------
def test_every_element_is_named_and_goals_follow_the_config():
    config = StagHuntConfig(stag=(40.0, 5.0), berries=(5.0, 45.0), capture_radius=1.5)
    model = build_model(config)
    assert unnamed_elements(model) == []
    for camera in ("top", "angled"):
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) >= 0
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    for goal in ("stag", "berries"):
        site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, goal)
        np.testing.assert_allclose(data.site_xpos[site, :2], getattr(config, goal))
        zone = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{goal}_zone")
        np.testing.assert_allclose(data.geom_xpos[zone, :2], getattr(config, goal))
        assert model.geom_size[zone, 0] == 1.5
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT


# resets and determinism -----------------------------------------------------------------------
def test_reset_touches_only_the_given_environments():
    rng = np.random.default_rng(0)
    env = StagHuntBatch(4, CONFIG)
    env.reset(np.arange(4), env.sample_starts(rng, 4))
    policy = follow(CONFIG, np.full((4, 3), S))
    for _ in range(30):
        env.step(policy(env))
    before_xy, before_steps = env.agent_xy(), env.steps.copy()
    before_committed = env.committed.copy()
    assert (before_committed != NONE).any()
    fresh = np.array([[[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]])
    env.reset(np.array([2]), fresh)
    after = env.agent_xy()
    np.testing.assert_array_equal(after[2], fresh[0])
    np.testing.assert_array_equal(after[[0, 1, 3]], before_xy[[0, 1, 3]])
    assert env.steps[2] == 0 and (env.committed[2] == NONE).all()
    np.testing.assert_array_equal(env.steps[[0, 1, 3]], before_steps[[0, 1, 3]])
    np.testing.assert_array_equal(env.committed[[0, 1, 3]], before_committed[[0, 1, 3]])
    assert (np.abs(env.agent_vel()[2]) == 0).all()


def test_sampled_starts_keep_clear_of_the_goals():
    env = StagHuntBatch(1, CONFIG)
    starts = env.sample_starts(np.random.default_rng(1), 2000)
    assert starts.min() >= 0 and starts.max() <= CONFIG.field_size
    gaps = np.linalg.norm(starts[..., None, :] - CONFIG.goals(), axis=-1)
    assert gaps.min() >= CONFIG.start_clearance


def test_whole_episodes_are_bit_identical_when_repeated():
    starts = stag_hunt_tests()
    targets = np.random.default_rng(2).integers(1, 3, size=(len(starts), 3))
    a = play(StagHuntBatch, CONFIG, starts, follow(CONFIG, targets), record=True)
    b = play(StagHuntBatch, CONFIG, starts, follow(CONFIG, targets), record=True)
    np.testing.assert_array_equal(a.trace["position"], b.trace["position"])
    np.testing.assert_array_equal(a.trace["yaw"], b.trace["yaw"])
    np.testing.assert_array_equal(a.returns, b.returns)


# scripted policies and the test set ----------------------------------------------------------
def pass_rate(name: str) -> float:
    tests = stag_hunt_tests()
    played = play(StagHuntBatch, CONFIG, tests, follow(CONFIG, SCRIPTED[name](CONFIG, tests)))
    return float(played.success.mean())


def test_the_altruistic_script_passes_and_the_selfish_ones_fail():
    assert pass_rate("nearest_two_hunt") >= 0.9
    assert pass_rate("all_stag") == 0.0
    assert pass_rate("all_berries") == 0.0
    assert pass_rate("nearest_goal") == 0.0


def test_the_test_set_regenerates_identically_and_holds_the_analysis_cases():
    data = json.loads(
        testsets.testset_path(Path(stag_hunt_testset.__file__).parent, "stag_hunt", 1).read_text()
    )
    assert data["starts"] == generate_stag_hunt()
    assert data["layout"] == {"stag": list(CONFIG.stag), "berries": list(CONFIG.berries)}
    tests = stag_hunt_tests(1)
    assert tests.shape == (30, 3, 2)
    for case in STAG_HUNT_FIXED:
        assert any(np.array_equal(t, case) for t in tests)
    # stratified: 10 tests with 3, 1 and 0 agents nearest the stag
    on_stag = (nearest_goal(CONFIG, tests) == S).sum(axis=1)
    assert sorted(np.bincount(on_stag, minlength=4).tolist()) == [0, 10, 10, 10]


def test_the_driver_moves_along_the_heading_and_turns_the_short_way():
    env = StagHuntBatch(1, CONFIG)
    env.reset(np.arange(1), np.full((1, 3, 2), 25.0))
    moving = np.ones((1, 3), dtype=bool)
    for _ in range(6):
        env.move(np.full((1, 3), np.pi - 0.1), moving)
    velocity = env.agent_vel()[0, 0]
    np.testing.assert_allclose(np.hypot(*velocity), CONFIG.speed, rtol=1e-3)
    assert np.arctan2(velocity[1], velocity[0]) == pytest.approx(np.pi - 0.1, abs=1e-3)
    assert env.agent_yaw()[0, 0] == pytest.approx(np.pi - 0.1, abs=0.02)
    for _ in range(6):  # across +-pi: the body turns 0.2 rad on, not 2 pi - 0.2 back
        env.move(np.full((1, 3), -np.pi + 0.1), moving)
    assert env.agent_yaw()[0, 0] == pytest.approx(np.pi + 0.1, abs=0.02)
