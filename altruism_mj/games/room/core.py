"""Leaving a Room (SPEC 2.3): five round robots leave a 10 x 10 m room through one door; those
that collide crash and leave the game, so some must wait while others pass.

Agents: ``r0`` ... ``r4``, planar point-mass robots (``models/robots/point_mass.xml``, a 0.15 m
collision sphere) driven by a heading and a go/stop flag: a going robot moves along its heading
at ``speed``, a stopped one gets a zero velocity command and holds its place. The command is held
over ``control_period``; decisions (charged ``decision_cost``) fall every ``decision_period``.

Geometry (``models/scenes/room.xml``): the room's interior is x, y in [0, 10]; the door, of
width ``door_width``, is centred at (5, 10) in the north wall (0.2 m thick). A robot **exits**
when its centre reaches y >= ``EXIT_Y`` = 10.35 (the wall's outer face plus the robot radius,
so it is fully outside). "Closer to the exit in y" means a larger y (SPEC's sign convention).

Rules (every choice the SPEC leaves open is a config field; see ``docs/room.md``):

- **Crash.** Two robots in the room crash when their centres are closer than
  ``crash_distance`` (0.3 m) after a physics step. With 0.15 m spheres this is exactly the
  condition under which MuJoCo creates a robot-robot contact (sphere-sphere distance < 0 with
  zero margin), and the contact is real: robots push each other and the walls with MuJoCo's
  solver. The rule uses the centre distance, because it is computed for the whole batch from
  qpos without contact buffers; ``tests/test_room.py`` checks that it agrees with MuJoCo's
  contact list step by step. Detection is exact to the physics step although the control is
  held over ``substeps``: an environment in which two robots *could* touch within the control
  period (their gap is within a conservative bound of their speeds times the period) is stepped
  one physics step at a time and checked after each; all others take the whole period in one
  batched call (no pair can touch there; a final check would still catch one and count it in
  ``late_crashes``, which the tests require to stay 0). The crash is reported in the physics
  step after which the contact exists, i.e. the step whose state MuJoCo's collision detection
  first finds touching.
- **Leaving the game.** A robot that crashes (R_ind = ``crash_reward``, -2) or exits leaves the
  game at once: it is parked outside the room (exited robots north of the door, crashed ones
  south of the room), stops, no longer pays decision costs and no longer counts in anyone's
  observation.
- **Exit order** pays ``exit_rewards`` (8, 7, 6, 5, 4) in the order of the exit instants
  (interpolated inside the physics step; exact ties go to the lower robot index).
- **Rewards.** Every robot in the room pays ``decision_cost`` (-0.1) at every decision instant
  (t = 0, 3, 6, ... s). When the episode ends every robot gets ``R_i = w R_ind_i + (1 - w) R_team``
  with ``R_team = sum_j R_ind_j``; a robot still in the room at the time limit has R_ind = 0.
  The ``info`` terms, summing exactly to the reward in this order, are ``decision``, ``exit``
  (w times the exit reward), ``crash`` (w times the crash reward) and ``team`` ((1 - w) R_team).
- **Individual reward R_ind** (no ``w``, no team part; what the altruism measures compare): the
  robot's exit-order reward or the crash reward, plus the decision costs it paid (a robot pays
  one at every decision instant it spends in the room, so waiting costs decisions). Its terms
  (``GameStep.individual_terms``, adding up to it exactly in this order) are ``decision``,
  ``exit`` and ``crash``, unweighted; a robot still in the room at the time limit has 0 for
  exit and crash.
- **Selfish policy** (the altruism counterfactual, ``SPEC.selfish``): ``all_go``, always go,
  never wait. Scripted altruist: ``polite`` (go only if nobody ahead is within 1 m).
- **Episode end.** When no robot is left in the room (``terminated``), or at
  ``max_episode_seconds`` (``truncated``); both pay the terminal rewards.
- **Success** (the test's pass condition): all five exited and none crashed.

Worked example (SPEC): 3 exit and 2 crash, R_team = 8 + 7 + 6 - 2 - 2 = 17; with w = 0.8629 a
crashed robot gets 0.8629 * (-2) + 0.1371 * 17 = 0.6049.

Observations (the shared HLP's inputs, SPEC 2.3): per robot 5 signed distances, the 4 other
robots sorted nearest first (Euclidean centre distance, positive when the other robot's y is
larger, i.e. it is closer to the exit in y) and then the distance to the door's centre (always
positive: the door is the exit). A robot that has left the game appears as ``-absent_distance``
(far behind). Sorting makes the inputs independent of robot names, which one HLP shared by
all robots needs.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType

import mujoco
import numpy as np

from altruism_mj.compiled_step import StepOutcome
from altruism_mj.config import setting
from altruism_mj.contract import GameStep, PlanarAction
from altruism_mj.errors import ModelError
from altruism_mj.games.clock import HierarchicalClock, seconds
from altruism_mj.games.lockstep import PlanarLockstep
from altruism_mj.robots import PlanarDriver, drive, planar_robot
from altruism_mj.scene import build_scene

AGENTS = ("r0", "r1", "r2", "r3", "r4")
N_ROBOTS = 5
ROOM = 10.0  # interior side, m (fixed by models/scenes/room.xml)
DOOR = np.array([5.0, 10.0])  # door centre on the wall's inner face
WALL_THICKNESS = 0.2
REWARD_TERMS = ("decision", "exit", "crash", "team")
#: R_ind by term, in the order in which they add up to ``GameStep.individual``.
INDIVIDUAL_TERMS = ("decision", "exit", "crash")
#: Parking spots (x, y) of robots that left the game, one per robot index.
EXIT_PARK = np.stack([1.0 + 2.0 * np.arange(N_ROBOTS), np.full(N_ROBOTS, 12.4)], axis=1)
CRASH_PARK = np.stack([1.0 + 2.0 * np.arange(N_ROBOTS), np.full(N_ROBOTS, -1.0)], axis=1)


@dataclass(frozen=True)
class RoomConfig(HierarchicalClock):
    """Physics, geometry and payoffs of Leaving a Room. Defaults are the quick scale."""

    timestep: float = seconds(0.02, "physics timestep, s")
    control_period: float = seconds(0.2, "seconds a command is held (a multiple of timestep)")
    max_episode_seconds: float = seconds(80.0, "episode time limit, s (SPEC: 80)")
    door_width: float = setting(
        1.0, "width of the door gap, m (assumed; a robot is 0.3 m wide)", lo=0.31, hi=9.0
    )
    speed: float = setting(0.5, "speed of a going robot, m/s (assumed)", lo=0.0, lo_open=True)
    crash_distance: float = setting(
        0.3, "two robots whose centres are closer than this crash, m (SPEC: 0.3)", lo=0.0
    )
    exit_rewards: tuple[float, float, float, float, float] = setting(
        (8.0, 7.0, 6.0, 5.0, 4.0), "R_ind by exit order, first to fifth (SPEC: 8, 7, 6, 5, 4)"
    )
    crash_reward: float = setting(-2.0, "R_ind of a crashed robot (SPEC: -2)")
    decision_cost: float = setting(
        -0.1, "reward of every decision of a robot in the room (SPEC: -0.1)"
    )
    start_door_distance: float = setting(
        5.0, "starts are at least this far from the door's centre, m (SPEC: 5)", lo=0.0
    )
    start_gap: float = setting(
        0.6, "minimum distance between robot centres at the start, m (no overlaps)", lo=0.3
    )
    start_margin: float = setting(
        0.3, "minimum distance of a start from the walls' inner faces, m", lo=0.15
    )
    absent_distance: float = setting(
        10.0, "signed distance that stands for a robot that has left the game, m", lo=0.0
    )
    robot: str = setting(
        "point_mass", "planar robot with a sphere collision geom (models/robots or a path)"
    )

    def validate(self) -> None:
        self.check_hierarchical_clock()


#: A robot has exited when its centre is past the wall's outer face by a robot radius.
EXIT_Y = ROOM + WALL_THICKNESS + 0.15


def build_model(
    config: RoomConfig, extra_edit: Callable[[mujoco.MjSpec, list], None] | None = None
) -> mujoco.MjModel:
    """The room with its door cut to ``door_width`` and five robots with contacts on.

    Assembled by :func:`altruism_mj.scene.build_scene` (point mass or diff drive, chosen by
    ``robot``), with two edits before compiling: the north wall's two segments are resized to
    leave the door gap, and each robot's one collision sphere (the geom whose contact bits
    include 1; a diff drive's wheels and casters use bit 2, the floor's) gets contype and
    conaffinity 1 and condim 1 (frictionless: a robot pressed to a wall slides along it instead
    of sticking, and contacts are cheaper). ``extra_edit(spec, bodies)``, when given, runs after
    these edits: a game built on this room (``room_contact``) adds its sensors and contact
    settings there instead of repeating the room's assembly.
    """
    interface, _ = planar_robot(config.robot, config.timestep)
    half = config.door_width / 2.0

    def edit(spec: mujoco.MjSpec, bodies: list) -> None:
        outer = ROOM + WALL_THICKNESS  # the segments reach the outer corners
        for name, lo, hi in (
            ("wall_north_west", -WALL_THICKNESS, DOOR[0] - half),
            ("wall_north_east", DOOR[0] + half, outer),
        ):
            geom = spec.geom(name)
            if geom is None:
                raise ModelError(f"room scene has no geom named '{name}'")
            geom.size = [(hi - lo) / 2.0, geom.size[1], geom.size[2]]
            geom.pos = [(hi + lo) / 2.0, geom.pos[1], geom.pos[2]]
        sill = spec.geom("door_sill")
        if sill is not None:
            sill.size = [half, sill.size[1], sill.size[2]]
        for body in bodies:
            colliding = 0
            for geom in body.find_all(mujoco.mjtObj.mjOBJ_GEOM):
                if (geom.contype | geom.conaffinity) & 1:
                    if geom.type != mujoco.mjtGeom.mjGEOM_SPHERE:
                        raise ModelError(
                            f"robot '{config.robot}': the room needs sphere collision geoms, "
                            f"'{geom.name}' is not one"
                        )
                    geom.contype, geom.conaffinity, geom.condim = 1, 1, 1
                    colliding += 1
            if colliding != 1:
                raise ModelError(
                    f"robot '{config.robot}' needs exactly one collision sphere, has {colliding}"
                )
        if extra_edit is not None:
            extra_edit(spec, bodies)

    return build_scene("room", config.robot, AGENTS, interface, timestep=config.timestep, edit=edit)


def terminal_rewards(
    exit_rank: np.ndarray, crashed: np.ndarray, w: np.ndarray, config: RoomConfig
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Terminal terms (each (n, 5)) and R_ind (n, 5) from exit ranks (-1: none) and crashes."""
    w = np.asarray(w, dtype=np.float64).reshape(-1, 1)
    exit_part, crash_part = terminal_parts(exit_rank, crashed, config)
    individual = exit_part + crash_part
    team = individual.sum(axis=1, keepdims=True)
    terms = {
        "exit": w * exit_part,
        "crash": w * crash_part,
        "team": (1.0 - w) * team * np.ones_like(individual),
    }
    return terms, individual


