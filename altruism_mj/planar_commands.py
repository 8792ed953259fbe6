"""The planar driver's commands as two compiled kernels around numpy's trigonometry.

Why: :meth:`PlanarDriver.apply <altruism_mj.robots.PlanarDriver.apply>` is about a dozen numpy
calls on (n_envs, agents) arrays at every control step of the stag hunt and the room, each a
microsecond of overhead on a few dozen numbers. :func:`command_inputs` gathers what the
commands need from the state rows, numpy takes the cosine, sine and complex exponential (numba's
come from the C library and may differ from numpy's own in the last bit, as the hallway's ``exp``
does), and :func:`write_commands` writes the commands into the state rows: the numbers of
``apply(heading, speed * moving)`` bit for bit (``tests/test_fused_step.py``).
"""

from __future__ import annotations

import numpy as np

from altruism_mj.kernels import kernel


@kernel
def command_inputs(
    state: np.ndarray,
    yaw_columns: np.ndarray,
    heading: np.ndarray,
    moving: np.ndarray,
    speed: float,
    turn: np.ndarray,
    speeds: np.ndarray,
) -> None:
    """``turn = heading - yaw`` and ``speeds = speed * moving`` (both (n, agents)), the yaw read
    from the state rows at ``yaw_columns`` (agents,)."""
    n, agents = heading.shape
    for e in range(n):
        for a in range(agents):
            turn[e, a] = heading[e, a] - state[e, yaw_columns[a]]
            speeds[e, a] = speed * (1.0 if moving[e, a] else 0.0)


@kernel
def write_commands(
    state: np.ndarray,
    ctrl_columns: np.ndarray,
    yaw_columns: np.ndarray,
    speeds: np.ndarray,
    cos_heading: np.ndarray,
    sin_heading: np.ndarray,
    turn_angle: np.ndarray,
) -> None:
    """The slides' velocity commands ``speeds * (cos, sin)`` and, for robots with a speed, the
    yaw servo's target ``yaw + turn_angle`` (the turn wrapped to [-pi, pi]), into the state
    rows at ``ctrl_columns`` (agents, 3: x, y, yaw servo)."""
    n, agents = speeds.shape
    for e in range(n):
        for a in range(agents):
            state[e, ctrl_columns[a, 0]] = speeds[e, a] * cos_heading[e, a]
            state[e, ctrl_columns[a, 1]] = speeds[e, a] * sin_heading[e, a]
            if speeds[e, a] > 0:
                state[e, ctrl_columns[a, 2]] = state[e, yaw_columns[a]] + turn_angle[e, a]


def compile_all() -> None:
    """Compile (or load from the disk cache) the kernels for their signatures in the driver."""
    state, columns = np.zeros((1, 4)), np.zeros(1, dtype=np.int64)
    one = np.zeros((1, 1))
    command_inputs(state, columns, one, np.zeros((1, 1), np.bool_), 1.0, one, one)
    write_commands(state, np.zeros((1, 3), np.int64), columns, one, one, one, one)
