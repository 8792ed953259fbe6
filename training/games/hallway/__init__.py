"""Continuous Hallway, learning side: two flat FACLs (7^4 rules each) learn forces; the figures
are positions and velocities over time. Registered as an ``altruism_mj.learning`` entry point."""

from training.games import GameLearning
from training.games.hallway import figures, learning

LEARNING = GameLearning.from_module("hallway", learning, figures, outcome="finished together")