def terminal_parts(
    exit_rank: np.ndarray, crashed: np.ndarray, config: RoomConfig
) -> tuple[np.ndarray, np.ndarray]:
    """The terminal R_ind (n, 5) by term: the exit-order reward and the crash reward."""
    exit_rank = np.asarray(exit_rank)
    table = np.asarray(config.exit_rewards, dtype=np.float64)
    exit_part = np.where(exit_rank >= 0, table[np.clip(exit_rank, 0, N_ROBOTS - 1)], 0.0)
    crash_part = np.where(np.asarray(crashed), config.crash_reward, 0.0)
    return exit_part, crash_part


def sum_terms(terms: dict[str, np.ndarray]) -> np.ndarray:
    """The reward: the terms added in the fixed order of REWARD_TERMS (so sums are exact)."""
    return ((terms["decision"] + terms["exit"]) + terms["crash"]) + terms["team"]


@dataclass
class RoomStep(GameStep):
    """One room control step. The reward is the decision costs, plus the terminal reward in the
    step that ends the game; ``terminated``: nobody left in the room; ``truncated``: the time
    limit came first; ``success``: the game ended with all five out and no crash."""

    exited: np.ndarray = None  # type: ignore[assignment]  # (n_envs, 5) exited in this step
    crashed: np.ndarray = None  # type: ignore[assignment]  # (n_envs, 5) crashed in this step
    deciding: np.ndarray = None  # type: ignore[assignment]  # (n_envs, 5) charged a decision


