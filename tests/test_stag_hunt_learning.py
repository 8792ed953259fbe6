"""Hierarchical FACL on the stag hunt: slot updates, HLP bookkeeping, LLPs and their cache,
per-run determinism, and a real learning run with a threshold."""

from __future__ import annotations

import numpy as np
import pytest

from altruism_mj.games.stag_hunt import GOALS, StagHuntBatch, StagHuntConfig
from altruism_mj.games.stag_hunt.testset import STAG_HUNT_VERSION
from training.config import load_experiment
from training.games.stag_hunt.learning import (
    GENES,
    StagHuntExperiment,
    StagHuntHyper,
    StagHuntLearner,
    evaluate,
    low_level_policies,
    make_grid,
    train,
)
from training.learners import hierarchical
from training.learners.facl import FACL
from training.learners.fuzzy import FuzzyGrid
from training.learners.hierarchical import HighLevelPolicy, SlotFACL, llp_success
from training.learners.hierarchical_trainer import HierarchicalExperiment
from training.learners.trained import genes_arrays


def experiment(tmp_path, *overrides: str) -> StagHuntExperiment:
    return load_experiment(
        StagHuntExperiment, None, [f"learner.llp.cache='{tmp_path / 'llp'}'", *overrides]
    )


def genes_of(exp: StagHuntExperiment) -> dict[str, float]:
    return {g: float(getattr(exp.hyper, g)) for g in GENES}


# the learning machinery -----------------------------------------------------------------------
def test_slot_facl_with_one_slot_per_learner_is_facl():
    rng = np.random.default_rng(0)
    grid = FuzzyGrid([(0.0, 1.0), (-1.0, 1.0)], 5)
    kwargs = dict(gamma=np.array([0.9, 0.5]), sigma=np.array([0.3, 0.3]), alpha=0.1, beta=0.05)
    ref = FACL(grid, 2, output_limits=(-1.0, 1.0), **kwargs)
    slot = SlotFACL(grid, 2, output_limits=(-1.0, 1.0), **kwargs)
    learner = np.arange(2)
    for _ in range(20):
        x, x_next = rng.uniform(-1, 1, (2, 2)), rng.uniform(-1, 1, (2, 2))
        index, strength = grid.fire(x)
        flat_ref = ref.flat_index(index)
        flat, strength_slot = slot.fire(x, learner)
        np.testing.assert_array_equal(flat, flat_ref)
        index_next, strength_next = grid.fire(x_next)
        value_next = ref.value(ref.flat_index(index_next), strength_next)
        reward, explore = rng.normal(size=2), rng.normal(size=2)
        ref.update(flat_ref, strength, reward, value_next, explore)
        slot.update(flat, strength_slot, reward, value_next, explore, learner)
    np.testing.assert_array_equal(slot.actor, ref.actor)
    np.testing.assert_array_equal(slot.critic, ref.critic)


def test_slots_sharing_a_learner_add_their_updates():
    grid = FuzzyGrid([(0.0, 1.0)], 2)
    facl = SlotFACL(
        grid, 1, gamma=np.ones(1), sigma=np.ones(1), alpha=0.5, beta=0.25, output_limits=(-1, 1)
    )
    x = np.array([[0.0], [0.0]])
    flat, strength = facl.fire(x, np.zeros(2, dtype=np.int64))
    facl.update(flat, strength, np.array([1.0, 3.0]), np.zeros(2), np.array([1.0, -1.0]), [0, 0])
    assert facl.critic[0, 0] == 0.5 * 1.0 + 0.5 * 3.0  # both deltas from the weights before
    assert facl.actor[0, 0] == 0.25 * 1.0 * 1.0 + 0.25 * 3.0 * -1.0


