"""The settings every FACL learner section shares, declared once.

Each game's ``learner`` section (the hallway's and the merge's flat FACLs, the hierarchical
games' HLPs) subclasses :class:`FACLSettings` and adds its own inputs and limits, so the
learning rates, the time step the gamma genes are stated on, the exploration switch and the
kernel backend have one
key, one default, one range and one text in every game. A game whose reference values differ
(the room's rates) overrides the field in its subclass.
"""

from __future__ import annotations

from dataclasses import dataclass

from altruism_mj.config import setting


@dataclass(frozen=True)
class FACLSettings:
    """Learning rates, discount time step and exploration term of a game's FACLs."""

    alpha: float = setting(0.1, "critic learning rate (SPEC: 0.1)", lo=0.0)
    beta: float = setting(0.05, "actor learning rate (SPEC: 0.05)", lo=0.0)
    gamma_step: float | None = setting(
        None,
        "seconds the gamma genes are stated per (the reference's: 0.001 for the hallway, one"
        " iteration; 3.0 for an HLP, one decision); unset: per learning step. The learner uses"
        " gamma ** (learning step / gamma_step)",
        lo=0.0,
        lo_open=True,
    )
    clip_exploration: bool = setting(
        True,
        "the actor update's exploration term is the clipped u' - u (true), or the noise drawn"
        " (false; the reference's procedure does not say; the output is clipped either way)",
    )
    kernels: str = setting(
        "numba",
        "how the learner's control-step work runs: 'numba' (compiled kernels) or 'numpy' (the"
        " reference); both give the same results bit for bit",
        choices=("numba", "numpy"),
    )
