"""A game variant defined outside the package: the hallway with a heavier robot.

Everything here uses public extension points only:

- the robot is a plain MJCF file next to this module, chosen by path (``game.robot``);
- the PettingZoo environment is registered with :func:`altruism_mj.envs.register`;
- the learning side is registered with :func:`training.games.register`, reusing the hallway's
  batched trainer and evaluator with other defaults.

Call :func:`register` once (an entry point in the group ``altruism_mj.envs`` can do it).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

from altruism_mj import envs
from altruism_mj.games.hallway import HallwayConfig, build_model
from altruism_mj.games.hallway.env import HallwayEnv
from training.config import TrainConfig
from training.games.hallway.learning import HallwayExperiment

ROBOT = str(Path(__file__).resolve().parent / "heavy_slider.xml")
NAME = "heavy_hallway"


def heavy_config() -> HallwayConfig:
    """The hallway's rules with the heavy robot; quick physics as configs/hallway/quick.toml."""
    return HallwayConfig(robot=ROBOT, timestep=0.05, control_period=0.2)


def make_env(**kwargs) -> HallwayEnv:
    """``heavy_hallway-v0``: the hallway environment with the heavy robot by default."""
    defaults = {"robot": ROBOT, "timestep": 0.05, "control_period": 0.2}
    return HallwayEnv(**{**defaults, **kwargs})


@dataclass(frozen=True)
class HeavyHallwayExperiment(HallwayExperiment):
    """The hallway experiment with the heavy robot and quick-scale training by default
    (module level, so that a TOML config or ``--set`` can resolve its annotations)."""

    game: HallwayConfig = field(default_factory=heavy_config)
    train: TrainConfig = field(default_factory=lambda: TrainConfig(episodes=3000))


def register() -> None:
    envs.register(NAME, make_env, version=0, description="hallway with a 2 kg robot")

    from training.games import get_game
    from training.games import register as register_learning

    # the hallway's learning side (trainer, evaluator, report, replay) with this game's
    # name, experiment defaults and scene
    hallway = get_game("hallway")
    register_learning(
        replace(hallway, name=NAME, experiment=HeavyHallwayExperiment, build_model=build_model)
    )