def test_hlp_sums_rewards_over_a_decision_and_discounts_once_per_decision():
    grid = FuzzyGrid([(0.0, 1.0)], 2)
    facl = SlotFACL(
        grid, 1, gamma=np.array([0.5]), sigma=np.array([0.2]), alpha=0.1, beta=0.05,
        output_limits=(-1.0, 1.0),
    )  # fmt: skip
    hlp = HighLevelPolicy(facl, np.zeros(1, dtype=np.int64))
    facl.core.critic[0] = [0.0, 2.0]  # V(x=0) = 0, V(x=1) = 2
    taken = hlp.decide(np.array([[0.0]]), np.array([True]), np.array([1.5]))
    assert taken[0] == pytest.approx(0.3)  # u = 0, plus sigma * noise
    hlp.collect(np.array([1.0]))
    hlp.collect(np.array([2.0]))
    hlp.decide(np.array([[1.0]]), np.array([True]), np.array([0.0]))
    delta = 3.0 + 0.5 * 2.0 - 0.0  # summed reward, one discount, V(s') of the new decision
    assert facl.critic[0, 0] == pytest.approx(0.1 * delta)
    assert facl.actor[0, 0] == pytest.approx(0.05 * delta * 0.3)
    hlp.collect(np.array([5.0]))
    hlp.finish(np.array([True]))
    assert facl.critic[0, 1] == pytest.approx(2.0 + 0.1 * (5.0 - 2.0))  # terminal: V(s') = 0
    hlp.finish(np.array([True]))  # nothing open: no second update
    assert facl.critic[0, 1] == pytest.approx(2.0 + 0.1 * (5.0 - 2.0))


# low-level policies ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def llp_exp(tmp_path_factory):
    return experiment(tmp_path_factory.mktemp("llp"))


def test_llps_reach_their_goal_from_random_starts(llp_exp):
    game = llp_exp.game
    llps = low_level_policies(llp_exp)
    assert llps.actor.shape == (2, 81)
    rng = np.random.default_rng(11)
    mover = StagHuntBatch(100, game)
    for which, goal in enumerate(game.goals()):
        starts = rng.uniform(0.0, game.field_size, size=(100, 3, 2))  # 300 agent starts
        reached = llp_success(llps, which, mover, starts, goal, game.capture_radius, game.max_steps)
        assert reached.mean() >= 0.99, (GOALS[which], reached.mean())


