"""The room's whole training control step in a few compiled calls around the physics.

Why: with every part compiled, a room control step of the trainer's generic loop still made
some 120 Python-level calls (docs/performance.md). Here the parts are one kernel before the
physics (:func:`before_physics`: the positions, who decides, the signed distances, the HLP's
decisions, stop or go, the LLP's headings, the decision charges, the commands' inputs), one
after the commands' trigonometry (:func:`commands`: the commands, the stops of robots gone,
and which rooms may see a touch), one judge after the far rooms' physics and one after each
physics step of the near rooms (:func:`judge_far`, :func:`judge_near`: crashes and exits, the
parking), and one at the end (:func:`after_physics`: the exit ranks, the rewards, the HLP's
collected rewards and terminal TD steps). MuJoCo keeps the physics (the far rooms in one call,
the near ones a physics step at a time, as :meth:`RoomBatch.move` steps them) and numpy the
trigonometry (``planar_commands`` says why). The kernels call the kernels the parts call, in
the same order, so the numbers are those of the parts and of the numpy reference, bit for bit
(``tests/test_fused_hierarchical.py``).

:class:`RoomControl` is the room's :class:`~training.learners.hierarchical_trainer.FusedControl`.
"""

from __future__ import annotations

import numpy as np

from altruism_mj.games.room import RoomBatch, RoomConfig
from altruism_mj.games.room.core import CRASH_PARK, EXIT_PARK, EXIT_Y, N_ROBOTS, RoomRows
from altruism_mj.games.room.rules import (
    before_step,
    judge_rows,
    may_touch,
    rank_exits,
    reset_rows,
    signed_distances,
    step_rules,
)
from altruism_mj.kernels import entry_point, inlined_kernel, kernel
from altruism_mj.planar_commands import (
    command_inputs,
    park,
    positions,
    stop_outside,
    trigonometry,
    write_commands,
)
from training.learners.episodes import deciding_slots
from training.learners.fuzzy import FuzzyGrid
from training.learners.hierarchical import HighLevelPolicy, LowLevelPolicies
from training.learners.hierarchical_trainer import ControlLoop, warm_fused
from training.learners.kernels import decide, finish, headings

_NO_IDS = np.zeros(0, dtype=np.int64)


@kernel
def before_physics(
    noise: np.ndarray,
    decision_steps: int,
    live: np.ndarray,
    ids: np.ndarray,
    masked: bool,
    rows: tuple,
    x0: np.ndarray,
    deciding: np.ndarray,
    obs: np.ndarray,
    go_rows: np.ndarray,
    moving: np.ndarray,
    heading: np.ndarray,
    rotation: np.ndarray,
    charged: np.ndarray,
    crashed_before: np.ndarray,
    hlp: tuple,
    llp: tuple,
) -> int:
    """A control step up to its trigonometry: read the positions before the physics (``x0``,
    every room's), mark the stepping rooms (``ids`` when ``masked``), who decides (the robots
    in the room of the ``live`` rooms at a decision), their signed distances (``obs``), their
    decisions (``kernels.decide`` with the HLP's arguments ``hlp`` and the step's ``noise``)
    and from them who goes (an output <= 0), every robot's heading (``kernels.headings``,
    ``llp`` its arguments after the positions and before ``which``'s), the decision charges
    and earlier crashes (``rules.before_step``) and the commands' inputs of the robots that go
    and are in the room. Returns ``decide``'s count (0 where nobody decides; < 0 its report)."""
    state, xy_columns, origin, yaw_columns, speed, absent = rows[:6]
    in_room, steps, crash_step, command_speed, stepping, go = rows[6:]
    n = in_room.shape[0]
    positions(state, xy_columns, origin, _NO_IDS, True, x0)
    if masked:
        stepping[:] = False
        for k in range(ids.shape[0]):
            stepping[ids[k]] = True
    k = 0
    if deciding_slots(steps, decision_steps, live, in_room, deciding):
        signed_distances(x0, in_room, absent, obs)
        k = decide(obs.reshape((n * N_ROBOTS, N_ROBOTS)), deciding, noise, *hlp)
        if k < 0:
            return k
        output = hlp[-3]
        for e in range(n):
            for i in range(N_ROBOTS):
                go[e, i] = output[N_ROBOTS * e + i] <= 0.0
    lo, hi, scale, top, strides, corner, actor, centre, limit = llp
    headings(x0, lo, hi, scale, top, strides, corner, go_rows, actor, centre, limit, heading)
    before_step(steps, stepping, masked, decision_steps, in_room, crash_step, charged,
                crashed_before)  # fmt: skip
    for e in range(n):
        for i in range(N_ROBOTS):
            moving[e, i] = go[e, i] and in_room[e, i]
    command_inputs(state, yaw_columns, heading, moving, speed, rotation, command_speed)
    return k


