"""The planar driver's hot paths as compiled kernels: its commands, its positions, parking.

Why: :meth:`PlanarDriver.apply <altruism_mj.robots.PlanarDriver.apply>` is about a dozen numpy
calls on (n_envs, agents) arrays at every control step of the stag hunt and the room, each a
microsecond of overhead on a few dozen numbers. :func:`command_inputs` gathers what the
commands need from the state rows (and the complex argument of the turn's wrap, as numpy's
``1j * turn`` forms it), numpy takes the cosine, sine, complex exponential and ``arctan2``
(numba's come from the C library and may differ from numpy's own in the last bit, as the
hallway's ``exp`` does), and :func:`write_commands` writes the commands into the state rows:
the numbers of ``apply(heading, speed * moving)`` bit for bit (``tests/test_fused_step.py``).

The robots' positions are read several times a control step (the rules before and after the
physics, the HLP's inputs, the LLPs' headings), and the room parks every robot that crashes or
leaves: :func:`positions`, :func:`park` and :func:`stop_outside` do in one call each what the
driver's ``xy``, ``move_to`` with ``halt`` and ``stop`` do in several fancy-indexed numpy
operations, the same numbers (``tests/test_fused_hierarchical.py``).
"""

from __future__ import annotations

import numpy as np

from altruism_mj.kernels import inlined_kernel, kernel


@kernel
def command_inputs(
    state: np.ndarray,
    yaw_columns: np.ndarray,
    heading: np.ndarray,
    moving: np.ndarray,
    speed: float,
    rotation: np.ndarray,
    speeds: np.ndarray,
) -> None:
    """``rotation = 1j * (heading - yaw)`` (complex) and ``speeds = speed * moving`` (both
    (n, agents)), the yaw read from the state rows at ``yaw_columns`` (agents,).

    The product is numpy's complex multiplication of 0 + 1j by turn + 0j, each part in its
    order: real ``0 * turn - 1 * 0`` (NaN for an infinite turn), imaginary ``0 * 0 + 1 * turn``
    (+0.0 for a turn of -0.0)."""
    n, agents = heading.shape
    for e in range(n):
        for a in range(agents):
            turn = heading[e, a] - state[e, yaw_columns[a]]
            rotation[e, a] = complex(0.0 * turn - 1.0 * 0.0, 0.0 * 0.0 + 1.0 * turn)
            speeds[e, a] = speed * (1.0 if moving[e, a] else 0.0)


def trigonometry(
    heading: np.ndarray,
    rotation: np.ndarray,
    turn_angle: np.ndarray,
    cos_heading: np.ndarray,
    sin_heading: np.ndarray,
) -> None:
    """What numpy computes between :func:`command_inputs` and :func:`write_commands`, in place:
    ``rotation`` to ``exp(rotation)``, the wrapped turn ``turn_angle`` (``np.angle``'s own
    arithmetic), the heading's cosine and sine. numpy, not a kernel: see the module docstring."""
    np.exp(rotation, out=rotation)
    np.arctan2(rotation.imag, rotation.real, out=turn_angle)
    np.cos(heading, out=cos_heading)
    np.sin(heading, out=sin_heading)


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


@kernel
def positions(
    state: np.ndarray,
    columns: np.ndarray,
    origin: np.ndarray,
    rows: np.ndarray,
    every_row: bool,
    out: np.ndarray,
) -> None:
    """``out[k] = state[row, columns] + origin`` (agents, 2) for each row of the state, or with
    ``every_row`` False each of ``rows``: :meth:`PlanarDriver.xy`'s gather and sum."""
    agents = columns.shape[0]
    for k in range(out.shape[0]):
        e = k if every_row else rows[k]
        for a in range(agents):
            for c in range(2):
                out[k, a, c] = state[e, columns[a, c]] + origin[a, c]


@inlined_kernel
def restart_row(
    state: np.ndarray,
    default_row: np.ndarray,
    xy_columns: np.ndarray,
    origin: np.ndarray,
    e: int,
    xy: np.ndarray,
) -> None:
    """Row ``e`` of the state to ``default_row`` (a model-default reset's row), its robots'
    slides at positions ``xy`` (agents, 2): ``Lockstep.clear`` and the driver's ``place``, for
    a game's compiled reset."""
    for c in range(state.shape[1]):
        state[e, c] = default_row[c]
    for a in range(xy_columns.shape[0]):
        for c in range(2):
            state[e, xy_columns[a, c]] = xy[a, c] - origin[a, c]


@kernel
def park(
    state: np.ndarray,
    xy_columns: np.ndarray,
    velocity_columns: np.ndarray,
    ctrl_columns: np.ndarray,
    origin: np.ndarray,
    env: np.ndarray,
    agent: np.ndarray,
    spots: np.ndarray,
) -> None:
    """Robots (env[k], agent[k]) to ``spots[agent[k]]`` (agents, 2), at rest, their drive
    commands zero and their yaw servo's target kept: ``move_to`` and ``halt``."""
    for k in range(env.shape[0]):
        e, a = env[k], agent[k]
        for c in range(2):
            state[e, xy_columns[a, c]] = spots[a, c] - origin[a, c]
            state[e, velocity_columns[a, c]] = 0.0
            state[e, ctrl_columns[a, c]] = 0.0


@kernel
def stop_outside(state: np.ndarray, ctrl_columns: np.ndarray, keep: np.ndarray) -> None:
    """Zero the drive commands of every robot not in ``keep`` (n, agents): ``stop`` of them."""
    n, agents = keep.shape
    for e in range(n):
        for a in range(agents):
            if not keep[e, a]:
                state[e, ctrl_columns[a, 0]] = 0.0
                state[e, ctrl_columns[a, 1]] = 0.0


def compile_all() -> None:
    """Compile (or load from the disk cache) the kernels for their signatures in the driver."""
    state, columns = np.zeros((1, 4)), np.zeros(1, dtype=np.int64)
    one, flag = np.zeros((1, 1)), np.zeros((1, 1), np.bool_)
    command_inputs(state, columns, one, flag, 1.0, np.zeros((1, 1), np.complex128), one)
    write_commands(state, np.zeros((1, 3), np.int64), columns, one, one, one, one)
    pairs, rows = np.zeros((1, 2), np.int64), np.zeros(1, np.int64)
    positions(state, pairs, np.zeros((1, 2)), rows, True, np.zeros((1, 1, 2)))
    park(state, pairs, pairs, pairs, np.zeros((1, 2)), rows, rows, np.zeros((1, 2)))
    stop_outside(state, np.zeros((1, 3), np.int64), flag)
