"""The contact room, learning side: the room's shared stop/go HLP over a go LLP (learned on the
wheeled robot, or the game's scripted path); ``certify.py`` certifies the test set against the
learned LLP. Entry point: ``LEARNING``."""

from training.games import GameLearning
from training.games.room_contact import certify, figures, learning

LEARNING = GameLearning.from_module(
    "room_contact",
    learning,
    figures,
    certified=certify.certified,
    outcome="all five out, damage under the threshold",
)