@kernel
def commands(
    rows: tuple,
    cos_heading: np.ndarray,
    sin_heading: np.ndarray,
    turn_angle: np.ndarray,
    ids: np.ndarray,
    x0: np.ndarray,
    split: tuple,
) -> tuple[int, int]:
    """The commands into the state rows (``planar_commands.write_commands``), zero drive for
    the robots gone (``stop_outside``), and the rooms ``ids`` split by whether two robots may
    touch within the period (``rules.may_touch``; all of them with ``exact``): the far ones'
    ids and positions first in ``split``'s buffers, then the near ones', and their ids again as
    the batch's int32 simulation ids (``ids`` are sorted and unique, so they are too: what
    ``BatchedSim.step_unchecked`` takes). Returns (far, near)."""
    state, ctrl_columns, yaw_columns, velocity_columns, command_speed, in_room = rows[:6]
    period, crash_distance, exact = rows[6:]
    near, vel, xy, far_ids, near_ids, xy_far, xy_near, far_sims, near_sims = split
    write_commands(state, ctrl_columns, yaw_columns, command_speed, cos_heading, sin_heading,
                   turn_angle)  # fmt: skip
    stop_outside(state, ctrl_columns, in_room)
    m = ids.shape[0]
    for k in range(m):
        e = ids[k]
        for i in range(N_ROBOTS):
            for d in range(2):
                xy[k, i, d] = x0[e, i, d]
                vel[k, i, d] = state[e, velocity_columns[i, d]]
    if exact:
        near[:m] = True
    else:
        may_touch(xy[:m], vel[:m], ids, command_speed, in_room, period, crash_distance, near[:m])
    n_far, n_near = 0, 0
    for k in range(m):
        if near[k]:
            near_ids[n_near] = ids[k]
            near_sims[n_near] = ids[k]
            xy_near[n_near] = xy[k]
            n_near += 1
        else:
            far_ids[n_far] = ids[k]
            far_sims[n_far] = ids[k]
            xy_far[n_far] = xy[k]
            n_far += 1
    return n_far, n_near


@inlined_kernel
def _judge_and_park(
    rows: tuple, judged: np.ndarray, xy0: np.ndarray, ids: np.ndarray, sub0: int, nsub: int
) -> tuple[int, int]:
    """``RoomBatch._compiled_judge``: the crashes and exits of rooms ``ids`` after physics
    steps sub0 .. sub0 + nsub (``rules.judge_rows``, the positions judged into ``judged``),
    then the crashed robots parked, then the exited ones (``planar_commands.park``, their
    command speed zeroed): ``_park_judged``'s order. Returns (crashes, exits)."""
    state, xy_columns, velocity_columns, ctrl_columns, origin, in_room, steps = rows[:7]
    crash_step, exit_time, exit_rank, substeps, timestep, crash2, park_list = rows[7:14]
    command_speed, crash_spots, exit_spots = rows[14:]
    crashes, exits = judge_rows(state, xy_columns, origin, judged, xy0, ids, in_room, steps,
                                crash_step, exit_time, exit_rank, sub0, nsub, substeps,
                                timestep, crash2, EXIT_Y, park_list)  # fmt: skip
    for first, count, spots in ((0, crashes, crash_spots), (crashes, exits, exit_spots)):
        if count:
            env, robot = park_list[0, first : first + count], park_list[1, first : first + count]
            park(state, xy_columns, velocity_columns, ctrl_columns, origin, env, robot, spots)
            for j in range(count):
                command_speed[env[j], robot[j]] = 0.0
    return crashes, exits


@kernel
def judge_far(rows: tuple, judged: np.ndarray, split: tuple, n_far: int) -> int:
    """The far rooms' judge after their whole period of physics (``split`` as
    :func:`commands` wrote it); returns the crashes found (late ones: a period's judge)."""
    far_ids, xy_far = split[3], split[5]
    substeps = rows[10]
    crashes, _ = _judge_and_park(rows, judged[:n_far], xy_far[:n_far], far_ids[:n_far], 0,
                                 substeps)  # fmt: skip
    return crashes