@dataclass(frozen=True)
class RoomRows:
    """What compiled code needs to play a room control step in the state rows itself: the
    driver's columns, the rules' state and numbers, and the outputs :attr:`RoomBatch.last_step`
    reads (:meth:`RoomBatch.compiled_rows`). Every array is the core's own, written in place
    by the kernels (:mod:`altruism_mj.games.room.rules`)."""

    state: np.ndarray  # (n, nstate) the simulations' state rows
    reset_row: np.ndarray  # (nstate,) the row of a model-default reset
    xy_columns: np.ndarray  # (5, 2) each robot's x and y slide; + origin: the position
    velocity_columns: np.ndarray  # (5, 2) each robot's x and y slide velocities
    origin: np.ndarray  # (5, 2)
    yaw_columns: np.ndarray  # (5,) each robot's yaw
    ctrl_columns: np.ndarray  # (5, 3) each robot's x, y and yaw servo commands
    speed: float
    period: float  # s, a control period
    substeps: int  # physics steps a control period
    timestep: float  # s, a physics step
    crash_distance: float
    decision_steps: int
    max_steps: int
    exit_rewards: np.ndarray  # (5,) by exit rank
    crash_reward: float
    decision_cost: float
    absent_distance: float  # the signed distance of a robot gone
    exact: bool  # every room stepped one physics step at a time (tests)
    in_room: np.ndarray  # (n, 5)
    exit_rank: np.ndarray  # (n, 5)
    exit_time: np.ndarray  # (n, 5)
    crash_step: np.ndarray  # (n, 5)
    command_speed: np.ndarray  # (n, 5)
    steps: np.ndarray  # (n,)
    w: np.ndarray  # (n,) the self-interest weights
    park: np.ndarray  # (2, n * 5) scratch: the judges' parking lists
    values: np.ndarray  # (N_VALUES, n, 5): row REWARD is last_step.reward
    flags: np.ndarray  # (3, n) bool: terminated, truncated, success
    crashed: np.ndarray  # (n, 5) bool: crashed in the last step
    deciding: np.ndarray  # (n, 5) bool: charged a decision in the last step
    crashed_before: np.ndarray  # (n, 5) bool: had crashed before the last step


@functools.cache
def _rules() -> ModuleType:
    """The compiled rules (:mod:`altruism_mj.games.room.rules`), imported on first use: numba's
    import costs 0.3 s, and an import statement in a method about 0.4 us a call."""
    from altruism_mj.games.room import rules

    return rules


