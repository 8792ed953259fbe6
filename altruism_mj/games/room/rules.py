"""The room's rules as compiled kernels (numba), for :class:`RoomBatch
<altruism_mj.games.room.core.RoomBatch>`: which rooms may see a touch within a control period,
the crash and exit judging after physics steps, the exit ranking, a control step's rewards and
termination, and the signed-distance observations.

Why: at the GA's batch these are dozens of numpy calls per control step on (n, 5, 5) arrays,
microseconds each, and the judging runs after every single physics step of the rooms where
robots may touch. The physics stays in ``mujoco.batch.Batch`` and the parking of robots that
left the game in the robot's driver (both called from the core); these kernels do the rest per
room in one pass, bit for bit (``tests/test_kernels.py`` checks each against the numpy code of
the core on random positions):

- every expression is evaluated in the numpy code's order;
- a sum along a short last axis (``np.add.reduce``, ``np.linalg.norm``, ``.sum``) is numpy's: the
  identity 0.0 first, then each element in order;
- ``np.hypot`` and ``np.sqrt`` give the same bits in both (checked on 8 million random pairs),
  and the stable sorts (``argsort(kind="stable")``) keep the first of equal keys first.
"""

from __future__ import annotations

import numpy as np

from altruism_mj.kernels import kernel
from altruism_mj.planar_commands import restart_row

N_ROBOTS = 5
#: rows of :func:`step_rules`' ``values`` output
REWARD, TERMS, SPLIT_EXIT, SPLIT_CRASH, INDIVIDUAL = 0, slice(1, 5), 5, 6, 7
N_VALUES = 8
#: the ``stepping`` argument when every room steps (``masked`` False: never read)
NO_MASK = np.zeros(0, dtype=np.bool_)


@kernel
def _maximum(a: float, b: float) -> float:
    """``np.maximum`` of two floats: NaN if either is."""
    if a != a or b != b:
        return a + b
    return a if a >= b else b


@kernel
def may_touch(
    xy: np.ndarray,
    vel: np.ndarray,
    ids: np.ndarray,
    command_speed: np.ndarray,
    in_room: np.ndarray,
    period: float,
    crash_distance: float,
    near: np.ndarray,
) -> None:
    """``near[k]``: two robots in room ``ids[k]`` could touch within one control period (the
    bound of ``RoomBatch._may_touch``); ``xy`` and ``vel`` (len(ids), 5, 2) are its rows."""
    reach = np.empty(N_ROBOTS)
    for k in range(len(ids)):
        env = ids[k]
        for i in range(N_ROBOTS):
            speed = _maximum(np.hypot(vel[k, i, 0], vel[k, i, 1]), command_speed[env, i])
            reach[i] = 1.5 * speed * period + 0.05
        hit = False
        for i in range(N_ROBOTS):
            for j in range(i + 1, N_ROBOTS):
                if in_room[env, i] and in_room[env, j]:
                    dx = xy[k, i, 0] - xy[k, j, 0]
                    dy = xy[k, i, 1] - xy[k, j, 1]
                    gap = np.sqrt(0.0 + dx * dx + dy * dy) - crash_distance
                    hit = hit or gap <= reach[i] + reach[j]
        near[k] = hit


