"""The hallway learning side: experiment, trainer, evaluator and figures."""

from training.games.hallway.learning import *  # noqa: F403
