"""The contact room, learning side: the room's shared stop/go HLP over the game's go path.
Entry point: ``LEARNING``."""

from training.games import GameLearning
from training.games.room_contact import figures, learning

LEARNING = GameLearning.from_module(
    "room_contact",
    learning,
    figures,
    certified=learning.certified,
    outcome="all five out, damage under the threshold",
)
