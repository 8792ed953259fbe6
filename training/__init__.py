"""How agents learn: fuzzy inference, FACL, the GA, the repeatability study and the CLI.

Imports ``altruism_mj``; never the other way round.
"""