@kernel
def judge(
    hull: np.ndarray,
    xy: np.ndarray,
    xy0: np.ndarray,
    ids: np.ndarray,
    in_room: np.ndarray,
    steps: np.ndarray,
    crash_step: np.ndarray,
    exit_time: np.ndarray,
    exit_rank: np.ndarray,
    sub0: int,
    nsub: int,
    substeps: int,
    timestep: float,
    crash2: float,
    exit_y: float,
    park: np.ndarray,
) -> tuple[int, int]:
    """Crashes and exits of rooms ``ids`` after physics steps sub0 .. sub0 + nsub, as
    ``RoomBatch._judge`` (``hull``, ``xy`` and ``xy0`` are its (len(ids), 5, .) rows).

    Updates ``in_room``, ``crash_step``, ``exit_time`` and ``exit_rank`` (N_ROBOTS: exited,
    ranked at the end of the control step) in place and returns (crashes, exits); the robots to
    park are ``park[:, :crashes]`` (crashed) and ``park[:, crashes:crashes + exits]`` (exited),
    as (room, robot) rows, in the order of ``np.nonzero``.
    """
    crashed = np.zeros(N_ROBOTS, dtype=np.bool_)
    crashes = 0
    for k in range(len(ids)):
        env = ids[k]
        for i in range(N_ROBOTS):
            crashed[i] = False
            if in_room[env, i]:
                for j in range(N_ROBOTS):
                    if j != i and in_room[env, j]:
                        gap2 = 0.0
                        for d in range(hull.shape[2]):
                            delta = hull[k, i, d] - hull[k, j, d]
                            gap2 += delta * delta
                        crashed[i] = crashed[i] or gap2 < crash2
        for i in range(N_ROBOTS):
            if crashed[i]:
                crash_step[env, i] = steps[env] * substeps + sub0 + nsub
                in_room[env, i] = False
                park[0, crashes] = env
                park[1, crashes] = i
                crashes += 1
    exits = 0
    for k in range(len(ids)):
        env = ids[k]
        for i in range(N_ROBOTS):
            if in_room[env, i] and xy[k, i, 1] >= exit_y:
                y0, y1 = xy0[k, i, 1], xy[k, i, 1]
                frac = (exit_y - y0) / _maximum(y1 - y0, 1e-12)
                frac = min(_maximum(frac, 0.0), 1.0) if frac == frac else frac
                exit_time[env, i] = (steps[env] * substeps + sub0 + nsub * frac) * timestep
                in_room[env, i] = False
                exit_rank[env, i] = N_ROBOTS
                park[0, crashes + exits] = env
                park[1, crashes + exits] = i
                exits += 1
    return crashes, exits


@kernel
def judge_rows(
    state: np.ndarray,
    xy_columns: np.ndarray,
    origin: np.ndarray,
    xy: np.ndarray,
    xy0: np.ndarray,
    ids: np.ndarray,
    in_room: np.ndarray,
    steps: np.ndarray,
    crash_step: np.ndarray,
    exit_time: np.ndarray,
    exit_rank: np.ndarray,
    sub0: int,
    nsub: int,
    substeps: int,
    timestep: float,
    crash2: float,
    exit_y: float,
    park: np.ndarray,
) -> tuple[int, int]:
    """:func:`judge` of robots whose hull is their xy (slides and a yaw hinge, the hull on the
    yaw axis), read from the state rows of ``ids`` at ``xy_columns`` (5, 2) plus ``origin``
    into ``xy`` (len(ids), 5, 2): ``PlanarDriver.xy(ids)``'s numbers, without its gather."""
    for k in range(len(ids)):
        for i in range(N_ROBOTS):
            for d in range(2):
                xy[k, i, d] = state[ids[k], xy_columns[i, d]] + origin[i, d]
    return judge(
        xy, xy, xy0, ids, in_room, steps, crash_step, exit_time, exit_rank, sub0, nsub,
        substeps, timestep, crash2, exit_y, park,
    )  # fmt: skip


@kernel
def rank_exits(exit_rank: np.ndarray, exit_time: np.ndarray, new_exit: np.ndarray) -> None:
    """``core.rank_exits`` in place: this step's exits (ranked ``N_ROBOTS``) get the ranks after
    the earlier ones by exit time, exact ties to the lower index; ``new_exit`` marks them."""
    for e in range(exit_rank.shape[0]):
        count = 0
        for i in range(N_ROBOTS):
            new_exit[e, i] = exit_rank[e, i] == N_ROBOTS
            count += 1 if 0 <= exit_rank[e, i] < N_ROBOTS else 0
        for i in range(N_ROBOTS):
            if new_exit[e, i]:
                order = 0  # the place of i in a stable sort of the new exits' times
                for j in range(N_ROBOTS):
                    if new_exit[e, j] and (
                        exit_time[e, j] < exit_time[e, i]
                        or (j < i and exit_time[e, j] == exit_time[e, i])
                    ):
                        order += 1
                exit_rank[e, i] = count + order


