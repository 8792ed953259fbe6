"""The room learning side: experiment, trainer, evaluator and figures."""

from training.games.room.learning import *  # noqa: F403