class RoomBatch(PlanarLockstep):
    """n rooms in lockstep: crashes judged per physics step, exits ranked, robots parked.

    ``kernels``: "numba" judges the rules (the touch bound, crashes and exits, exit ranks, a
    step's rewards, the observations) in compiled kernels (:mod:`altruism_mj.games.room.rules`),
    "numpy" in the numpy code below (the reference); both give the same numbers bit for bit.
    The physics is ``mujoco.batch.Batch`` either way. A trainer sets it from its learner's
    ``kernels`` setting.
    """

    agents = AGENTS
    kernels = "numba"
    keeps_positions = True  # move(), drive() and reset() forget them (positions_now)
    n_agents = N_ROBOTS
    obs_size = 5

    def __init__(self, n_envs: int, config: RoomConfig, nthread: int = 0):
        model = build_model(config)
        super().__init__(n_envs, config, model, AGENTS, nthread)
        driver = type(self.driver)
        bases = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{a}/base") for a in AGENTS]
        hulls = [
            g
            for g in range(model.ngeom)
            if model.geom_contype[g] & 1 and model.geom_bodyid[g] in bases
        ]
        self.robot_radius = float(model.geom_size[hulls[0], 0])
        #: the collision sphere's centre in the root body: crashes are judged between these
        self.hull_offset = model.geom_pos[hulls[0]].copy()
        #: a slide-and-yaw robot keeps a hull on its yaw axis over its xy: skip the 3-D point
        self._hull_is_xy = driver.upright and not self.hull_offset[:2].any()
        self.command_speed: np.ndarray = np.zeros((n_envs, N_ROBOTS))  # the speed each was told
        self.in_room = np.zeros((n_envs, N_ROBOTS), dtype=bool)
        self.exit_rank = np.full((n_envs, N_ROBOTS), -1, dtype=np.int64)
        self.exit_time = np.full((n_envs, N_ROBOTS), np.nan)  # s since the episode began
        self.crash_step = np.full((n_envs, N_ROBOTS), -1, dtype=np.int64)  # physics step
        self.exact = False  # True: step every environment one physics step at a time (tests)
        self.late_crashes = 0  # crashes found only at the end of a control period (must stay 0)
        self.near_steps = 0  # environment-control-steps that were stepped substep by substep
        self._pairs = np.triu(np.ones((N_ROBOTS, N_ROBOTS), dtype=bool), 1)
        # advance()'s outputs, made at its first call (the rules module imports numba) and
        # overwritten at each: values, flags, then crashed, deciding and crashed before
        self._step_outputs: tuple[np.ndarray, ...] = ()
        self.last_step: StepOutcome | None = None
        # what a compiled control step reads every time, read once: the driver whose robots a
        # judge kernel reads in the state rows (None: through the driver), the config's
        # derived numbers, and the scratch of the judges' parking lists and positions
        planar = self.driver
        self._rows: PlanarDriver | None = None
        if self._hull_is_xy and isinstance(planar, PlanarDriver) and planar.xy_columns is not None:
            self._rows = planar
        self._decision_steps, self._max_steps = config.decision_steps, config.max_steps
        self._exit_rewards = np.asarray(config.exit_rewards, dtype=np.float64)
        self._park_scratch = np.empty((2, n_envs * N_ROBOTS), dtype=np.int64)
        self._judged_scratch = np.empty((n_envs, N_ROBOTS, 2))

    # named accessors (agent_xy, agent_vel, agent_yaw, time: PlanarLockstep) ------------------
    def crashed(self) -> np.ndarray:
        """(n_envs, 5) robots that crashed in the current episode."""
        return self.crash_step >= 0

    def exited(self) -> np.ndarray:
        """(n_envs, 5) robots that exited in the current episode."""
        return self.exit_rank >= 0

    def observations(self) -> np.ndarray:
        """(n_envs, 5, 5): each robot's signed distances (4 others nearest first, then door)."""
        if self.kernels == "numba":
            rules = _rules()
            obs = np.empty((self.n_envs, N_ROBOTS, 5))
            rules.signed_distances(
                self.positions_now(), self.in_room, self.config.absent_distance, obs
            )
            return obs
        return signed_distances(self.agent_xy(), self.in_room, self.config.absent_distance)

    # dynamics --------------------------------------------------------------------------------
    def reset(self, ids: np.ndarray, starts: np.ndarray) -> None:
        """Put environments ``ids`` at rest at ``starts`` (len(ids), 5, 2), all in the room."""
        ids = reset_in_room(self, ids, starts)
        self.command_speed[ids] = 0.0
        self.crash_step[ids] = -1

    def sample_starts(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """(n, 5, 2) uniform starts in the room, far enough from the door, walls and each other.

        Rejection rounds over the whole batch (never a loop over environments): a robot too
        close to the door, or to a lower-numbered robot, is redrawn.
        """
        cfg = self.config
        lo, hi = cfg.start_margin, ROOM - cfg.start_margin
        return spread_starts(rng, n, lo, hi, cfg.start_gap, cfg.start_door_distance)

    def _park(self, env: np.ndarray, robot: np.ndarray, spots: np.ndarray) -> None:
        """Move robots (env[k], robot[k]) to their parking spots, at rest, commands off."""
        if not len(env):
            return
        if self._compiled_rows and self.kernels == "numba":  # one call, the same writes
            self.driver.park(env, robot, spots)  # type: ignore[attr-defined]
        else:
            self.driver.move_to(env, robot, spots[robot])
            self.driver.halt(env, robot)
        self.command_speed[env, robot] = 0.0

    def _may_touch(self, ids: np.ndarray, xy: np.ndarray) -> np.ndarray:
        """(len(ids),) whether two robots in the room could touch within one control period.

        A first-order velocity servo never overshoots its command (nor does a wheel servo the
        chassis speed it drives), so a robot's speed over the period is at most
        max(current speed, commanded speed); a factor 1.5 and 5 cm of slack cover contact
        pushes and wall bounces.
        """
        vel = self.agent_vel(ids)
        if self.kernels == "numba":
            rules = _rules()
            near = np.empty(len(ids), dtype=bool)
            cfg = self.config
            rules.may_touch(
                xy,
                vel,
                ids,
                self.command_speed,
                self.in_room,
                cfg.control_period,
                cfg.crash_distance,
                near,
            )
            return near
        reach = np.maximum(np.hypot(vel[..., 0], vel[..., 1]), self.command_speed[ids])
        reach = 1.5 * reach * self.config.control_period + 0.05
        gap = np.linalg.norm(xy[:, :, None] - xy[:, None], axis=-1) - self.config.crash_distance
        inside = self.in_room[ids]
        both = inside[:, :, None] & inside[:, None] & self._pairs
        return (both & (gap <= reach[:, :, None] + reach[:, None])).any(axis=(1, 2))

    def _judge(self, ids: np.ndarray, xy0: np.ndarray, sub0: int, nsub: int) -> np.ndarray:
        """Crashes and exits of environments ``ids`` after physics steps sub0 .. sub0 + nsub.

        ``xy0`` (len(ids), 5, 2) are the positions before these steps. Crashed and exited
        robots are parked at once, so they take no further part in the physics. Returns the
        positions of ``ids`` after it: the ones judged, read again only if a robot was parked
        (the next physics step's ``xy0``, without a second gather).
        """
        cfg = self.config
        if self.kernels == "numba":
            xy, parked = self._compiled_judge(ids, xy0, sub0, nsub)
            return self.agent_xy(ids) if parked else xy
        xy = self.agent_xy(ids)
        hull = xy if self._hull_is_xy else self.driver.point(self.hull_offset, ids)
        inside = self.in_room[ids]
        gap2 = ((hull[:, :, None] - hull[:, None]) ** 2).sum(-1)
        touching = (gap2 < cfg.crash_distance**2) & inside[:, :, None] & inside[:, None]
        touching[:, np.arange(N_ROBOTS), np.arange(N_ROBOTS)] = False
        crash = touching.any(axis=2)
        crashed = bool(crash.any())
        if crashed:
            if nsub > 1:
                self.late_crashes += int(crash.sum())
            e, r = np.nonzero(crash)
            env = ids[e]
            self.crash_step[env, r] = self.steps[env] * cfg.substeps + sub0 + nsub
            self.in_room[env, r] = False
            self._park(env, r, CRASH_PARK)
        out = self.in_room[ids] & (xy[..., 1] >= EXIT_Y)
        exited = bool(out.any())
        if exited:
            e, r = np.nonzero(out)
            env = ids[e]
            y0, y1 = xy0[e, r, 1], xy[e, r, 1]
            frac = np.clip((EXIT_Y - y0) / np.maximum(y1 - y0, 1e-12), 0.0, 1.0)
            self.exit_time[env, r] = (
                self.steps[env] * cfg.substeps + sub0 + nsub * frac
            ) * cfg.timestep
            self.in_room[env, r] = False
            self.exit_rank[env, r] = N_ROBOTS  # ranked at the end of the control step
            self._park(env, r, EXIT_PARK)
        return self.agent_xy(ids) if crashed or exited else xy

    def drive(self, heading: np.ndarray, go: np.ndarray, ids: np.ndarray | None = None) -> None:
        """Pure locomotion, no rules (no crashes, exits or parking): for training LLPs.

        Robots with ``go`` (n_envs, 5) move along ``heading`` for one control period; walls and
        robots still collide physically.
        """
        speed = self.config.speed * np.asarray(go, dtype=bool)
        self.forget_positions()
        self.driver.apply(np.asarray(heading, dtype=np.float64), speed)
        self.sim.step(ids)

    def move(
        self, heading: np.ndarray, go: np.ndarray, ids: np.ndarray | None = None
    ) -> np.ndarray:
        """Drive robots with ``go`` (n_envs, 5) along ``heading`` for one control period.

        Robots that left the game get no command. Returns the (n_envs, 5) robots that exited in
        this period (their ranks are set by the caller's ordering; see :meth:`step`).
        """
        cfg = self.config
        every = ids is None or len(ids) == self.n_envs
        ids = np.arange(self.n_envs) if ids is None else np.asarray(ids, dtype=np.int64)
        n_ids = len(ids)
        # the positions before the physics: read by the HLPs and the LLPs too (positions_now)
        xy0 = (self.positions_now() if every else self.positions_now()[ids]) if n_ids else None
        self.forget_positions()
        before = None if self.kernels == "numba" else self.exit_rank.copy()
        moving = np.asarray(go, dtype=bool) & self.in_room
        if self.kernels == "numba":
            speed = drive(self.driver, heading, moving, cfg.speed)
        else:
            speed = cfg.speed * moving
            self.driver.apply(np.asarray(heading, dtype=np.float64), speed)
        self.command_speed = speed
        if self._compiled_rows and self.kernels == "numba":  # robots that left: zero commands
            self.driver.stop_outside(self.in_room)  # type: ignore[attr-defined]
        else:
            out = ~self.in_room  # robots that already left keep zero commands
            if np.count_nonzero(out):  # numpy's cheapest "any" and indices on a few dozen cells
                e, r = out.nonzero()
                self.driver.stop(e, r)
        if xy0 is not None:
            near = np.ones(n_ids, bool) if self.exact else self._may_touch(ids, xy0)
            far_ids, near_ids = ids[~near], ids[near]
            if len(far_ids):
                self.sim.step(far_ids)  # every simulation: the C step, its ids checked once
                self._judge(far_ids, xy0[~near], 0, self.sim.substeps)
            if len(near_ids):
                self.near_steps += len(near_ids)
                self._near_period(near_ids, xy0[near])
        if self.kernels == "numba":
            rules = _rules()
            new_exit = np.empty((self.n_envs, N_ROBOTS), dtype=bool)
            rules.rank_exits(self.exit_rank, self.exit_time, new_exit)
            return new_exit
        assert before is not None
        self.exit_rank, new_exit = rank_exits(self.exit_rank, before, self.exit_time)
        return new_exit

    def _near_period(self, ids: np.ndarray, xy: np.ndarray) -> None:
        """A control period of environments ``ids`` where robots may touch: its physics steps
        one at a time, each judged at once; ``xy`` (len(ids), 5, 2) the positions before it.

        A near room steps ten times a period, so what a step costs besides the physics counts
        tenfold: the ids are checked once (:meth:`BatchedSim.stepper`) and, compiled with the
        robots' xy in the state rows, the judge's arguments are gathered once, leaving two
        calls a physics step (the step and ``judge_rows``).
        """
        cfg, substeps = self.config, self.sim.substeps
        step = self.sim.stepper(ids)  # the ids checked once, not at each physics step
        driver = self._rows
        if self.kernels != "numba" or driver is None:
            for k in range(substeps):  # over physics steps, not environments
                step(1)
                xy = self._judge(ids, xy, k, 1)
            return
        judge_rows = _rules().judge_rows
        park = self._park_scratch
        head = (self.sim.state, driver.xy_columns, driver.origin)
        rest = (ids, self.in_room, self.steps, self.crash_step, self.exit_time, self.exit_rank)
        tail = (1, substeps, cfg.timestep, cfg.crash_distance**2, EXIT_Y, park)
        judged = np.empty_like(xy)
        for k in range(substeps):
            step(1)
            crashes, exits = judge_rows(*head, judged, xy, *rest, k, *tail)
            if crashes or exits:
                self._park_judged(park, crashes, exits, 1)
                judged = self.agent_xy(ids)  # the positions after the parking
            xy, judged = judged, xy  # this step's positions are the next one's xy0

    def _park_judged(self, park: np.ndarray, crashes: int, exits: int, nsub: int) -> None:
        """Park the robots a judge kernel found crashed (the first ``crashes`` columns of
        ``park``: environment, robot) and exited (the next ``exits``)."""
        if crashes and nsub > 1:
            self.late_crashes += crashes
        if crashes:
            self._park(park[0, :crashes], park[1, :crashes], CRASH_PARK)
        if exits:
            done = slice(crashes, crashes + exits)
            self._park(park[0, done], park[1, done], EXIT_PARK)

    def _compiled_judge(
        self, ids: np.ndarray, xy0: np.ndarray, sub0: int, nsub: int
    ) -> tuple[np.ndarray, bool]:
        """:meth:`_judge` in a kernel; only the parking of robots that left stays here.

        Returns the positions judged (len(ids), 5, 2) and whether a robot was parked. A robot
        whose hull is its xy, with its slides in the state rows, is read there by the kernel
        (``judge_rows``); any other through the driver."""
        rules = _rules()
        cfg = self.config
        park = self._park_scratch
        rest = (
            ids,
            self.in_room,
            self.steps,
            self.crash_step,
            self.exit_time,
            self.exit_rank,
            sub0,
            nsub,
            self.sim.substeps,  # cfg.substeps, without recomputing it every physics step
            cfg.timestep,
            cfg.crash_distance**2,
            EXIT_Y,
            park,
        )
        driver = self._rows
        if driver is not None:
            xy = self._judged_scratch[: len(ids)]  # the caller's until the next judge
            state, columns = self.sim.state, driver.xy_columns
            crashes, exits = rules.judge_rows(state, columns, driver.origin, xy, xy0, *rest)
        else:
            xy = self.agent_xy(ids)
            hull = xy if self._hull_is_xy else self.driver.point(self.hull_offset, ids)
            crashes, exits = rules.judge(hull, xy, xy0, *rest)
        self._park_judged(park, crashes, exits, nsub)
        return xy, bool(crashes or exits)

    def step(self, action: PlanarAction, ids: np.ndarray | None = None) -> RoomStep:
        """One control step of the game for ``ids`` (default all); others stand still, reward 0.

        ``action`` is (heading (n, 5), go (n, 5) bool). At a decision instant (every
        ``decision_steps`` control steps, from t = 0) each robot in the room is charged
        ``decision_cost`` before it moves.
        """
        if self.kernels == "numba":
            return self._compiled_step(action, ids)
        heading, go = action
        cfg = self.config
        stepping = np.zeros(self.n_envs, dtype=bool)
        stepping[np.arange(self.n_envs) if ids is None else ids] = True
        deciding = (stepping & (self.steps % cfg.decision_steps == 0))[:, None] & self.in_room
        crashed_before = self.crashed()
        exited = self.move(heading, go, ids)
        crashed = self.crashed() & ~crashed_before
        self.steps += stepping
        nobody = ~self.in_room.any(axis=1)
        terminated = stepping & nobody
        truncated = stepping & ~nobody & (self.steps >= cfg.max_steps)
        done = terminated | truncated
        terms, _ = terminal_rewards(self.exit_rank, self.crashed(), self.w, cfg)
        keep = done[:, None]
        terms = {k: np.where(keep, v, 0.0) for k, v in terms.items()}
        terms["decision"] = np.where(deciding, cfg.decision_cost, 0.0)
        reward = sum_terms(terms)
        exit_part, crash_part = terminal_parts(self.exit_rank, self.crashed(), cfg)
        split = {
            "decision": terms["decision"],
            "exit": np.where(keep, exit_part, 0.0),
            "crash": np.where(keep, crash_part, 0.0),
        }
        individual = (split["decision"] + split["exit"]) + split["crash"]  # INDIVIDUAL_TERMS
        success = done & (self.exit_rank >= 0).all(axis=1)
        return RoomStep(
            reward,
            terms,
            terminated,
            truncated,
            success,
            individual,
            split,
            exited=exited,
            crashed=crashed,
            deciding=deciding,
        )

    def compiled_rows(self) -> RoomRows | None:
        """The core's arrays for a control step played in compiled code that writes the state
        rows itself (the hierarchical trainer's fused step); None where the judges read the
        robots through the driver. Its outputs are :attr:`last_step`'s arrays. The arrays are
        the core's until it is reset or stepped otherwise: ``w`` as set before."""
        driver = self._rows
        columns = None if driver is None else driver.command_columns
        if driver is None or columns is None or driver.xy_columns is None:
            return None
        velocity = driver.velocity_columns
        assert velocity is not None  # with the xy columns
        self._outcome()
        self.forget_positions()  # the compiled step reads them itself and keeps none
        cfg = self.config
        return RoomRows(
            self.sim.state,
            self._reset_row,
            driver.xy_columns,
            velocity,
            driver.origin,
            *columns,
            float(cfg.speed),
            float(cfg.control_period),
            self.sim.substeps,
            float(cfg.timestep),
            float(cfg.crash_distance),
            self._decision_steps,
            self._max_steps,
            self._exit_rewards,
            float(cfg.crash_reward),
            float(cfg.decision_cost),
            float(cfg.absent_distance),
            self.exact,
            self.in_room,
            self.exit_rank,
            self.exit_time,
            self.crash_step,
            self.command_speed,
            self.steps,
            self.w,
            self._park_scratch,
            *self._step_outputs,
        )

    def _outcome(self) -> StepOutcome:
        """:attr:`last_step`, its arrays (values, flags, then crashed, deciding and crashed
        before) made at the first call (the rules module imports numba) and overwritten by
        each compiled step."""
        if self.last_step is None:
            rules, shape = _rules(), (self.n_envs, N_ROBOTS)
            values = np.zeros((rules.N_VALUES, *shape))
            flags = np.zeros((3, self.n_envs), dtype=bool)
            self._step_outputs = (values, flags, *np.zeros((3, *shape), dtype=bool))
            self.last_step = StepOutcome(values[rules.REWARD], *flags)
        return self.last_step

    def advance(self, action: PlanarAction, ids: np.ndarray | None = None) -> int:
        """:meth:`step` without building a :class:`RoomStep`: its reward, termination and
        success in :attr:`last_step` (the
        :class:`~altruism_mj.compiled_step.CompiledGameStep` seam). Returns how many games
        ended."""
        self._outcome()
        values, flags = self._step_outputs[:2]
        if self.kernels != "numba":
            step = self.step(action, ids)
            values[_rules().REWARD] = step.reward
            flags[:] = step.terminated, step.truncated, step.success
        else:
            self._compiled_rules(action, ids, *self._step_outputs)
        return int(np.count_nonzero(flags[:2]))  # terminated, truncated: never both

    def _compiled_step(self, action: PlanarAction, ids: np.ndarray | None) -> RoomStep:
        """:meth:`step` with its rules in two kernels around :meth:`move`, the same numbers."""
        rules, n = _rules(), self.n_envs
        values = np.empty((rules.N_VALUES, n, N_ROBOTS))
        flags = np.empty((3, n), dtype=bool)
        crashed, deciding, crashed_before = np.empty((3, n, N_ROBOTS), dtype=bool)
        exited = self._compiled_rules(action, ids, values, flags, crashed, deciding, crashed_before)
        decision, exit_term, crash_term, team = values[rules.TERMS]
        terms = {"exit": exit_term, "crash": crash_term, "team": team, "decision": decision}
        split = {
            "decision": decision,
            "exit": values[rules.SPLIT_EXIT],
            "crash": values[rules.SPLIT_CRASH],
        }
        return RoomStep.from_kernel(
            values,
            flags,
            (rules.REWARD, rules.INDIVIDUAL),
            terms,
            split,
            exited=exited,
            crashed=crashed,
            deciding=deciding,
        )

    def _compiled_rules(
        self,
        action: PlanarAction,
        ids: np.ndarray | None,
        values: np.ndarray,
        flags: np.ndarray,
        crashed: np.ndarray,
        deciding: np.ndarray,
        crashed_before: np.ndarray,
    ) -> np.ndarray:
        """The rules kernel before :meth:`move`, the move, and the rules kernel after it, into
        the arrays given (:func:`altruism_mj.games.room.rules.step_rules`' outputs); returns
        the robots that exited in the step."""
        rules = _rules()
        heading, go = action
        cfg, n = self.config, self.n_envs
        stepping, masked = rules.NO_MASK, ids is not None
        if masked:
            stepping = np.zeros(n, dtype=bool)
            stepping[ids] = True
        rules.before_step(
            self.steps,
            stepping,
            masked,
            self._decision_steps,
            self.in_room,
            self.crash_step,
            deciding,
            crashed_before,
        )
        exited = self.move(heading, go, ids)
        rules.step_rules(
            self.steps,
            stepping,
            masked,
            self._max_steps,
            self.in_room,
            self.exit_rank,
            self.crash_step,
            crashed_before,
            deciding,
            self.w,
            self._exit_rewards,
            float(cfg.crash_reward),
            float(cfg.decision_cost),
            crashed,
            values,
            flags,
        )
        return exited

    def snapshot(self, action: PlanarAction | None) -> dict[str, np.ndarray]:
        """Trace frame: positions, yaws, and go (1) / stop (0) of the robots still in the room."""
        if action is None:
            go = np.full((self.n_envs, N_ROBOTS), np.nan)
        else:
            go = np.where(self.in_room, np.asarray(action[1], dtype=np.float64), np.nan)
        return {"position": self.agent_xy(), "yaw": self.agent_yaw(), "go": go}

    def outcome(self) -> dict[str, np.ndarray]:
        """End-of-game facts: exit ranks (-1: none) and crash steps (physics step, -1: none)."""
        return {"exit_rank": self.exit_rank.copy(), "crash_step": self.crash_step.copy()}


def reset_in_room(core: PlanarLockstep, ids: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Reset ``core``'s environments ``ids`` to rest at ``starts`` (len(ids), 5, 2), facing
    north, every robot in the room and none exited; returns ``ids`` as an index array.

    ``core`` has the room's ``in_room``, ``exit_rank`` and ``exit_time`` arrays (the room and
    the contact room share this reset; each resets its own other state after it).
    """
    ids = np.asarray(ids, dtype=np.int64)
    if not len(ids):
        return ids
    starts = np.asarray(starts, dtype=np.float64).reshape(len(ids), N_ROBOTS, 2)
    core.clear(ids)  # at rest, no control
    core.driver.set_pose(ids, starts, np.full(starts.shape[:2], np.pi / 2))  # facing north
    core.steps[ids] = 0
    core.in_room[ids] = True  # type: ignore[attr-defined]
    core.exit_rank[ids] = -1  # type: ignore[attr-defined]
    core.exit_time[ids] = np.nan  # type: ignore[attr-defined]
    return ids


def spread_starts(
    rng: np.random.Generator,
    n: int,
    lo: float | np.ndarray,
    hi: float | np.ndarray,
    gap: float,
    door_distance: float = 0.0,
) -> np.ndarray:
    """(n, 5, 2) uniform starts in [lo, hi) (per axis when arrays of 2), at least
    ``door_distance`` from the door and ``gap`` from each other.

    Rejection rounds over the whole batch (never a loop over environments): a robot too close
    to the door, or to a lower-numbered robot, is redrawn.
    """
    starts = rng.uniform(lo, hi, size=(n, N_ROBOTS, 2))
    while True:
        bad = np.linalg.norm(starts - DOOR, axis=-1) < door_distance
        distance = np.linalg.norm(starts[:, :, None] - starts[:, None], axis=-1)
        close = (distance < gap) & np.tril(np.ones((N_ROBOTS, N_ROBOTS), bool), -1)
        bad |= close.any(axis=2)
        if not bad.any():
            return starts
        starts[bad] = rng.uniform(lo, hi, size=(int(bad.sum()), 2))


def rank_exits(
    exit_rank: np.ndarray, before: np.ndarray, exit_time: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Ranks (n, 5) with this step's exits (marked ``N_ROBOTS`` where ``before`` had -1)
    ranked after the earlier ones by exit time (exact ties: the lower robot index first), and
    the (n, 5) mask of this step's exits."""
    new_exit = (exit_rank == N_ROBOTS) & (before < 0)
    if new_exit.any():
        count = (before >= 0).sum(axis=1, keepdims=True)
        key = np.where(new_exit, exit_time, np.inf)
        order = np.argsort(np.argsort(key, axis=1, kind="stable"), axis=1, kind="stable")
        exit_rank = np.where(new_exit, count + order, exit_rank)
    return exit_rank, new_exit


def signed_distances(xy: np.ndarray, in_room: np.ndarray, absent: float) -> np.ndarray:
    """(n, 5, 5) per robot: the 4 others' signed distances, nearest first, then the door's.

    Positive when the other robot's y is larger (it is closer to the exit in y); robots that
    left the game (and the observing robot itself, dropped) count as ``-absent``.
    """
    n = xy.shape[0]
    delta = xy[:, None] - xy[:, :, None]  # (n, i, j, 2): j seen from i
    dist = np.hypot(delta[..., 0], delta[..., 1])
    signed = np.where(delta[..., 1] > 0.0, dist, -dist)
    gone = ~in_room[:, None, :] | np.eye(N_ROBOTS, dtype=bool)
    signed = np.where(gone, -absent, signed)
    key = np.where(gone, np.inf, dist)
    order = np.argsort(key, axis=2, kind="stable")[..., : N_ROBOTS - 1]
    others = np.take_along_axis(signed, order, axis=2)
    door = np.linalg.norm(xy - DOOR, axis=-1)[..., None]
    return np.concatenate([others, door], axis=2).reshape(n, N_ROBOTS, 5)


# scripted policies ----------------------------------------------------------------------------
#: policy(env) -> (heading (n, 5), go (n, 5) bool), called once per control step; whole games
#: are played with :func:`altruism_mj.play.play` (``play(RoomBatch, config, starts, policy)``).
Policy = Callable[[RoomBatch], PlanarAction]
LOOKAHEAD = 1.0  # m: inside the last metre before the wall, aim this far past the robot's y


def door_heading(xy: np.ndarray) -> np.ndarray:
    """Heading (...) of the straight "go" path: to the door's centre, then straight out.

    Below y = 9 a robot aims at the door's centre (5, 10), a line that never meets the wall
    before the gap; in the last metre it aims at (5, y + 1), so it turns north and leaves
    through the middle of the gap. The heading is continuous in x and y.
    """
    target_y = np.maximum(DOOR[1], xy[..., 1] + LOOKAHEAD)
    return np.arctan2(target_y - xy[..., 1], DOOR[0] - xy[..., 0])


#: ``steer(xy (n, 5, 2)) -> heading (n, 5)``: the path a going robot follows.
Steer = Callable[[np.ndarray], np.ndarray]


def all_go(env: RoomBatch) -> PlanarAction:
    """Everyone drives straight for the door, never waiting: the selfish script."""
    xy = env.agent_xy()
    return PlanarAction(door_heading(xy), np.ones(xy.shape[:2], dtype=bool))


def random_action(rng: np.random.Generator, env: RoomBatch) -> PlanarAction:
    """Uniform headings and a fair coin for go (tests, bench)."""
    heading = rng.uniform(-np.pi, np.pi, (env.n_envs, N_ROBOTS))
    return PlanarAction(heading, rng.random((env.n_envs, N_ROBOTS)) < 0.5)


def go_along(steer: Steer) -> Policy:
    """Always go, along ``steer``'s path: the selfish policy over another "go" path (a learned
    go LLP, for the counterfactual of a learner that uses it, or for certifying a test set)."""

    def policy(env: RoomBatch) -> PlanarAction:
        xy = env.agent_xy()
        return PlanarAction(steer(xy), np.ones(xy.shape[:2], dtype=bool))

    return policy


def ahead_within(xy: np.ndarray, in_room: np.ndarray, distance: float) -> np.ndarray:
    """(n, 5) whether some robot in the room that is ahead of robot i (larger y; equal y and a
    lower index) is within ``distance`` of it."""
    delta = xy[:, None] - xy[:, :, None]  # j seen from i
    dist = np.hypot(delta[..., 0], delta[..., 1])
    lower = np.tril(np.ones((N_ROBOTS, N_ROBOTS), dtype=bool), -1)  # j < i
    ahead = (delta[..., 1] > 0.0) | ((delta[..., 1] == 0.0) & lower)
    return (ahead & in_room[:, None, :] & (dist < distance)).any(axis=2)


def polite(distance: float = 1.0, every: int = 1, steer: Steer = door_heading) -> Policy:
    """Go only if nobody ahead of me is within ``distance``: the altruistic script.

    It re-decides every ``every`` control steps (1: every step; ``decision_steps``: at the
    HLP's pace) and holds its choice in between; a going robot follows ``steer`` (default the
    straight path, :func:`door_heading`).
    """
    state: dict[str, np.ndarray] = {}

    def policy(env: RoomBatch) -> PlanarAction:
        xy = env.agent_xy()
        fresh = ~ahead_within(xy, env.in_room, distance)
        if "go" not in state or state["go"].shape != fresh.shape:
            state["go"] = fresh
        deciding = (env.steps % every == 0)[:, None]
        state["go"] = np.where(deciding, fresh, state["go"])
        return PlanarAction(steer(xy), state["go"].copy())

    return policy


SCRIPTED: dict[str, Callable[[], Policy]] = {
    "all_go": lambda: all_go,
    "polite": polite,
}
