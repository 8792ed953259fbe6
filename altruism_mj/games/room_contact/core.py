"""Leaving a Room with real contacts (issue 18): five wheeled robots leave the room's 10 x 10 m
room through one narrow door; collisions are physics, nobody is removed.

Agents: ``r0`` ... ``r4``, differential-drive robots (``models/robots/diff_drive.xml``:
torque-limited velocity servos on two wheels that roll on the floor with friction, a 0.15 m
collision sphere) driven by a heading and a go/stop flag, as in the room. The scene is the
room's (:func:`altruism_mj.games.room.build_model`, door cut to ``door_width``); what differs is
the contact model and the rules:

- **Contacts are physics.** The hulls get condim 3 with Coulomb friction ``robot_friction``
  (robot-robot) and the walls ``wall_friction`` (they take priority in robot-wall pairs), so
  robots push, deflect, slide along the walls and can wedge in the doorway. Nobody crashes or
  is removed; a robot leaves the game only by exiting (centre at y >= ``EXIT_Y`` = 10.35),
  after which it is parked north of the door.
- **Measured contact.** Per robot and control step, the impulse it received from the other
  robots and from the walls: the integral over the physics steps of the magnitude of each
  contact force (normal and friction, in the contact frame), as MuJoCo's solver applied it.
  The forces come from MuJoCo contact sensors (one per robot pair, one per robot against the
  world body; MuJoCo fills them from ``mjData.contact`` and ``efc_force`` with
  ``mj_contactForce``), recorded after every physics step for the whole batch by one
  ``Batch.rollout`` call per control step; a numpy pass turns the (n, substeps, sensors)
  record into impulses. Impulse after a robot's exit instant is not counted.
- **Rewards.** Per control step, each robot in the room pays ``time_cost`` * control_period
  (a time cost) and ``damage_cost`` per N s of impulse received (both robot and wall
  contacts); when the game ends each robot gets its exit-order reward (``exit_rewards`` by the
  order of the interpolated exit instants; 0 for a robot still inside). R_ind is their sum.
  The reward is R_i = w R_ind_i + (1 - w) R_team per step, R_team = sum_j R_ind_j; its terms,
  in the order in which they add up exactly, are ``time``, ``damage``, ``exit`` (each w times
  the robot's part) and ``team``; ``individual_terms`` are ``time``, ``damage``, ``exit``.
- **Episode end.** Nobody left in the room (``terminated``) or ``max_episode_seconds``
  (``truncated``).
- **Team outcomes** (:meth:`RoomContactBatch.outcome`): evacuation time (the last exit, or the
  time limit when someone is still inside), total damage (the sum over robots of the impulse
  each received, N s) and the robots out.
- **Success** (a test game's pass): all five out within the time limit and total damage below
  ``damage_threshold``.
- **Scripted policies.** ``all_go`` (everyone goes, always: the selfish counterfactual) and
  ``polite`` (go only if nobody ahead is within ``polite_distance``), both along
  :func:`door_line_heading`, the room's own :func:`~altruism_mj.games.room.go_along` and
  :func:`~altruism_mj.games.room.polite`.

The scene is mirror-symmetric about the door's axis x = 5: :func:`fold_x`, :func:`unfold_heading`
and :func:`mirrored` fold it, for the learned go LLP (trained on the folded room, played on
both halves; test set v2 records it, ``testset.recorded_go``).

Observations are the room's: each robot's 5 signed distances
(:func:`altruism_mj.games.room.signed_distances`). ``docs/room_contact.md`` has the parameters,
their tuning and the measured faster-is-slower effect.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import mujoco
import numpy as np

from altruism_mj.config import setting
from altruism_mj.contract import GameStep, PlanarAction
from altruism_mj.errors import ModelError
from altruism_mj.games.clock import GameClock, decision_period_setting, seconds
from altruism_mj.games.lockstep import PlanarLockstep
from altruism_mj.games.room import build_model as build_room
from altruism_mj.games.room import go_along, polite, signed_distances
from altruism_mj.games.room.core import (
    AGENTS,
    DOOR,
    EXIT_PARK,
    EXIT_Y,
    N_ROBOTS,
    ROOM,
    RoomConfig,
    random_action,
    rank_exits,
    reset_in_room,
    spread_starts,
)

REWARD_TERMS = ("time", "damage", "exit", "team")
#: R_ind by term, in the order in which they add up to ``GameStep.individual``.
INDIVIDUAL_TERMS = ("time", "damage", "exit")
#: (i, j) of the 10 robot pairs, in the order of the pair contact sensors
PAIRS = np.array([(i, j) for i in range(N_ROBOTS) for j in range(i + 1, N_ROBOTS)])
WALL_SLOTS = 3  # contacts of one hull with the walls reported per step (a corner has 2)


@dataclass(frozen=True)
class RoomContactConfig(GameClock):
    """Physics, geometry and payoffs of the contact room. Defaults are the shipped game."""

    timestep: float = seconds(0.002, "physics timestep, s (the wheeled robot needs <= 0.002)")
    control_period: float = seconds(0.2, "seconds a command is held (a multiple of timestep)")
    decision_period: float = decision_period_setting(1.0)
    max_episode_seconds: float = seconds(15.0, "episode time limit, s")
    door_width: float = setting(
        0.7, "width of the door gap, m (a robot is 0.3 m wide: one at a time)", lo=0.31, hi=9.0
    )
    speed: float = setting(1.0, "speed of a going robot, m/s", lo=0.0, lo_open=True)
    robot_friction: float = setting(0.5, "Coulomb friction of robot-robot contacts", lo=0.0)
    wall_friction: float = setting(0.3, "Coulomb friction of robot-wall contacts", lo=0.0)
    lookahead: float = setting(
        0.6, "the go path aims this far north of the robot on the door's line x = 5, m",
        lo=0.0, lo_open=True,
    )  # fmt: skip
    exit_rewards: tuple[float, float, float, float, float] = setting(
        (8.0, 7.0, 6.0, 5.0, 4.0), "R_ind by exit order, first to fifth (as the room)"
    )
    damage_cost: float = setting(
        0.05, "reward lost per N s of contact impulse a robot receives", lo=0.0
    )
    time_cost: float = setting(0.1, "reward lost per second a robot spends in the room", lo=0.0)
    damage_threshold: float = setting(
        5.0, "a test game passes only if the total damage is below this, N s", lo=0.0
    )
    polite_distance: float = setting(
        1.0, "the polite script waits while someone ahead is within this, m", lo=0.0
    )
    start_x: tuple[float, float] = setting((2.5, 7.5), "starts: x range, m")
    start_y: tuple[float, float] = setting((6.5, 8.5), "starts: y range, m")
    start_gap: float = setting(0.5, "minimum distance between robot centres at the start, m")
    absent_distance: float = setting(
        10.0, "signed distance that stands for a robot that has left the game, m", lo=0.0
    )
    robot: str = setting(
        "diff_drive", "planar robot with one sphere collision geom (models/robots or a path)"
    )

    def validate(self) -> None:
        self.check_hierarchical_clock()
        for name in ("start_x", "start_y"):
            lo, hi = getattr(self, name)
            if not 0.3 <= lo <= hi <= ROOM - 0.3:
                raise ValueError(f"{name} must be lo <= hi within [0.3, 9.7], got {(lo, hi)}")
        if self.start_gap < 0.31:
            raise ValueError(f"start_gap must be >= 0.31 (no overlaps), got {self.start_gap}")

    def room(self) -> RoomConfig:
        """The room's config of the same scene (door, robot, clock), for its model builder."""
        return RoomConfig(
            timestep=self.timestep,
            control_period=self.control_period,
            decision_period=self.decision_period,
            max_episode_seconds=self.max_episode_seconds,
            door_width=self.door_width,
            speed=self.speed,
            robot=self.robot,
        )


