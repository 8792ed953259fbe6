"""The contact room's learning (issue 18): the room's shared stop/go HLP learns to beat all-go.

The quick scale (1000 episodes, ``altruism-mj train room_contact --config quick --seed 0``)
takes minutes here, so the suite trains a shorter run of the same config with a fixed seed;
both results are in docs/room_contact.md.
"""

from __future__ import annotations

import numpy as np

from altruism_mj.games import room_contact as RC
from altruism_mj.games.room_contact.testset import room_contact_tests
from altruism_mj.play import play
from training.config import load_experiment
from training.games.room_contact import learning as L

EPISODES = 100
#: test games passed (of 12) at seed 0, measured 1 on the 2-core development machine (mujoco
#: 4.1.0), with mean evacuation 10.65 s and damage 144 N s against all-go's 13.83 s and 438 N s;
#: the threshold is "beats all-go", which passes none
PASSED = 1


def test_a_short_training_at_seed_0_beats_all_go_on_the_test_set():
    exp = load_experiment(
        L.RoomContactExperiment, "configs/room_contact/quick.toml", [f"train.episodes={EPISODES}"]
    )
    genes = {"gamma": exp.hyper.gamma, "w": exp.hyper.w, "sigma": exp.hyper.sigma}
    trained = L.train(exp, [genes], [np.random.SeedSequence(0).spawn(1)[0]])
    learned = L.evaluate(exp, trained.actor)
    starts = room_contact_tests()
    selfish = play(RC.RoomContactBatch, exp.game, starts, RC.all_go(exp.game), nthread=1)
    assert selfish.success.sum() == 0  # all-go passes none (the certificate)
    assert int(learned.passed.sum()) >= PASSED  # the learner passes some
    assert learned.evacuation_time.mean() < selfish.outcome["evacuation_time"].mean()
    assert learned.damage.mean() < selfish.outcome["damage"].mean()