def test_llps_are_cached_by_key_and_reused(llp_exp, tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    exp = experiment(tmp_path, f"learner.llp.cache='{folder}'", "learner.llp.episodes=40")
    first = low_level_policies(exp)
    assert low_level_policies(exp) is first  # memoised per (game, LLP settings)
    files = sorted(folder.glob("*.npz"))
    assert len(files) == 2

    def no_training(*args, **kwargs):
        raise AssertionError("the cached LLP should have been loaded")

    monkeypatch.setattr(hierarchical, "train_llp", no_training)
    hierarchical_reload = hierarchical.load_or_train_llps  # bypass the in-process memo
    from training.games.stag_hunt.learning import field_ranges, llp_context

    game = exp.game
    again = hierarchical_reload(
        exp.learner.llp, GOALS, game.goals(), None, None, field_ranges(game, 2),
        game.capture_radius, game.max_steps, llp_context(game),
    )  # fmt: skip
    np.testing.assert_array_equal(again.actor, first.actor)
    # the key is stable, and anything that changes the LLPs changes it
    key = hierarchical.llp_key(exp.learner.llp, game.stag, llp_context(game))
    assert key == hierarchical.llp_key(exp.learner.llp, game.stag, llp_context(exp.game))
    faster = experiment(tmp_path, "game.speed=5.0", "learner.llp.episodes=40")
    assert key != hierarchical.llp_key(exp.learner.llp, game.stag, llp_context(faster.game))
    noisier = experiment(tmp_path, "learner.llp.sigma=0.4", "learner.llp.episodes=40")
    assert key != hierarchical.llp_key(noisier.learner.llp, game.stag, llp_context(game))
    assert key != hierarchical.llp_key(exp.learner.llp, game.berries, llp_context(game))
    moved = experiment(tmp_path, "game.stag=[50.0, 20.0]")
    assert key != hierarchical.llp_key(
        exp.learner.llp, moved.game.stag, llp_context(moved.game)
    )  # fmt: skip
    other_folder = experiment(
        tmp_path, f"learner.llp.cache='{tmp_path / 'elsewhere'}'", "learner.llp.episodes=40"
    )
    assert key == hierarchical.llp_key(other_folder.learner.llp, game.stag, llp_context(game))
    monkeypatch.setattr(hierarchical.mujoco, "__version__", "0.0.0")  # other physics, other LLP
    assert key != hierarchical.llp_key(exp.learner.llp, game.stag, llp_context(game))


# training -------------------------------------------------------------------------------------
def test_training_is_deterministic_and_runs_are_independent(llp_exp):
    exp = load_experiment(
        StagHuntExperiment,
        None,
        [
            f"learner.llp.cache='{llp_exp.learner.llp.cache}'",
            "train.episodes=60",
            "learner.games_per_run=4",
        ],
    )
    other = {**genes_of(exp), "w": 0.7, "sigma": 0.9}
    seeds = np.random.SeedSequence(5).spawn(2)
    a = train(exp, [genes_of(exp), other], seeds)
    b = train(exp, [genes_of(exp), other], seeds)
    np.testing.assert_array_equal(a.actor, b.actor)
    np.testing.assert_array_equal(a.critic, b.critic)
    np.testing.assert_array_equal(a.success, b.success)
    assert a.actor.shape == (2, 3, 4096) and np.abs(a.actor).sum() > 0
    alone = train(exp, [other], seeds[1:])
    np.testing.assert_array_equal(alone.actor[0], a.actor[1])
    np.testing.assert_array_equal(alone.success[0], a.success[1])
    ra, rb = evaluate(exp, a.actor, record=True), evaluate(exp, a.actor, record=True)
    np.testing.assert_array_equal(ra.passed, rb.passed)
    np.testing.assert_array_equal(ra.position, rb.position)
    assert ra.hlp_output.shape[:3] == ra.position.shape[:3]


def test_hlp_grid_is_the_spec_size(llp_exp):
    grid = make_grid(llp_exp)
    assert grid.n_inputs == 6 and grid.n_rules == 4096 and grid.n_fired == 64


@pytest.mark.slow
def test_a_short_real_training_learns_to_pass_test_games(llp_exp):
    exp = load_experiment(
        StagHuntExperiment,
        "configs/stag_hunt/quick.toml",
        [f"learner.llp.cache='{llp_exp.learner.llp.cache}'", "train.episodes=12000"],
    )
    trained = train(exp, [genes_of(exp)], np.random.SeedSequence(0).spawn(1))
    fitness = evaluate(exp, trained.actor).passed.mean()
    # untrained HLPs (all weights 0) send everyone to the stag, which passes no test
    untrained = evaluate(exp, np.zeros_like(trained.actor)).passed.mean()
    assert untrained == 0.0
    assert fitness >= 0.6, fitness  # 0.8 with this seed here
    assert trained.success[0, -1000:].mean() > trained.success[0, :1000].mean() + 0.2


# the shared experiment and gene pieces --------------------------------------------------------
def test_experiment_sections_default_to_the_games_types_and_genes():
    exp = StagHuntExperiment()
    assert type(exp.game) is StagHuntConfig and exp.learner.mfs == 4 and exp.hyper.w == 0.2
    assert exp.test_version == STAG_HUNT_VERSION
    assert exp.ga.genes == {g: (0.0, 1.0) for g in GENES}
    partial = load_experiment(StagHuntExperiment, None, ["ga.population=6"])
    assert partial.ga.population == 6 and partial.ga.genes == exp.ga.genes  # a partial table
    with pytest.raises(TypeError, match="names its game, learner and hyper"):
        HierarchicalExperiment()
    with pytest.raises(TypeError, match="test_version"):

        class Untested(HierarchicalExperiment[StagHuntConfig, StagHuntLearner, StagHuntHyper]):
            pass


def test_genes_arrays_are_per_run_columns_in_member_order():
    members = [{"w": 0.1, "sigma": 1}, {"w": 0.7, "sigma": 0.2}]
    arrays = genes_arrays(members, ("sigma", "w"))
    assert list(arrays) == ["sigma", "w"]
    np.testing.assert_array_equal(arrays["w"], [0.1, 0.7])
    assert arrays["sigma"].dtype == np.float64