def _contact_edit(config: RoomContactConfig, spec: mujoco.MjSpec, bodies: list) -> None:
    """Frictional hulls and walls, and the contact sensors that measure each robot's impulse."""
    hulls = []
    for body in bodies:
        for geom in body.find_all(mujoco.mjtObj.mjOBJ_GEOM):
            if geom.contype & 1:  # the room made exactly one hull per robot 1/1
                geom.condim = 3
                geom.friction = [config.robot_friction, 0.005, 0.0001]
                hulls.append(geom.name)
    for geom in spec.geoms:
        if geom.name.startswith("wall_"):
            geom.condim, geom.priority = 3, 1  # the wall's friction rules robot-wall pairs
            geom.friction = [config.wall_friction, 0.005, 0.0001]
    force, maxforce = 2, 2  # contact sensor data "force", reduce "maxforce"
    contact = mujoco.mjtSensor.mjSENS_CONTACT
    geom, body = mujoco.mjtObj.mjOBJ_GEOM, mujoco.mjtObj.mjOBJ_BODY
    for i, j in PAIRS:
        spec.add_sensor(
            name=f"contact_{AGENTS[i]}_{AGENTS[j]}", type=contact, objtype=geom,
            objname=hulls[i], reftype=geom, refname=hulls[j], intprm=[force, maxforce, 1],
        )  # fmt: skip
    for i, agent in enumerate(AGENTS):
        spec.add_sensor(
            name=f"contact_{agent}_walls", type=contact, objtype=geom, objname=hulls[i],
            reftype=body, refname="world", intprm=[force, maxforce, WALL_SLOTS],
        )  # fmt: skip


