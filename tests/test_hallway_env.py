"""The hallway core: physics, rewards, resets, naming, the test set and scripted policies."""

from __future__ import annotations

import numpy as np
import pytest

from altruism_mj.games.hallway import (
    REWARD_TERMS,
    HallwayBatch,
    HallwayConfig,
    build_model,
    full_speed,
    wait_for_partner,
    waiting_force,
)
from altruism_mj.games.hallway.testset import HALLWAY_SEED, generate_hallway, hallway_tests
from altruism_mj.play import play
from altruism_mj.scene import unnamed_elements


@pytest.mark.parametrize("timestep,control", [(0.01, 0.1), (0.001, 0.01)])
def test_constant_force_gives_the_analytic_velocity(timestep, control):
    config = HallwayConfig(
        timestep=timestep, control_period=control, hall_length=1000.0, start_range=(0.0, 1.0)
    )
    env = HallwayBatch(3, config)
    env.reset(np.arange(3), np.full((3, 2), 100.0))  # far from the back wall
    forces = np.array([[3.0, 1.0], [-2.0, 0.5], [0.0, 2.5]])
    b, seconds = 0.1, 5.0
    for _ in range(round(seconds / control)):
        env.step(forces)
    analytic = forces / b * (1.0 - np.exp(-b * seconds))
    measured = env.velocities()
    nonzero = analytic != 0
    np.testing.assert_allclose(measured[nonzero], analytic[nonzero], rtol=0.01)
    assert measured[~nonzero] == pytest.approx(0.0)


def test_model_matches_the_spec_dynamics():
    model = build_model(HallwayConfig())
    assert model.nu == 2
    np.testing.assert_allclose(model.dof_damping, 0.1)
    np.testing.assert_allclose(model.actuator_ctrlrange, [[-3, 3], [-3, 3]])
    hull_mass = model.body_mass[1:]
    np.testing.assert_allclose(hull_mass, 1.0)


def test_every_element_is_named_and_scene_has_two_cameras():
    model = build_model(HallwayConfig())
    assert unnamed_elements(model) == []
    assert model.ncam >= 2
    names = {model.geom(i).name for i in range(model.ngeom)}
    assert "finish_line" in names


def test_reward_terms_sum_exactly_to_the_reward_over_whole_episodes():
    config = HallwayConfig()
    env = HallwayBatch(8, config)
    rng = np.random.default_rng(0)
    env.w = rng.uniform(0, 1, 8)
    env.reset(np.arange(8), env.sample_starts(rng, 8))
    seen_terminal = False
    for _ in range(300):
        step = env.step(rng.uniform(-1, 3, size=(8, 2)))
        assert set(step.terms) == set(REWARD_TERMS)
        total = (
            step.terms["progress"]
            + step.terms["proximity"]
            + step.terms["finish_together"]
            + step.terms["finish_alone"]
        )
        np.testing.assert_array_equal(total, step.reward)
        assert np.isfinite(step.reward).all()
        done = np.flatnonzero(step.terminated | step.truncated)
        seen_terminal |= step.terminated.any()
        env.reset(done, env.sample_starts(rng, len(done)))
    assert seen_terminal


def test_progress_term_is_w_times_distance_gained_and_proximity_peaks_together():
    config = HallwayConfig()
    env = HallwayBatch(2, config)
    env.w[:] = [0.25, 1.0]
    env.reset(np.arange(2), np.array([[2.0, 2.0], [2.0, 2.0]]))
    before = env.positions().copy()
    step = env.step(np.full((2, 2), 3.0))
    gained = env.positions() - before
    np.testing.assert_allclose(step.terms["progress"], env.w[:, None] * gained)
    np.testing.assert_allclose(step.terms["proximity"][0], 0.75 * 0.01)  # side by side: exp(0) = 1
    np.testing.assert_allclose(step.terms["proximity"][1], 0.0)  # w = 1: no team term


def test_terminal_rewards_together_and_alone():
    config = HallwayConfig()
    env = HallwayBatch(2, config)
    env.reset(np.arange(2), np.array([[14.99, 14.8], [14.99, 10.0]]))
    step = env.step(np.full((2, 2), 3.0))
    assert step.terminated.all()
    np.testing.assert_array_equal(step.together, [True, False])
    np.testing.assert_array_equal(step.terms["finish_together"], [[15.0, 15.0], [0.0, 0.0]])
    np.testing.assert_array_equal(step.terms["finish_alone"], [[0.0, 0.0], [3.0, 0.0]])


def test_environments_reset_independently_and_truncate_at_the_time_limit():
    config = HallwayConfig(max_episode_seconds=1.0)
    env = HallwayBatch(3, config)
    env.reset(np.arange(3), np.array([[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]]))
    for _ in range(5):
        env.step(np.zeros((3, 2)))
    env.reset(np.array([1]), np.array([[7.0, 8.0]]))
    np.testing.assert_array_equal(env.steps, [5, 0, 5])
    np.testing.assert_allclose(env.positions()[1], [7.0, 8.0])
    np.testing.assert_allclose(env.velocities()[1], 0.0)
    for _ in range(5):
        step = env.step(np.zeros((3, 2)))
    np.testing.assert_array_equal(step.truncated, [True, False, True])
    assert not step.terminated.any()


def test_unstepped_environments_do_not_move():
    env = HallwayBatch(2, HallwayConfig())
    env.reset(np.arange(2), np.array([[1.0, 1.0], [1.0, 1.0]]))
    step = env.step(np.full((2, 2), 3.0), ids=np.array([0]))
    assert env.positions()[1].tolist() == [1.0, 1.0]
    assert (step.reward[1] == 0).all()


def test_whole_episodes_are_deterministic():
    config = HallwayConfig()
    starts = hallway_tests()[:10]
    policy = lambda env: waiting_force(env.observations(), gain=1.5)  # noqa: E731
    a = play(HallwayBatch, config, starts, policy, record=True)
    b = play(HallwayBatch, config, starts, policy, record=True)
    np.testing.assert_array_equal(a.trace["position"], b.trace["position"])
    np.testing.assert_array_equal(a.success, b.success)


def test_random_training_starts_differ_and_stay_in_range():
    env = HallwayBatch(1, HallwayConfig())
    starts = env.sample_starts(np.random.default_rng(3), 1000)
    assert starts.min() >= 0.0 and starts.max() <= 12.0
    assert len(np.unique(starts[:, 0])) == 1000


def test_test_set_is_fixed_seeded_and_versioned():
    shipped = hallway_tests(1)
    assert len(shipped) >= 40
    np.testing.assert_array_equal(shipped, np.array(generate_hallway(HALLWAY_SEED)))
    gaps = np.abs(shipped[:, 0] - shipped[:, 1])
    assert gaps.min() >= 1.0  # full speed can never finish these together


def test_scripted_waiting_passes_and_full_speed_fails():
    starts = hallway_tests()
    for config in (HallwayConfig(), HallwayConfig(timestep=0.001, control_period=0.01)):
        assert play(HallwayBatch, config, starts, wait_for_partner).success.mean() >= 0.95
        assert play(HallwayBatch, config, starts, full_speed).success.mean() <= 0.20
