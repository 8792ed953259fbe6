"""The vector API (issue 20): N games in one MuJoCo batch as a Gymnasium ``VectorEnv``.

Game g of a vector env reset with ``seed=s`` must play exactly what a PettingZoo env reset with
``seed=s + g`` plays under the same actions, across automatic resets, for every registered env
(the registry is iterated, so plug-in games are covered) and the wheeled robot.
"""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.vector import AutoresetMode

from altruism_mj import envs
from altruism_mj.envs.vector import GameVectorEnv

WHEELED = {"robot": "diff_drive", "timestep": 0.002}
VARIANTS = [pytest.param(name, {}, id=name) for name in envs.registered()] + [
    pytest.param(name, WHEELED, id=f"{name}-diff_drive") for name in ("stag_hunt-v0", "room-v0")
]
SHORT = {"max_episode_seconds": 4.0}  # every game resets at least twice in the checks below


def _stack(vec: GameVectorEnv, per_game: list[dict]) -> np.ndarray:
    """PettingZoo dicts of each game, as the vector env's rows (game-major, then agent)."""
    return np.concatenate([np.stack([d[a] for a in vec.agents]) for d in per_game])


@pytest.mark.parametrize(("name", "robot"), VARIANTS)
def test_matches_n_batch_of_one_envs_with_the_same_actions_and_seeds(name, robot):
    games, seed = 3, 10
    vec = envs.make_vector(name, games, **robot, **SHORT)
    singles = [envs.make(name, **robot, **SHORT) for _ in range(games)]
    obs, _ = vec.reset(seed=seed)
    first = [env.reset(seed=seed + g)[0] for g, env in enumerate(singles)]
    np.testing.assert_array_equal(obs, _stack(vec, first).astype(np.float32))
    vec.action_space.seed(3)
    resets = 0
    for _ in range(int(2.5 * vec.config.max_steps)):
        actions = vec.action_space.sample()
        obs, rewards, terminations, truncations, infos = vec.step(actions)
        shaped = actions.reshape(games, vec.n_agents, *vec.single_action_space.shape)
        steps = [
            env.step({a: shaped[g, i] for i, a in enumerate(vec.agents)})
            for g, env in enumerate(singles)
        ]
        expected = [np.array([s[k][a] for s in steps for a in vec.agents]) for k in (1, 2, 3)]
        np.testing.assert_array_equal(rewards, expected[0])
        np.testing.assert_array_equal(terminations, expected[1])
        np.testing.assert_array_equal(truncations, expected[2])
        final = _stack(vec, [s[0] for s in steps]).astype(np.float32)
        done = terminations | truncations
        if done.any():
            np.testing.assert_array_equal(infos["_final_obs"], done)
            np.testing.assert_array_equal(infos["final_obs"][done], final[done])
            current = [
                env.reset()[0] if not env.agents else s[0]
                for env, s in zip(singles, steps, strict=True)
            ]
            final = _stack(vec, current).astype(np.float32)
            resets += int(done.sum()) // vec.n_agents
        np.testing.assert_array_equal(obs, final)
        individual = [s[4][a]["individual"] for s in steps for a in vec.agents]
        np.testing.assert_array_equal(infos["individual"], individual)
    assert resets >= 2 * games


@pytest.mark.parametrize("name", envs.registered())
def test_spaces_are_float32_and_hold_every_observation(name):
    vec = envs.make_vector(name, 4)
    single = envs.make(name)
    agent = single.possible_agents[0]
    assert isinstance(vec, GameVectorEnv) and vec.num_envs == 4 * len(single.possible_agents)
    assert vec.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    assert vec.single_observation_space.dtype == np.float32
    assert vec.observation_space.shape == (vec.num_envs, *single.observation_space(agent).shape)
    if isinstance(vec.single_action_space, spaces.Box):
        assert vec.single_action_space.dtype == np.float32
    obs, _ = vec.reset(seed=0)
    for _ in range(20):
        assert obs.dtype == np.float32 and vec.observation_space.contains(obs)
        obs, rewards, *_ = vec.step(vec.action_space.sample())
        assert rewards.shape == (vec.num_envs,) and np.isfinite(rewards).all()