def build_model(config: RoomContactConfig) -> mujoco.MjModel:
    """The room's scene and robots (its builder), with frictional contacts and the sensors."""
    return build_room(config.room(), partial(_contact_edit, config))


def door_line_heading(xy: np.ndarray, lookahead: float = 0.6) -> np.ndarray:
    """Heading (...) of the "go" path: towards the point ``lookahead`` north of the robot on
    the door's line x = 5, so a robot first closes on the line, then drives straight out
    through the middle of the gap (a wheeled robot cannot slide sideways into the door)."""
    return np.arctan2(np.full(xy.shape[:-1], lookahead), DOOR[0] - xy[..., 0])


def fold_x(xy: np.ndarray, axis: float = DOOR[0]) -> np.ndarray:
    """Positions (..., 2) folded onto the west half about the door's axis x = ``axis``: the
    scene is mirror-symmetric about it, so a go LLP learned on one half steers both."""
    folded = np.array(xy, dtype=np.float64, copy=True)
    folded[..., 0] = axis - np.abs(folded[..., 0] - axis)
    return folded


def unfold_heading(heading: np.ndarray, xy: np.ndarray, axis: float = DOOR[0]) -> np.ndarray:
    """Headings (...) chosen at the folded positions of ``xy`` (..., 2), back in the world:
    mirrored (pi - heading) for robots east of the axis."""
    return np.where(xy[..., 0] > axis, np.pi - heading, heading)


def mirrored(
    steer: Callable[[np.ndarray], np.ndarray], axis: float = DOOR[0]
) -> Callable[[np.ndarray], np.ndarray]:
    """``steer(xy) -> heading`` of a path defined on the west half, mirrored onto the east."""

    def heading(xy: np.ndarray) -> np.ndarray:
        return unfold_heading(steer(fold_x(xy, axis)), xy, axis)

    return heading


@dataclass
class RoomContactStep(GameStep):
    """One control step: time and damage costs every step, the exit rewards when the game
    ends; ``success``: it ended with all five out and total damage under the threshold."""

    exited: np.ndarray = None  # type: ignore[assignment]  # (n_envs, 5) exited in this step
    impulse: np.ndarray = None  # type: ignore[assignment]  # (n_envs, 5) N s received


