"""The RL tools people already use, run on every registered env (issue 20).

PettingZoo's own seed and AEC API tests; the tutorial path PettingZoo documents for training
on a ParallelEnv (SuperSuit's ``pettingzoo_env_to_vec_env_v1`` and ``concat_vec_envs_v1``,
which copies the env with cloudpickle); and, where the optional ``sb3`` extra is installed,
Stable-Baselines3's PPO on that path and on the vector API (examples/sb3_ppo).
"""

from __future__ import annotations

import numpy as np
import pytest
import supersuit as ss
from pettingzoo.test import api_test, parallel_seed_test
from pettingzoo.utils.conversions import parallel_to_aec

from altruism_mj import envs

NAMES = envs.registered()
#: api_test's advice on agent names and unbounded boxes: the names are the study's, and the
#: hallway's observation is unbounded on purpose (see HallwayEnv._spaces)
pytestmark = [
    pytest.mark.filterwarnings("ignore:We recommend agents to be named:UserWarning"),
    pytest.mark.filterwarnings("ignore:Agent's m.* observation space value:UserWarning"),
]


@pytest.mark.parametrize("name", NAMES)
def test_pettingzoo_seed_test(name):
    parallel_seed_test(lambda: envs.make(name))


@pytest.mark.parametrize("name", NAMES)
def test_pettingzoo_api_test_through_parallel_to_aec(name):
    api_test(parallel_to_aec(envs.make(name)), num_cycles=1000)


def _supersuit(name: str, copies: int, base_class: str = "gymnasium"):
    markov = ss.pettingzoo_env_to_vec_env_v1(envs.make(name))
    return ss.concat_vec_envs_v1(markov, copies, num_cpus=0, base_class=base_class)


@pytest.mark.parametrize("name", NAMES)
def test_supersuit_tutorial_path_steps_a_thousand_steps(name):
    copies = 4
    vec = _supersuit(name, copies)
    n_agents = len(envs.make(name).possible_agents)
    assert vec.num_envs == copies * n_agents
    obs, _ = vec.reset(seed=0)  # copy c is seeded with 0 + c
    games = obs.reshape(copies, n_agents, -1)
    assert all(not np.array_equal(games[0], games[c]) for c in range(1, copies))
    space = vec.action_space  # SuperSuit keeps one sub-env's space
    space.seed(0)
    ended = 0
    for _ in range(1000):
        actions = np.stack([space.sample() for _ in range(vec.num_envs)])
        obs, rewards, terminations, truncations, _ = vec.step(actions)
        assert obs.shape == (vec.num_envs, *vec.observation_space.shape)
        assert np.isfinite(obs).all() and np.isfinite(rewards).all()
        ended += int((terminations | truncations).sum())
    assert ended > 0  # episodes ended and the copies reset themselves
    vec.close()


def test_stable_baselines3_ppo_trains_on_the_supersuit_path_and_the_vector_api():
    pytest.importorskip("stable_baselines3")
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.utils import set_random_seed

    from examples.sb3_ppo.adapter import SB3VecEnv

    torch.set_num_threads(1)
    for name in NAMES:
        for vec in (
            _supersuit(name, 2, base_class="stable_baselines3"),
            SB3VecEnv(envs.make_vector(name, 2)),
        ):
            set_random_seed(0)  # PPO(seed=) would call vec.seed(), which SuperSuit lacks
            model = PPO("MlpPolicy", vec, n_steps=32, batch_size=64, n_epochs=1, device="cpu")
            model.learn(total_timesteps=64 * vec.num_envs)
            assert model.num_timesteps >= 64 * vec.num_envs
            actions, _ = model.predict(vec.reset(), deterministic=True)
            assert actions.shape[0] == vec.num_envs


def test_the_sb3_ppo_example_learns_the_hallway():
    pytest.importorskip("stable_baselines3")
    from examples.sb3_ppo import PPOConfig, train

    # Measured with seed 0 on the 2-core machine: team return 0.36 before, 21.0 after these
    # 40 k timesteps (about 8 s), 36.0 after the README's 300 k
    result = train(PPOConfig(path="vector", timesteps=40_000, games=8, seed=0))
    assert result.curve and np.isfinite([r for _, r in result.curve]).all()
    assert result.before < 2.0
    assert result.after > 10.0