@kernel
def judge_near(rows: tuple, judged: np.ndarray, split: tuple, n_near: int, k: int) -> None:
    """The near rooms' judge after their physics step ``k`` (``split`` as :func:`commands`
    wrote it, its near positions the ones before step 0): the positions before step ``k`` in
    ``split``'s buffer at even ``k``, in ``judged`` at odd ones, those after it in the other
    (read again after a parking, as ``RoomBatch._near_period`` does)."""
    near_ids, xy_near = split[4][:n_near], split[6][:n_near]
    before, after = (xy_near, judged[:n_near]) if k % 2 == 0 else (judged[:n_near], xy_near)
    crashes, exits = _judge_and_park(rows, after, before, near_ids, k, 1)
    if crashes or exits:
        state, xy_columns, origin = rows[0], rows[1], rows[4]
        positions(state, xy_columns, origin, near_ids, False, after)


@kernel
def after_physics(
    ids: np.ndarray, masked: bool, rows: tuple, ending: np.ndarray, finish_args: tuple
) -> int:
    """A control step after its physics: the exit ranks (``rules.rank_exits``), the rules
    (``rules.step_rules``), every robot's reward into the HLP's collected rewards, and where
    rooms ended their robots' terminal TD steps (``kernels.finish``, ``ending`` scratch
    (n * 5,)). Returns how many rooms ended, or ``finish``'s report (< 0)."""
    steps, stepping, max_steps, in_room, exit_rank, exit_time, crash_step = rows[:7]
    crashed_before, charged, w, exit_rewards, crash_reward, decision_cost = rows[7:13]
    crashed, values, flags, new_exit = rows[13:]
    rank_exits(exit_rank, exit_time, new_exit)
    step_rules(steps, stepping, masked, max_steps, in_room, exit_rank, crash_step,
               crashed_before, charged, w, exit_rewards, crash_reward, decision_cost, crashed,
               values, flags)  # fmt: skip
    collected = finish_args[12]
    n, ended = flags.shape[1], 0
    for e in range(n):
        for i in range(N_ROBOTS):
            collected[N_ROBOTS * e + i] += values[0, e, i]  # the HLP's collect, every slot
        ended += 1 if flags[0, e] or flags[1, e] else 0
    if ended:
        for e in range(n):
            for i in range(N_ROBOTS):
                ending[N_ROBOTS * e + i] = flags[0, e] or flags[1, e]
        k = finish(ending, *finish_args)
        if k < 0:
            return k
    return ended


def compile_all() -> None:
    """Compile (or load from the disk cache) the kernels, by one fused step and one restart
    of a one-room batch (:func:`~training.learners.hierarchical_trainer.warm_fused`); the
    judges, which a step calls only where its robots are far or near, when the step is built
    (their entry points)."""
    room = [(0.0, 10.0)]
    warm_fused(RoomControl.of, RoomBatch(1, RoomConfig()),
               FuzzyGrid([(-4.0, 4.0)] * 4 + [(0.0, 12.0)], 3),
               np.zeros(N_ROBOTS, dtype=np.int64), FuzzyGrid(room * 2, 3), 1)  # fmt: skip


