"""altruism-mj: MuJoCo games for studying altruistic cooperation among learning agents.

This package is the benchmark: scenes, batched game state and rules, test games and rendering.
It never imports ``training``; any learner can drive it.
"""

import altruism_mj.gl  # noqa: F401  (must run before mujoco is imported)
from altruism_mj.errors import AltruismError, ConfigError, ModelError

__version__ = "0.1.0"
__all__ = ["AltruismError", "ConfigError", "ModelError", "__version__"]
