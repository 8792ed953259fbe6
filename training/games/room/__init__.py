"""Leaving a Room, learning side: one stop/go HLP shared by five robots over a cached "go" LLP;
``certify.py`` certifies the test set against that LLP. Entry point: ``LEARNING``."""

from training.games import GameLearning
from training.games.room import certify, figures, learning

LEARNING = GameLearning.from_module(
    "room", learning, figures, certified=certify.certified_for, outcome="all five out, no crash"
)