@kernel
def before_step(
    steps: np.ndarray,
    stepping: np.ndarray,
    masked: bool,
    decision_steps: int,
    in_room: np.ndarray,
    crash_step: np.ndarray,
    deciding: np.ndarray,
    crashed_before: np.ndarray,
) -> None:
    """What ``RoomBatch.step`` notes before the robots move: who is charged a decision, and who
    had crashed already."""
    for e in range(steps.shape[0]):
        charged = (not masked or stepping[e]) and steps[e] % decision_steps == 0
        for i in range(N_ROBOTS):
            deciding[e, i] = charged and in_room[e, i]
            crashed_before[e, i] = crash_step[e, i] >= 0


@kernel
def step_rules(
    steps: np.ndarray,
    stepping: np.ndarray,
    masked: bool,
    max_steps: int,
    in_room: np.ndarray,
    exit_rank: np.ndarray,
    crash_step: np.ndarray,
    crashed_before: np.ndarray,
    deciding: np.ndarray,
    w: np.ndarray,
    exit_rewards: np.ndarray,
    crash_reward: float,
    decision_cost: float,
    crashed: np.ndarray,
    values: np.ndarray,
    flags: np.ndarray,
) -> None:
    """A control step's rules after the robots moved (``RoomBatch.step``): advances ``steps``
    (of the ``stepping`` rooms when ``masked``) and writes ``crashed`` (n, 5) in this step,
    ``values`` (8, n, 5): the reward, the terms decision, exit, crash, team, the unweighted
    exit and crash parts, R_ind; and ``flags`` (3, n): terminated, truncated, success."""
    for e in range(steps.shape[0]):
        live = not masked or stepping[e]
        if live:
            steps[e] += 1
        nobody = True
        everyone_out = True
        team = 0.0
        for i in range(N_ROBOTS):
            crashed[e, i] = crash_step[e, i] >= 0 and not crashed_before[e, i]
            nobody = nobody and not in_room[e, i]
            everyone_out = everyone_out and exit_rank[e, i] >= 0
            rank = exit_rank[e, i]
            exit_part = exit_rewards[min(max(rank, 0), N_ROBOTS - 1)] if rank >= 0 else 0.0
            crash_part = crash_reward if crash_step[e, i] >= 0 else 0.0
            values[SPLIT_EXIT, e, i] = exit_part
            values[SPLIT_CRASH, e, i] = crash_part
            team += exit_part + crash_part
        terminated = live and nobody
        truncated = live and not nobody and steps[e] >= max_steps
        done = terminated or truncated
        team_term = (1.0 - w[e]) * team * 1.0 if done else 0.0
        for i in range(N_ROBOTS):
            decision = decision_cost if deciding[e, i] else 0.0
            exit_term, crash_term = 0.0, 0.0
            if done:
                exit_term = w[e] * values[SPLIT_EXIT, e, i]
                crash_term = w[e] * values[SPLIT_CRASH, e, i]
            else:
                values[SPLIT_EXIT, e, i] = 0.0
                values[SPLIT_CRASH, e, i] = 0.0
            values[1, e, i] = decision
            values[2, e, i] = exit_term
            values[3, e, i] = crash_term
            values[4, e, i] = team_term
            values[REWARD, e, i] = decision + exit_term + crash_term + team_term
            values[INDIVIDUAL, e, i] = (
                decision + values[SPLIT_EXIT, e, i] + values[SPLIT_CRASH, e, i]
            )
        flags[0, e] = terminated
        flags[1, e] = truncated
        flags[2, e] = done and everyone_out


@kernel
def signed_distances(xy: np.ndarray, in_room: np.ndarray, absent: float, out: np.ndarray) -> None:
    """``core.signed_distances`` into ``out`` (n, 5, 5): per robot the 4 others' signed
    distances nearest first (a stable sort; robots gone count as ``-absent``), then the
    door's distance."""
    key = np.empty(N_ROBOTS)
    signed = np.empty(N_ROBOTS)
    order = np.empty(N_ROBOTS, dtype=np.int64)
    for e in range(xy.shape[0]):
        for i in range(N_ROBOTS):
            for j in range(N_ROBOTS):
                dx = xy[e, j, 0] - xy[e, i, 0]
                dy = xy[e, j, 1] - xy[e, i, 1]
                dist = np.hypot(dx, dy)
                if j == i or not in_room[e, j]:
                    signed[j], key[j] = -absent, np.inf
                else:
                    signed[j], key[j] = (dist if dy > 0.0 else -dist), dist
                # insertion sort, stable: j goes after every earlier key not greater than its
                at = j
                while at > 0 and key[order[at - 1]] > key[j]:
                    order[at] = order[at - 1]
                    at -= 1
                order[at] = j
            for m in range(N_ROBOTS - 1):
                out[e, i, m] = signed[order[m]]
            dx = xy[e, i, 0] - 5.0
            dy = xy[e, i, 1] - 10.0
            out[e, i, N_ROBOTS - 1] = np.sqrt(0.0 + dx * dx + dy * dy)


