"""The contact room's learning (issue 18): the go LLP learned on the wheeled robot, test set v2
certified against it, and the room's shared stop/go HLP over it learning to beat all-go.

The shipped configs steer by the go LLP test set v2 records (``learner.llp.go = "recorded"``):
trained again on another CPU its weights differ, and the set is certified for one LLP. One test
also trains it here (minutes, cached like the room's in ``learner.llp.cache``) and checks its
skill. The quick scale (1000 episodes, ``altruism-mj train room_contact --config quick --seed
0``) takes minutes here, so the suite trains a shorter run of the same config with a fixed
seed; both results are in docs/room_contact.md.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from altruism_mj.errors import ConfigError
from altruism_mj.games import room_contact as RC
from altruism_mj.games.room_contact.testset import recorded_go, recorded_llp, room_contact_tests
from altruism_mj.play import play
from training.config import load_experiment
from training.games.room.certify import steers_alike
from training.games.room_contact import certify
from training.games.room_contact import learning as L

QUICK = "configs/room_contact/quick.toml"
EPISODES = 100
#: test games passed (of 12, v2) at seed 0 after EPISODES episodes, measured on the 2-core
#: development machine (mujoco 4.1.0); the threshold is "beats all-go", which passes none
PASSED = 1
#: arrival rate of the greedy go LLP from 64 random starts, measured 1.0 (64 / 64; and 256 / 256
#: from seed 3); the bound leaves room for a last-bits different LLP on another machine
ARRIVAL = 0.95


@pytest.fixture(scope="module")
def exp():
    return load_experiment(L.RoomContactExperiment, QUICK, [f"train.episodes={EPISODES}"])


def test_the_go_llp_takes_a_lone_wheeled_robot_out_through_the_door(exp):
    """Both the LLP test set v2 records (the shipped configs') and one trained here (minutes,
    cached): the training's weights depend on the CPU, its skill must not."""
    starts = RC.RoomContactBatch(1, exp.game).sample_starts(np.random.default_rng(11), 64)
    assert exp.learner.llp.go == "recorded"
    assert L.go_success(exp, starts[:, 0]).mean() >= ARRIVAL
    assert L.go_success(_go(exp, "learned"), starts[:, 0]).mean() >= ARRIVAL


def _go(exp, go: str):
    return replace(exp, learner=replace(exp.learner, llp=replace(exp.learner.llp, go=go)))


def test_v2_is_certified_for_the_recorded_llp_and_v1_for_the_scripted_path_only(exp):
    assert exp.learner.llp.go == "recorded" and exp.test_version == 2
    assert certify.certified(exp)
    assert not certify.certified(replace(exp, test_version=1))
    scripted = _go(exp, "scripted")
    assert certify.certified(scripted) and certify.certified(replace(scripted, test_version=1))
    xy = np.random.default_rng(0).uniform(2.0, 8.0, size=(4, 5, 2))
    np.testing.assert_array_equal(L.go_steer(scripted)(xy), RC.door_line_heading(xy))
    # the recorded LLP is the file's table, bit for bit (the benchmark replays the set by it)
    recorded = recorded_go(recorded_llp(2))
    assert steers_alike(recorded, L.go_steer(exp))
    assert certify.llp_table(exp)["sha256"] == recorded_llp(2)["sha256"]


def test_the_recorded_llp_refuses_settings_it_was_not_trained_with(exp):
    other = replace(exp.learner.llp, episodes=1000, sigma=0.25)
    with pytest.raises(ConfigError, match=r"learner\.llp\.sigma=0\.5, learner\.llp\.episodes=2000"):
        L.low_level_policies(replace(exp, learner=replace(exp.learner, llp=other)))
    with pytest.raises(ConfigError, match=r"game\.door_width=0\.7"):
        L.go_steer(replace(exp, game=replace(exp.game, door_width=0.8)))
    with pytest.raises(ConfigError, match="test set v1 records no go LLP"):
        L.low_level_policies(replace(exp, test_version=1))
    assert not certify.certified(replace(exp, test_version=1))


def test_a_short_training_at_seed_0_beats_all_go_on_the_test_set(exp):
    genes = {"gamma": exp.hyper.gamma, "w": exp.hyper.w, "sigma": exp.hyper.sigma}
    trained = L.train(exp, [genes], [np.random.SeedSequence(0).spawn(1)[0]])
    learned = L.evaluate(exp, trained.actor)
    starts = room_contact_tests(exp.test_version)
    untrained = L.evaluate(exp, np.zeros_like(trained.actor))
    assert untrained.passed.sum() == 0  # the floor: all go along the recorded LLP (certified)
    selfish = play(
        RC.RoomContactBatch, exp.game, starts, L.selfish_policy(exp, len(starts)), nthread=1
    )
    assert selfish.success.sum() == 0
    assert int(learned.passed.sum()) >= PASSED  # the learner passes some
    assert learned.evacuation_time.mean() < selfish.outcome["evacuation_time"].mean()
    assert learned.damage.mean() < selfish.outcome["damage"].mean()