class RoomControl:
    """The room's fused control step (see the module docstring) on one batch: ``env`` with
    the driver's state rows (:meth:`RoomBatch.compiled_rows`), ``hlp`` and ``llps`` compiled,
    built after the trainer set the batch's ``w``."""

    @classmethod
    def of(
        cls, env: RoomBatch, hlp: HighLevelPolicy, llps: LowLevelPolicies, loop: ControlLoop
    ) -> RoomControl | None:
        """The fused step of ``env``, or None where its judges read the robots through the
        driver (the trainer then plays the parts)."""
        rows = env.compiled_rows()
        return None if rows is None else cls(env, rows, hlp, llps, loop)

    def __init__(
        self,
        env: RoomBatch,
        rows: RoomRows,
        hlp: HighLevelPolicy,
        llps: LowLevelPolicies,
        loop: ControlLoop,
    ):
        assert env.last_step is not None  # compiled_rows() made it
        self.env, self.hlp, self.loop, self._rows = env, hlp, loop, rows
        self.outcome = env.last_step
        n, shape = env.n_envs, (env.n_envs, N_ROBOTS)
        self._x0 = np.empty((*shape, 2))
        self._deciding = np.zeros(n * N_ROBOTS, dtype=bool)
        self._ending = np.zeros(n * N_ROBOTS, dtype=bool)
        self._obs = np.empty((*shape, N_ROBOTS))
        self._stepping = np.zeros(n, dtype=bool)
        # who goes, from the HLP's outputs (zeros before any decision: everyone goes)
        self._go = hlp.output.reshape(shape) <= 0.0
        self._moving = np.empty(shape, dtype=bool)
        self._heading = np.empty(shape)
        self._rotation = np.empty(shape, dtype=np.complex128)
        self._turn, self._cos, self._sin = (np.empty(shape) for _ in range(3))
        self._new_exit = np.empty(shape, dtype=bool)
        self._judged = np.empty((*shape, 2))
        self._split = (
            np.empty(n, dtype=bool), np.empty((*shape, 2)), np.empty((*shape, 2)),
            np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64),
            np.empty((*shape, 2)), np.empty((*shape, 2)),
            np.empty(n, dtype=np.int32), np.empty(n, dtype=np.int32),
        )  # fmt: skip
        # the HLP's kernel arguments: its tables stay the same arrays through a training
        self._decide, self._finish = hlp.kernel_arguments()
        self._go_rows = np.zeros(shape, dtype=np.int64)  # the one LLP, row 0
        self._llp = (*llps.grid.kernel_args, np.ascontiguousarray(llps.actor), llps.centre, np.pi)
        r = rows
        self._before = (
            r.state, r.xy_columns, r.origin, r.yaw_columns, r.speed, r.absent_distance,
            r.in_room, r.steps, r.crash_step, r.command_speed, self._stepping, self._go,
        )  # fmt: skip
        self._commands = (
            r.state, r.ctrl_columns, r.yaw_columns, r.velocity_columns, r.command_speed,
            r.in_room, r.period, r.crash_distance, r.exact,
        )  # fmt: skip
        self._judge = (
            r.state, r.xy_columns, r.velocity_columns, r.ctrl_columns, r.origin, r.in_room,
            r.steps, r.crash_step, r.exit_time, r.exit_rank, r.substeps, r.timestep,
            r.crash_distance**2, r.park, r.command_speed, CRASH_PARK, EXIT_PARK,
        )  # fmt: skip
        self._after = (
            r.steps, self._stepping, r.max_steps, r.in_room, r.exit_rank, r.exit_time,
            r.crash_step, r.crashed_before, r.deciding, r.w, r.exit_rewards, r.crash_reward,
            r.decision_cost, r.crashed, r.values, r.flags, self._new_exit,
        )  # fmt: skip
        # the judges take the same tuples at every call: skip numba's typing of them (the near
        # rooms' judge runs after each of their physics steps)
        self._judge_far = entry_point(judge_far, self._judge, self._judged, self._split, 0)
        self._judge_near = entry_point(judge_near, self._judge, self._judged, self._split, 0, 0)

    def step(self, noise_row: int, ids: np.ndarray, n_live: int) -> int:
        """One control step of the ``ids`` (``n_live`` of them) rooms; returns how many ended
        (their outcome in :attr:`outcome`, the HLP's terminal steps taken)."""
        env, loop, rows = self.env, self.loop, self._rows
        masked = n_live != env.n_envs
        heading = self._heading
        k = before_physics(
            loop.noise[noise_row], loop.decision_steps, loop.live, ids, masked, self._before,
            self._x0, self._deciding, self._obs, self._go_rows, self._moving, heading,
            self._rotation, rows.deciding, rows.crashed_before, self._decide, self._llp,
        )  # fmt: skip
        if k > 0:  # decided(k)'s bookkeeping, without its call
            self.hlp.decisions += 1
        elif k < 0:
            self.hlp.decided(k)
        trigonometry(heading, self._rotation, self._turn, self._cos, self._sin)
        n_far, n_near = commands(self._commands, self._cos, self._sin, self._turn, ids,
                                 self._x0, self._split)  # fmt: skip
        sim, substeps = env.sim, rows.substeps
        if n_far:  # the rooms where no robots may touch: a whole period at once
            sim.step_unchecked(self._split[7][:n_far], substeps)
            crashes = self._judge_far(self._judge, self._judged, self._split, n_far)
            if crashes and substeps > 1:
                env.late_crashes += crashes
        if n_near:  # the others a physics step at a time, each judged at once
            env.near_steps += n_near
            near_sims, judge_near_rooms = self._split[8][:n_near], self._judge_near
            for k in range(substeps):  # over physics steps, not rooms
                sim.step_unchecked(near_sims, 1)
                judge_near_rooms(self._judge, self._judged, self._split, n_near, k)
        ended: int = after_physics(ids, masked, self._after, self._ending, self._finish)
        if ended < 0:
            self.hlp.finished(ended)
        return ended

    def restart(self, n_restart: int) -> None:
        """Reset the ``loop.restart`` rooms (its first ``n_restart``) to their next starts."""
        r, loop = self._rows, self.loop
        games, runs, episodes = loop.restart
        reset_rows(r.state, r.reset_row, r.xy_columns, r.yaw_columns, r.ctrl_columns, r.origin,
                   games[:n_restart], loop.starts, runs[:n_restart], episodes[:n_restart],
                   r.steps, r.in_room, r.exit_rank, r.exit_time, r.command_speed,
                   r.crash_step)  # fmt: skip
