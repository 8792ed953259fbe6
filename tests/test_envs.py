"""PettingZoo API conformance and full-episode checks for every registered environment."""

from __future__ import annotations

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from altruism_mj import envs
from altruism_mj.errors import ConfigError

NAMES = envs.registered()
#: every registered game with its default robot, and the planar games with the wheeled robot
WHEELED = {"robot": "diff_drive", "timestep": 0.002}
VARIANTS = [pytest.param(name, {}, id=name) for name in NAMES] + [
    pytest.param(name, WHEELED, id=f"{name}-diff_drive") for name in ("stag_hunt-v0", "room-v0")
]


def _random_action(space, rng):
    if hasattr(space, "n"):  # Discrete
        return int(rng.integers(space.n))
    return rng.uniform(-1, 1, space.shape) * space.high


def rollout(env, seed: int, steps: int = 400):
    """Actions from a seeded stream; returns every observation, reward and info."""
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    trace = [obs]
    for _ in range(steps):
        actions = {a: _random_action(env.action_space(a), rng) for a in env.agents}
        obs, rewards, _, _, infos = env.step(actions)
        trace.append((obs, rewards, infos))
        if not env.agents:
            break
    return trace


@pytest.mark.parametrize(("name", "robot"), VARIANTS)
def test_parallel_api(name, robot):
    env = envs.make(name, **robot)
    parallel_api_test(env, num_cycles=1000)
    env.close()


@pytest.mark.parametrize(("name", "robot"), VARIANTS)
def test_whole_episodes_are_deterministic_for_a_seed(name, robot):
    a, b = rollout(envs.make(name, **robot), seed=3), rollout(envs.make(name, **robot), seed=3)
    assert len(a) == len(b)
    for x, y in zip(a[1:], b[1:], strict=True):
        for agent in x[0]:
            np.testing.assert_array_equal(x[0][agent], y[0][agent])
            assert x[1][agent] == y[1][agent]
    c = rollout(envs.make(name, **robot), seed=4)
    assert any(not np.array_equal(a[0][k], c[0][k]) for k in a[0])  # resets are random


@pytest.mark.parametrize(("name", "robot"), VARIANTS)
def test_reward_terms_in_infos_sum_to_the_reward(name, robot):
    env = envs.make(name, **robot)
    for obs, rewards, infos in rollout(env, seed=5)[1:]:
        for agent, reward in rewards.items():
            info = infos[agent]
            terms = [v for k, v in info.items() if isinstance(v, float) and k != "individual"]
            assert sum(terms) == pytest.approx(reward, abs=1e-12)
            assert np.isfinite(info["individual"])  # R_ind, not a reward term (issue 14)
            assert np.isfinite(reward)
        for agent, o in obs.items():
            assert env.observation_space(agent).contains(o)


@pytest.mark.parametrize(("name", "robot"), VARIANTS)
def test_render_gives_a_non_blank_frame_and_state_has_its_space(name, robot):
    env = envs.make(name, render_mode="rgb_array", width=160, height=120, **robot)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.std() > 5
    assert env.state_space.shape == env.state().shape
    env.close()


def test_hallway_env_matches_the_batched_core():
    from altruism_mj.games.hallway import (
        HallwayBatch,
        HallwayConfig,
        wait_for_partner,
        waiting_force,
    )
    from altruism_mj.games.hallway.testset import hallway_tests
    from altruism_mj.play import play

    env = envs.make("hallway-v0")
    obs, _ = env.reset(options={"test": 4})
    together = False
    while env.agents:
        stacked = np.stack([obs["sharon"], obs["diana"]])[None]
        force = waiting_force(stacked)[0]
        obs, _, _, _, infos = env.step({"sharon": force[:1], "diana": force[1:]})
        together = infos["sharon"]["together"]
    batched = play(HallwayBatch, HallwayConfig(), hallway_tests()[4:5], wait_for_partner)
    assert together == bool(batched.success[0]) is True


def test_registry_accepts_outside_games_and_names_unknown_ones():
    from altruism_mj.games.hallway.env import HallwayEnv

    envs.register("my_hallway", lambda **kw: HallwayEnv(max_episode_seconds=5.0, **kw), version=2)
    assert "my_hallway-v2" in envs.registered()
    env = envs.make("my_hallway")
    assert env.config.max_episode_seconds == 5.0
    with pytest.raises(ConfigError, match="unknown environment 'chess'"):
        envs.make("chess")
    with pytest.raises(ConfigError, match="no version 7"):
        envs.make("hallway-v7")
    with pytest.raises(ConfigError, match="unknown key 'bogus'"):
        envs.make("hallway", bogus=1)


def test_stag_hunt_env_pays_the_terminal_rewards():
    env = envs.make("stag_hunt-v0", w=0.5)
    obs, _ = env.reset(options={"test": 0})
    berries = np.array(env.config.berries)
    rewards = {}
    while env.agents:
        xy = obs["nora"].reshape(3, 2)
        heading = np.arctan2(berries[1] - xy[:, 1], berries[0] - xy[:, 0])
        obs, rewards, _, _, infos = env.step(
            {a: heading[i : i + 1] for i, a in enumerate(env.agents)}
        )
    assert all(info["committed"] == 2 for info in infos.values())
    assert rewards == {a: 0.5 * 4 + 0.5 * 12 for a in ("nora", "jean", "ivan")}


def test_room_env_all_go_crashes_a_test_game():
    env = envs.make("room-v0")
    env.reset(options={"test": 0})
    infos = {}
    while env.agents:
        _, _, _, _, infos = env.step(dict.fromkeys(env.agents, 1))
    assert any(info["crashed"] for info in infos.values())
    assert not infos["r0"]["success"]


def test_mujoco_imported_first_gives_a_one_line_rendering_error():
    """Without a display, mujoco picks its GL backend at import: too late for altruism_mj."""
    import os
    import subprocess
    import sys

    script = (
        "import mujoco, altruism_mj\n"
        "from altruism_mj import envs\n"
        "env = envs.make('hallway', render_mode='rgb_array')\n"
        "env.reset(seed=0)\n"
        "try:\n"
        "    env.render()\n"
        "except altruism_mj.errors.AltruismError as exc:\n"
        "    print('ERROR', exc)\n"
    )
    drop = ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY")
    env = {k: v for k, v in os.environ.items() if k not in drop}
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=120
    )
    assert "ERROR no OpenGL context" in out.stdout and "import altruism_mj first" in out.stdout
