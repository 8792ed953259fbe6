"""The benchmark side of the game contract, checked for every registered game.

A game registered from outside (``examples/merge``, through ``ALTRUISM_MJ_PLUGINS`` or an entry
point) is checked by exactly the same tests; nothing here names a game.
"""

from __future__ import annotations

import numpy as np
import pytest

from altruism_mj.contract import BatchedGame, GameSpec
from altruism_mj.games import game_specs
from altruism_mj.play import play
from altruism_mj.scene import unnamed_elements

SPECS = game_specs()
IDS = [s.name for s in SPECS]


def _random_games(spec: GameSpec, n: int, seed: int, steps: int = 60):
    """Play ``steps`` control steps of random actions from seeded starts; every step's result."""
    config = spec.config_type()
    env = spec.make_core(n, config, nthread=1)
    rng = np.random.default_rng(seed)
    env.reset(np.arange(n), env.sample_starts(rng, n))
    results = []
    for _ in range(steps):
        step = env.step(spec.random_action(rng, env), np.arange(n))
        results.append((env.observations().copy(), step))
    return env, results


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_the_core_follows_the_protocol_and_every_element_is_named(spec):
    config = spec.config_type()
    core = spec.make_core(2, config, nthread=1)
    assert isinstance(core, BatchedGame)
    assert tuple(core.agents) == tuple(spec.agents)
    assert unnamed_elements(spec.build_model(config)) == []
    starts = core.sample_starts(np.random.default_rng(0), 2)
    assert starts.shape == (2, *spec.start_shape)
    assert spec.random_action is not None and spec.generate_tests is not None


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_reward_terms_sum_exactly_to_the_reward_and_everything_is_finite(spec):
    _, results = _random_games(spec, 4, seed=1)
    n_agents = len(spec.agents)
    for obs, step in results:
        assert set(step.terms) == set(spec.reward_terms)
        total = 0.0
        for name in spec.reward_terms:  # the documented order of the sum
            total = total + step.terms[name]
        np.testing.assert_array_equal(np.broadcast_to(total, step.reward.shape), step.reward)
        assert step.reward.shape == step.individual.shape == (4, n_agents)
        assert np.isfinite(obs).all() and np.isfinite(step.reward).all()
        assert step.success.shape == step.terminated.shape == (4,)
        assert not (step.success & ~(step.terminated | step.truncated)).any()


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_the_same_seed_gives_the_same_games_bit_for_bit(spec):
    (_, a), (_, b) = _random_games(spec, 3, seed=2), _random_games(spec, 3, seed=2)
    for (obs_a, step_a), (obs_b, step_b) in zip(a, b, strict=True):
        np.testing.assert_array_equal(obs_a, obs_b)
        np.testing.assert_array_equal(step_a.reward, step_b.reward)
    _, c = _random_games(spec, 3, seed=3)
    assert not np.array_equal(a[0][0], c[0][0])  # the starts are random


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_the_shipped_test_set_regenerates_identically(spec):
    shipped = spec.test_starts(spec.test_version)
    np.testing.assert_array_equal(np.asarray(spec.generate_tests(), dtype=np.float64), shipped)
    assert shipped.shape[1:] == spec.start_shape


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_the_selfish_script_fails_every_test_game_and_the_altruist_passes_every_one(spec):
    config = spec.config_type()
    starts = spec.test_starts(spec.test_version)
    selfish = play(spec.core, config, starts, spec.policy(spec.selfish, config), nthread=1)
    altruist = play(spec.core, config, starts, spec.policy(spec.altruist, config), nthread=1)
    assert selfish.success.sum() == 0
    assert altruist.success.sum() == len(starts)


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_recorded_traces_end_in_nan_and_cover_every_step(spec):
    config = spec.config_type()
    starts = spec.test_starts(spec.test_version)[:3]
    played = play(spec.core, config, starts, spec.policy(spec.altruist, config), record=True)
    assert len(played.time) == played.steps.max() + 1
    for name, trace in played.trace.items():
        assert trace.shape[:2] == (3, len(played.time)), name
        shortest = int(played.steps.argmin())
        if played.steps[shortest] + 1 < len(played.time):
            assert np.isnan(trace[shortest, -1]).all(), name


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_the_captions_read_every_frame_of_a_played_game(spec):
    """The video HUD's captions (the game's own, or the generic ones) caption a recorded game:
    a state per agent and frame, and a verdict that is the game's outcome."""
    from altruism_mj.captions import Played, captions_of

    config = spec.config_type()
    name = spec.altruist or next(iter(spec.policies), None)
    if name is None:
        pytest.skip("the game declares no scripted policy")
    starts = spec.test_starts(spec.test_version)[:2]
    played = play(spec.core, config, starts, spec.policy(name, config), record=True)
    model = spec.build_model(config)
    for env in range(len(starts)):
        game = Played.of(played, env)
        game.trace = {k: v[: game.frames] for k, v in game.trace.items()}
        caption = captions_of(spec).caption(game, config, model, tuple(spec.agents))
        assert len(caption.states) == game.frames
        assert all(len(row) == len(spec.agents) for row in caption.states)
        assert caption.verdict[0] == game.success