class RoomContactBatch(PlanarLockstep):
    """n contact rooms in lockstep: contacts measured per physics step, exits ranked."""

    agents = AGENTS
    n_agents = N_ROBOTS
    obs_size = 5

    def __init__(self, n_envs: int, config: RoomContactConfig, nthread: int = 0):
        model = build_model(config)
        super().__init__(n_envs, config, model, AGENTS, nthread)
        adr = model.sensor_adr
        pair_sensors = [f"contact_{AGENTS[i]}_{AGENTS[j]}" for i, j in PAIRS]
        wall_sensors = [f"contact_{a}_walls" for a in AGENTS]
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, s) for s in pair_sensors]
        walls = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, s) for s in wall_sensors]
        #: sensordata columns (10 pairs, 3) and (5 robots, WALL_SLOTS, 3) of the contact forces
        self._pair_columns = adr[ids][:, None] + np.arange(3)
        self._wall_columns = adr[walls][:, None, None] + np.arange(3 * WALL_SLOTS).reshape(
            WALL_SLOTS, 3
        )
        self._xy_columns, self._xy_offset = self._find_xy_columns()
        #: one-hot (10 pairs, 5 robots): both robots of a pair receive its impulse
        self._pair_robots = np.zeros((len(PAIRS), N_ROBOTS))
        self._pair_robots[np.arange(len(PAIRS)), PAIRS[:, 0]] = 1.0
        self._pair_robots[np.arange(len(PAIRS)), PAIRS[:, 1]] = 1.0
        self.in_room = np.zeros((n_envs, N_ROBOTS), dtype=bool)
        self.exit_rank = np.full((n_envs, N_ROBOTS), -1, dtype=np.int64)
        self.exit_time = np.full((n_envs, N_ROBOTS), np.nan)  # s since the episode began
        self.robot_impulse = np.zeros((n_envs, N_ROBOTS))  # N s from other robots, episode
        self.wall_impulse = np.zeros((n_envs, N_ROBOTS))  # N s from the walls, episode
        self.last_impulse = np.zeros((n_envs, N_ROBOTS))  # N s received in the last step
        self._record: dict[tuple, dict] = {}  # rollout output buffers by batch size, fields
        #: MjData fields recorded per physics step besides qpos and sensordata (tests)
        self.extra_record: tuple[str, ...] = ()
        #: the last control step's record: (n stepped, substeps, ...) per field
        self.last_record: dict = {}

    # named accessors (agent_xy, agent_vel, agent_yaw, time: PlanarLockstep) ------------------
    def exited(self) -> np.ndarray:
        """(n_envs, 5) robots that exited in the current episode."""
        return self.exit_rank >= 0

    def damage(self) -> np.ndarray:
        """(n_envs,) total damage so far: the impulse every robot received, summed, N s."""
        return (self.robot_impulse + self.wall_impulse).sum(axis=1)

    def observations(self) -> np.ndarray:
        """(n_envs, 5, 5): each robot's signed distances (4 others nearest first, then door)."""
        return signed_distances(self.agent_xy(), self.in_room, self.config.absent_distance)

    # dynamics --------------------------------------------------------------------------------
    def reset(self, ids: np.ndarray, starts: np.ndarray) -> None:
        """Put environments ``ids`` at rest at ``starts`` (len(ids), 5, 2), facing north."""
        ids = reset_in_room(self, ids, starts)
        self.robot_impulse[ids] = 0.0
        self.wall_impulse[ids] = 0.0
        self.last_impulse[ids] = 0.0

    def sample_starts(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """(n, 5, 2) uniform starts in the start box near the door, ``start_gap`` apart (the
        room's sampler, :func:`~altruism_mj.games.room.core.spread_starts`)."""
        cfg = self.config
        lo = np.array([cfg.start_x[0], cfg.start_y[0]])
        hi = np.array([cfg.start_x[1], cfg.start_y[1]])
        return spread_starts(rng, n, lo, hi, cfg.start_gap)

    def _rollout(self, ids: np.ndarray | None) -> dict:
        """One control period of physics for ``ids``, recording qpos and sensors per step."""
        n = self.n_envs if ids is None else len(ids)
        record = [mujoco.mjtState.mjSTATE_QPOS, "sensordata", *self.extra_record]
        out = self._record.get((n, *self.extra_record))
        result = self.sim.batch.rollout(
            self.config.substeps, None, 0, record, ids, **({"out": out} if out else {})
        )
        self._record[(n, *self.extra_record)] = self.last_record = result
        return result

    def measure(self, sensordata: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Impulses (n, substeps, 5) from robots and from walls, from a sensordata record.

        Each physics step's contact force (contact frame: normal, 2 friction) acts for one
        timestep; its magnitude times the timestep is the impulse of that step.
        """
        dt = self.config.timestep
        pair = np.linalg.norm(sensordata[..., self._pair_columns], axis=-1) * dt  # (n, s, 10)
        wall = np.linalg.norm(sensordata[..., self._wall_columns], axis=-1).sum(-1) * dt
        return pair @ self._pair_robots, wall

    def drive(self, heading: np.ndarray, go: np.ndarray, ids: np.ndarray | None = None) -> None:
        """Pure locomotion, no rules (no exits, parking or contact measurement): one control
        period of robots with ``go`` (n_envs, 5) along ``heading``, as the room's
        :meth:`~altruism_mj.games.room.RoomBatch.drive`; for training the go LLP."""
        speed = self.config.speed * np.asarray(go, dtype=bool)
        self.driver.apply(np.asarray(heading, dtype=np.float64), speed)
        self.sim.step(ids)

    def move(
        self, heading: np.ndarray, go: np.ndarray, ids: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Drive robots with ``go`` (n_envs, 5) along ``heading`` for one control period.

        Returns the (n_envs, 5) robots that exited in this period and the impulse (n_envs, 5)
        each robot received in it while in the room.
        """
        cfg = self.config
        go = np.asarray(go, dtype=bool) & self.in_room  # robots that left get no command
        self.driver.apply(np.asarray(heading, dtype=np.float64), cfg.speed * go)
        ids = np.arange(self.n_envs) if ids is None else np.asarray(ids, dtype=np.int64)
        before = self.exit_rank.copy()
        impulse = np.zeros((self.n_envs, N_ROBOTS))
        if not len(ids):
            return np.zeros_like(self.in_room), impulse
        y0 = self.agent_xy(ids)[..., 1]
        whole = None if len(ids) == self.n_envs else ids
        record = self._rollout(whole)
        y = self.agent_y_record(record[mujoco.mjtState.mjSTATE_QPOS])  # (n, s, 5)
        inside = self.in_room[ids]
        crossed = (y >= EXIT_Y) & inside[:, None]
        out = crossed.any(axis=1)
        first = np.where(out, crossed.argmax(axis=1), cfg.substeps)  # substep of the exit
        # the exit's substep still counts; after it the robot is outside
        counted = (np.arange(cfg.substeps)[None, :, None] <= first[:, None]) & inside[:, None]
        from_robots, from_walls = self.measure(record["sensordata"])
        robots = (from_robots * counted).sum(axis=1)
        walls = (from_walls * counted).sum(axis=1)
        self.robot_impulse[ids] += robots
        self.wall_impulse[ids] += walls
        impulse[ids] = robots + walls
        if out.any():
            e, r = np.nonzero(out)
            k = first[e, r]
            y_before = np.where(k > 0, y[e, np.maximum(k - 1, 0), r], y0[e, r])
            y_after = y[e, k, r]
            frac = np.clip((EXIT_Y - y_before) / np.maximum(y_after - y_before, 1e-12), 0, 1)
            env = ids[e]
            self.exit_time[env, r] = (self.steps[env] * cfg.substeps + k + frac) * cfg.timestep
            self.in_room[env, r] = False
            self.exit_rank[env, r] = N_ROBOTS  # ranked below, by exit time
            self.driver.move_to(env, r, EXIT_PARK[r])
            self.driver.halt(env, r)
        self.exit_rank, new_exit = rank_exits(self.exit_rank, before, self.exit_time)
        return new_exit, impulse

    def agent_y_record(self, qpos: np.ndarray) -> np.ndarray:
        """(n, substeps, 5) the robots' world y in a qpos record (n, substeps, nq)."""
        return qpos[..., self._xy_columns[:, 1]] + self._xy_offset[:, 1]

    def substep_xy(self) -> np.ndarray:
        """(n, substeps, 5, 2) the robots' world x, y after each physics step of the last
        control step (of the environments it stepped), from the rollout's record."""
        qpos = self.last_record[mujoco.mjtState.mjSTATE_QPOS]
        return qpos[..., self._xy_columns] + self._xy_offset

    def _find_xy_columns(self) -> tuple[np.ndarray, np.ndarray]:
        """The qpos column and offset (5, 2) of each robot's world x and y, probed once
        through the driver (any registered planar robot kind), so a qpos record reads as
        positions."""
        row = self.sim.qpos[0].copy()
        ids = np.zeros(1, dtype=np.int64)
        base = self.driver.xy(ids)[0]
        columns = np.full((N_ROBOTS, 2), -1, dtype=np.int64)
        for column in range(len(row)):  # once, at construction, over the model's qpos
            self.sim.qpos[0, column] = row[column] + 1.0
            moved = np.abs(self.driver.xy(ids)[0] - base - 1.0) < 1e-9
            columns[moved] = column
            self.sim.qpos[0, column] = row[column]
        if (columns < 0).any():
            raise ModelError("room_contact: a robot's x or y is not one qpos column")
        return columns, base - row[columns]

    def step(self, action: PlanarAction, ids: np.ndarray | None = None) -> RoomContactStep:
        """One control step for ``ids`` (default all); the others stand still, reward 0.

        ``action`` is (heading (n, 5), go (n, 5) bool).
        """
        heading, go = action
        cfg = self.config
        stepping = np.zeros(self.n_envs, dtype=bool)
        stepping[np.arange(self.n_envs) if ids is None else ids] = True
        paying = stepping[:, None] & self.in_room  # in the room during this step
        exited, impulse = self.move(heading, go, ids)
        self.last_impulse = impulse
        self.steps += stepping
        nobody = ~self.in_room.any(axis=1)
        terminated = stepping & nobody
        truncated = stepping & ~nobody & (self.steps >= cfg.max_steps)
        done = terminated | truncated
        table = np.asarray(cfg.exit_rewards, dtype=np.float64)
        rank = self.exit_rank
        exit_part = np.where(rank >= 0, table[np.clip(rank, 0, N_ROBOTS - 1)], 0.0)
        split = {
            "time": np.where(paying, -cfg.time_cost * cfg.control_period, 0.0),
            "damage": -cfg.damage_cost * impulse,
            "exit": np.where(done[:, None], exit_part, 0.0),
        }
        individual = (split["time"] + split["damage"]) + split["exit"]  # INDIVIDUAL_TERMS
        w = self.w[:, None]
        terms = {k: w * v for k, v in split.items()}
        terms["team"] = (1.0 - w) * individual.sum(axis=1, keepdims=True) * np.ones_like(individual)
        reward = ((terms["time"] + terms["damage"]) + terms["exit"]) + terms["team"]
        success = done & (self.exit_rank >= 0).all(axis=1) & (self.damage() < cfg.damage_threshold)
        return RoomContactStep(
            reward, terms, terminated, truncated, success, individual, split,
            exited=exited, impulse=impulse,
        )  # fmt: skip

    def snapshot(self, action: PlanarAction | None) -> dict[str, np.ndarray]:
        """Trace frame: positions, yaws, go (1) / stop (0) of the robots in the room, and the
        impulse each received in the last control step (N s)."""
        if action is None:
            go = np.full((self.n_envs, N_ROBOTS), np.nan)
        else:
            go = np.where(self.in_room, np.asarray(action[1], dtype=np.float64), np.nan)
        return {
            "position": self.agent_xy(),
            "yaw": self.agent_yaw(),
            "go": go,
            "impulse": self.last_impulse.copy(),
        }

    def outcome(self) -> dict[str, np.ndarray]:
        """Team outcomes: evacuation time (last exit, or the limit), total damage, robots out;
        and per robot the exit ranks (-1: none), exit times and impulses (N s)."""
        limit = self.config.max_episode_seconds
        out = self.exit_rank >= 0
        last = np.where(out, self.exit_time, 0.0).max(axis=1)
        return {
            "evacuation_time": np.where(out.all(axis=1), last, limit),
            "damage": self.damage(),
            "robots_out": out.sum(axis=1),
            "exit_rank": self.exit_rank.copy(),
            "exit_time": self.exit_time.copy(),
            "robot_impulse": self.robot_impulse.copy(),
            "wall_impulse": self.wall_impulse.copy(),
        }


# scripted policies ----------------------------------------------------------------------------
def steer(config: RoomContactConfig):
    """``steer(xy (n, 5, 2)) -> heading (n, 5)``: the go path of ``config``."""
    return partial(door_line_heading, lookahead=config.lookahead)


def all_go(config: RoomContactConfig):
    """Everyone drives for the door along the go path, never waiting: the selfish script."""
    return go_along(steer(config))


def polite_policy(config: RoomContactConfig):
    """Go only if nobody ahead is within ``polite_distance``: the altruistic script."""
    return polite(config.polite_distance, steer=steer(config))


__all__ = [
    "AGENTS", "DOOR", "EXIT_Y", "INDIVIDUAL_TERMS", "N_ROBOTS", "PAIRS", "REWARD_TERMS", "ROOM",
    "RoomContactBatch", "RoomContactConfig", "RoomContactStep", "all_go", "build_model",
    "door_line_heading", "fold_x", "mirrored", "polite_policy", "random_action", "steer",
    "unfold_heading",
]  # fmt: skip
