"""Merge: a fourth game, registered from outside the package (docs/extending.md walks through it).

Two sliders, ``ada`` and ``bo``, race on two lanes that merge into one; if they reach the merged
lane too close together they collide, so one must yield. The spec sheet is
:mod:`examples.merge.core`'s docstring.

Importing this package registers both sides of the game, so that

    ALTRUISM_MJ_PLUGINS=examples.merge altruism-mj train merge --config quick

works without installing anything (:mod:`altruism_mj.plugins` imports it before the registries
are read). An installed package would declare the same two objects as entry points instead::

    [project.entry-points."altruism_mj.games"]
    merge = "examples.merge:SPEC"
    [project.entry-points."altruism_mj.learning"]
    merge = "examples.merge:LEARNING"

Layout, one file per part of the contract: ``core.py`` (rules and the batched core),
``merge.xml`` (the scene), ``testset.py`` + ``testsets/`` (the test games), ``env.py``
(PettingZoo), ``bench_scene.py``; the learning side in ``learning.py`` and ``figures.py``,
its configs in ``configs/<scale>.toml``.
"""

from __future__ import annotations

from pathlib import Path

from altruism_mj.contract import GameSpec
from altruism_mj.games import register_game
from examples.merge.core import MergeBatch, MergeConfig, full_speed, scripted, yield_to_leader

SPEC: GameSpec[MergeConfig] = register_game(
    GameSpec.from_package(
        __name__,
        description="Merge: two lanes become one; one agent must yield",
        config_type=MergeConfig,
        core=MergeBatch,
        start_shape=(2,),
        policies={"yield_to_leader": scripted(yield_to_leader), "full_speed": scripted(full_speed)},
        selfish="full_speed",
        altruist="yield_to_leader",
        individual_reward="own progress (m) plus own finishing reward (+10 first, +6 second), "
        "-5 to each on a collision",
    )
)

# the learning side (imports training; the benchmark side above does not need it)
from examples.merge import figures, learning  # noqa: E402
from training.games import GameLearning, register  # noqa: E402

LEARNING: GameLearning = register(
    GameLearning.from_module(
        "merge",
        learning,
        figures,
        outcome="merged cleanly",
        configs=Path(__file__).resolve().parent / "configs",
    )
)

__all__ = ["LEARNING", "SPEC", "MergeBatch", "MergeConfig"]
