"""stag_hunt: the batched core and everything the benchmark declares about the game."""

from altruism_mj.games.stag_hunt.core import *  # noqa: F403
