"""The stag_hunt learning side: experiment, trainer, evaluator and figures."""

from training.games.stag_hunt.learning import *  # noqa: F403
