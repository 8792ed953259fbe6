"""Worked examples of extending altruism-mj from outside the package (see docs/extending.md)."""
