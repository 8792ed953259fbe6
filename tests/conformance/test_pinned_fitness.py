"""The quick config of each built-in game at seed 0 gives its pinned fitness, exactly.

A file of its own: these are the suite's longest trainings, and ``--dist loadfile`` can then
run them on one worker while the tiny round trips run on the other.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.conformance import genes_of
from training.config import load_game_experiment
from training.games import get_game, train_and_test

#: Quick-config fitness at seed 0 (``altruism-mj train GAME --config quick --seed 0``), measured
#: on the 2-core development machine, mujoco 4.0.1; training is deterministic on one machine
#: and one MuJoCo version, so these are exact. The room is on test set v2 (certified against
#: the learned go LLP; 0.673 on v1 with the same weights).
PINNED_QUICK = {"hallway": 47 / 48, "stag_hunt": 26 / 30, "room": 30 / 55}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(PINNED_QUICK))
def test_quick_training_at_seed_0_gives_the_pinned_fitness(name):
    """Also the learning acceptance of each game's quick config (the hallway's >= 0.9 at seed 0,
    `altruism-mj train hallway --config quick --seed 0`): the exact value, not a bound."""
    game = get_game(name)
    exp = load_game_experiment(game, "quick")
    genes = genes_of(game, exp)
    [result] = train_and_test(name, exp, [genes], [np.random.SeedSequence(0).spawn(1)[0]])
    assert result.fitness == pytest.approx(PINNED_QUICK[name], abs=1e-12)