@kernel
def reset_rows(
    state: np.ndarray,
    reset_row: np.ndarray,
    xy_columns: np.ndarray,
    yaw_columns: np.ndarray,
    ctrl_columns: np.ndarray,
    origin: np.ndarray,
    ids: np.ndarray,
    starts: np.ndarray,
    runs: np.ndarray,
    episodes: np.ndarray,
    steps: np.ndarray,
    in_room: np.ndarray,
    exit_rank: np.ndarray,
    exit_time: np.ndarray,
    command_speed: np.ndarray,
    crash_step: np.ndarray,
) -> None:
    """``RoomBatch.reset`` of rooms ``ids`` in one call: room ``ids[k]`` to the model's default
    state row, its robots at ``starts[runs[k], episodes[k]]`` (starts (runs, episodes, 5, 2))
    at rest facing north (the yaw and its servo's target pi / 2), as the driver's
    ``set_pose`` writes them, every robot in the room, none exited, crashed or commanded.

    Why: the numpy reset (the gather of the starts, the row copy, the pose's fancy-indexed
    writes, the bookkeeping) is some twenty calls, in every control step where a room ends."""
    north = np.pi / 2
    for k in range(ids.shape[0]):
        e = ids[k]
        restart_row(state, reset_row, xy_columns, origin, e, starts[runs[k], episodes[k]])
        for i in range(N_ROBOTS):
            state[e, yaw_columns[i]] = north
            state[e, ctrl_columns[i, 2]] = north
            in_room[e, i] = True
            exit_rank[e, i] = -1
            exit_time[e, i] = np.nan
            command_speed[e, i] = 0.0
            crash_step[e, i] = -1
        steps[e] = 0


def compile_all() -> None:
    """Compile (or load from the disk cache) every kernel for its signatures in the core."""
    n5 = (1, N_ROBOTS)
    xy, f, i64, b = np.zeros((*n5, 2)), np.zeros(n5), np.zeros(n5, np.int64), np.zeros(n5, bool)
    one, ids = np.zeros(1, np.int64), np.zeros(1, np.int64)
    may_touch(xy, xy, ids, f, b, 1.0, 1.0, np.zeros(1, bool))
    judge(xy, xy, xy, ids, b, one, i64, f, i64, 0, 1, 1, 1.0, 1.0, 1.0,
          np.zeros((2, N_ROBOTS), np.int64))  # fmt: skip
    judge_rows(np.zeros((1, 4)), np.zeros((N_ROBOTS, 2), np.int64), np.zeros((N_ROBOTS, 2)), xy,
               xy, ids, b, one, i64, f, i64, 0, 1, 1, 1.0, 1.0, 1.0,
               np.zeros((2, N_ROBOTS), np.int64))  # fmt: skip
    rank_exits(i64, f, b)
    before_step(one, NO_MASK, False, 1, b, i64, b, b)
    step_rules(one, NO_MASK, False, 1, b, i64, i64, b, b, np.zeros(1), np.zeros(N_ROBOTS), 1.0,
               1.0, b, np.zeros((N_VALUES, *n5)), np.zeros((3, 1), bool))  # fmt: skip
    signed_distances(xy, b, 1.0, np.zeros((1, N_ROBOTS, N_ROBOTS)))
    columns = np.zeros((N_ROBOTS, 2), np.int64)
    reset_rows(np.zeros((1, 4)), np.zeros(4), columns, np.zeros(N_ROBOTS, np.int64),
               np.zeros((N_ROBOTS, 3), np.int64), np.zeros((N_ROBOTS, 2)), ids,
               np.zeros((1, 1, N_ROBOTS, 2)), ids, ids, one.copy(), b, i64, f, f.copy(),
               i64.copy())  # fmt: skip
