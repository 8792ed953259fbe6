"""room: the batched core and everything the benchmark declares about the game."""

from altruism_mj.games.room.core import *  # noqa: F403
