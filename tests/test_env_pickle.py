"""Every registered env pickles and deep-copies, and a copy continues the episode bit for bit.

SuperSuit, Ray and every tool that ships an env to a worker by value copy it with (cloud)pickle,
while a ``mujoco.batch.Batch`` does not pickle; the env rebuilds its batch on unpickling and
restores the simulation state (issue 20). The registry is iterated, so a plug-in game
(``ALTRUISM_MJ_PLUGINS=examples.merge``) is covered too.
"""

from __future__ import annotations

import copy
import pickle

import cloudpickle
import numpy as np
import pytest

from altruism_mj import envs

WHEELED = {"robot": "diff_drive", "timestep": 0.002}
VARIANTS = [pytest.param(name, {}, id=name) for name in envs.registered()] + [
    pytest.param(name, WHEELED, id=f"{name}-diff_drive") for name in ("stag_hunt-v0", "room-v0")
]
#: short episodes, so that the copies also cross an episode end and a reset from their streams
SHORT = {"max_episode_seconds": 4.0}


def _actions(env, rng: np.random.Generator) -> dict:
    out = {}
    for agent in env.possible_agents:
        space = env.action_space(agent)
        if hasattr(space, "n"):
            out[agent] = int(rng.integers(space.n))
        else:
            out[agent] = rng.uniform(space.low, space.high).astype(space.dtype)
    return out


def _play(env, rng: np.random.Generator, steps: int) -> list:
    """``steps`` steps of seeded random actions, resetting (unseeded) when an episode ends."""
    trace = []
    for _ in range(steps):
        if not env.agents:
            trace.append(("reset", env.reset()))
        trace.append(env.step(_actions(env, rng)))
    return trace


def _assert_same(a: list, b: list) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert type(x) is type(y)
        flat_x, flat_y = _flatten(x), _flatten(y)
        assert flat_x.keys() == flat_y.keys()
        for key, value in flat_x.items():
            np.testing.assert_array_equal(value, flat_y[key], err_msg=str(key))


def _flatten(item, prefix=()) -> dict:
    if isinstance(item, dict):
        return {
            k: v for key, value in item.items() for k, v in _flatten(value, (*prefix, key)).items()
        }
    if isinstance(item, tuple | list):
        return {
            k: v for i, value in enumerate(item) for k, v in _flatten(value, (*prefix, i)).items()
        }
    return {prefix: item}


@pytest.mark.parametrize(("name", "robot"), VARIANTS)
def test_copies_continue_the_same_episode_bit_for_bit(name, robot):
    env = envs.make(name, **robot, **SHORT)
    env.reset(seed=7)
    _play(env, np.random.default_rng(0), 5)  # mid-episode, with contacts and commitments
    copies = [
        pickle.loads(pickle.dumps(env)),
        copy.deepcopy(env),
        cloudpickle.loads(cloudpickle.dumps(env)),
    ]
    steps = 3 * env.config.max_steps  # past the end of this episode and the next
    reference = _play(env, np.random.default_rng(1), steps)
    assert any(item[0] == "reset" for item in reference)
    for clone in copies:
        assert type(clone) is type(env) and clone.config == env.config
        _assert_same(_play(clone, np.random.default_rng(1), steps), reference)


@pytest.mark.parametrize("name", envs.registered())
def test_a_fresh_env_pickles_before_its_first_reset(name):
    fresh = pickle.loads(pickle.dumps(envs.make(name)))
    obs, _ = fresh.reset(seed=0)
    expected, _ = envs.make(name).reset(seed=0)
    for agent in expected:
        np.testing.assert_array_equal(obs[agent], expected[agent])


def test_an_env_that_rendered_copies_without_its_gl_context():
    env = envs.make("hallway-v0", render_mode="rgb_array", width=64, height=48)
    env.reset(seed=0)
    frame = env.render()
    clone = copy.deepcopy(env)  # the renderer is not copied; the copy opens its own
    assert clone._renderer is None
    np.testing.assert_array_equal(clone.render(), frame)
    clone.close()
    env.close()