def test_seeds_streams_and_options():
    vec = envs.make_vector("room-v0", 3)
    a, _ = vec.reset(seed=5)
    b, _ = vec.reset(seed=[5, 6, 7])
    np.testing.assert_array_equal(a, b)
    rows = a.reshape(3, 5, 5)
    assert not np.array_equal(rows[0], rows[1])  # each game its own stream
    c, _ = vec.reset(seed=6)
    np.testing.assert_array_equal(c.reshape(3, 5, 5)[:2], rows[1:])
    tests, _ = vec.reset(options={"test": [0, 4, 9]})
    single = envs.make("room-v0")
    expected = [single.reset(options={"test": k})[0] for k in (0, 4, 9)]
    np.testing.assert_array_equal(tests, _stack(vec, expected).astype(np.float32))
    starts = single.spec.test_starts(single.spec.test_version)[[1, 2, 3]]
    given, _ = vec.reset(options={"starts": starts})
    again, _ = vec.reset(options={"test": [1, 2, 3]})
    np.testing.assert_array_equal(given, again)


def test_bad_input_gets_a_one_line_error():
    with pytest.raises(ValueError, match="num_games must be at least 1"):
        envs.make_vector("hallway", 0)
    vec = envs.make_vector("hallway", 2)
    with pytest.raises(RuntimeError, match="before reset"):
        vec.step(np.zeros((4, 1), np.float32))
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"expected 4 rows \(2 games x 2 agents\)"):
        vec.step(np.zeros((2, 1), np.float32))
    with pytest.raises(ValueError, match="got 3 seeds for 2 games"):
        vec.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="starts of shape"):
        vec.reset(options={"starts": np.zeros((3, 2))})
    with pytest.raises(TypeError, match="needs an env on a batched core"):
        GameVectorEnv(object(), 2)  # type: ignore[arg-type]


def test_pickled_and_copied_vector_envs_continue_bit_for_bit():
    vec = envs.make_vector("stag_hunt-v0", 4, **SHORT)
    vec.reset(seed=1)
    vec.action_space.seed(0)
    for _ in range(5):
        vec.step(vec.action_space.sample())
    clones = [pickle.loads(pickle.dumps(vec)), copy.deepcopy(vec)]
    actions = [vec.action_space.sample() for _ in range(30)]  # past episode ends and resets
    reference = [vec.step(a) for a in actions]
    for clone in clones:
        for step, a in zip(reference, actions, strict=True):
            for x, y in zip(clone.step(a)[:4], step[:4], strict=True):
                np.testing.assert_array_equal(x, y)


def test_gymnasium_episode_statistics_read_its_same_step_resets():
    from gymnasium.wrappers.vector import RecordEpisodeStatistics

    vec = RecordEpisodeStatistics(envs.make_vector("stag_hunt-v0", 4, **SHORT))
    vec.reset(seed=0)
    returns, seen = np.zeros(vec.num_envs), []
    for _ in range(3 * vec.env.config.max_steps):
        _, rewards, terminations, truncations, infos = vec.step(vec.action_space.sample())
        returns += rewards
        done = terminations | truncations
        if done.any():
            np.testing.assert_allclose(infos["episode"]["r"][done], returns[done], atol=1e-5)
            seen.append(int(done.sum()))
            returns[done] = 0.0
    assert sum(seen) >= 2 * vec.num_envs


def test_room_crashes_and_exits_match_too():
    """Always go from test games where that crashes: the contact and exit paths, and games
    that end at different steps (three of the vector's games reset while the others play)."""
    games = 4
    vec = envs.make_vector("room-v0", games)
    singles = [envs.make("room-v0") for _ in range(games)]
    obs, _ = vec.reset(seed=0, options={"test": list(range(games))})
    for g, env in enumerate(singles):
        env.reset(seed=g, options={"test": g})
    go = np.ones(vec.num_envs, dtype=np.int64)
    ended = np.zeros(games, dtype=bool)
    crashed = 0
    while not ended.all():
        obs, rewards, terminations, truncations, infos = vec.step(go)
        steps = [env.step(dict.fromkeys(env.possible_agents, 1)) for env in singles]
        np.testing.assert_array_equal(rewards, [s[1][a] for s in steps for a in vec.agents])
        current = [s[0] for s in steps]
        done = terminations | truncations
        for g in np.flatnonzero(done.reshape(games, -1).any(axis=1)):
            rows = slice(g * 5, (g + 1) * 5)
            final = np.stack([steps[g][0][a] for a in vec.agents]).astype(np.float32)
            np.testing.assert_array_equal(infos["final_obs"][rows], final)
            crashed += sum(steps[g][4][a]["crashed"] for a in vec.agents)
            current[g] = singles[g].reset()[0]
            ended[g] = True
        np.testing.assert_array_equal(obs, _stack(vec, current).astype(np.float32))
    assert crashed > 0
