"""hallway: the batched core and everything the benchmark declares about the game."""

from altruism_mj.games.hallway.core import *  # noqa: F403
