"""Markov Stag Hunt, learning side: one HLP per hunter over cached "to stag" and "to berries"
LLPs (``learning.py``); paths and HLP outputs are its figures. Entry point: ``LEARNING``."""

from training.games import GameLearning
from training.games.stag_hunt import figures, learning

OUTCOME = "two on the stag, one on berries"
LEARNING = GameLearning.from_module("stag_hunt", learning, figures, outcome=OUTCOME)
