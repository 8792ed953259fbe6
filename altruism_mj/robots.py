"""Robots: an MJCF file plus what a game needs from it.

A robot file holds one root body named ``base`` with the joints and actuators its driver maps
commands onto. Games attach one copy per agent; a file that lacks a required element is refused
with a message naming it.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any, ClassVar, Protocol

import mujoco
import numpy as np

from altruism_mj.errors import ConfigError, ModelError
from altruism_mj.models import model_path
from altruism_mj.plugins import load_entry_points


@dataclass(frozen=True)
class RobotInterface:
    """The elements a game's driver needs in a robot file (names inside the robot)."""

    joints: tuple[str, ...]
    actuators: tuple[str, ...]
    root_body: str = "base"
    ground_contact: bool = False  # wheels must touch the floor: scenes enable it (bit 2)


#: The hallway's 1-D force interface: slide joint along x and a force motor on it.
SLIDER_INTERFACE = RobotInterface(joints=("slide_x",), actuators=("force_x",))


def load_robot_spec(robot: str | Path, interface: RobotInterface) -> mujoco.MjSpec:
    """Parse a robot file and check that it offers ``interface``; a fresh spec per call."""
    path = model_path("robots", str(robot))
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with the parser's message
        message = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ModelError(f"robot '{path.name}' is malformed MJCF: {message}") from None
    if spec.body(interface.root_body) is None:
        raise ModelError(f"robot '{path.name}' has no body named '{interface.root_body}'")
    for joint in interface.joints:
        if spec.joint(joint) is None:
            raise ModelError(f"robot '{path.name}' has no joint named '{joint}'")
    actuator_names = {a.name for a in spec.actuators}
    for actuator in interface.actuators:
        if actuator not in actuator_names:
            raise ModelError(f"robot '{path.name}' has no actuator named '{actuator}'")
    return spec


#: The planar interface: world-frame slides x and y, then the yaw hinge; velocity servos on the
#: slides and a position servo on the yaw (``models/robots/point_mass.xml``).
PLANAR_INTERFACE = RobotInterface(
    joints=("slide_x", "slide_y", "yaw"), actuators=("vel_x", "vel_y", "turn")
)


class Driver(Protocol):
    """What a planar robot's driver offers the games (its pose API), as a type.

    Arrays are (n_envs, n_agents, ...); ``ids`` selects environments. ``max_timestep`` is the
    coarsest physics step the robot is stable at (None: any); ``upright`` says the body never
    tilts, so its collision hull stays above its xy.
    """

    max_timestep: ClassVar[float | None]
    upright: ClassVar[bool]

    def __init__(
        self, sim: Any, agents: Sequence[str], interface: RobotInterface = ...
    ) -> None: ...
    def xy(self, ids: np.ndarray | None = None) -> np.ndarray: ...
    def yaw(self) -> np.ndarray: ...
    def point(self, offset: np.ndarray, ids: np.ndarray | None = None) -> np.ndarray: ...
    def velocity(self, ids: np.ndarray | None = None) -> np.ndarray: ...
    def place(self, ids: np.ndarray, xy: np.ndarray) -> None: ...
    def write_pose(self, qpos: np.ndarray, xy: np.ndarray, yaw: np.ndarray) -> None: ...
    def set_pose(self, ids: np.ndarray, xy: np.ndarray, yaw: np.ndarray) -> None: ...
    def stop(self, env: np.ndarray, agent: np.ndarray) -> None: ...
    def halt(self, env: np.ndarray, agent: np.ndarray) -> None: ...
    def move_to(self, env: np.ndarray, agent: np.ndarray, xy: np.ndarray) -> None: ...
    def apply(self, heading: np.ndarray, speed: np.ndarray) -> None: ...


class PlanarDriver:
    """Maps (heading, speed) arrays (n_envs, n_agents) onto planar robots' actuators.

    The slides get the velocity command speed * (cos, sin)(heading). The yaw servo gets the
    heading unwrapped to within pi of the current yaw, so the body turns the short way round
    instead of spinning when the heading crosses +-pi. A stopped agent keeps its yaw target.
    """

    max_timestep: ClassVar[float | None] = None  # servo-driven slides: stable at any timestep
    upright: ClassVar[bool] = True  # slides and a yaw hinge: the body never tilts

    def __init__(self, sim, agents: Sequence[str], interface: RobotInterface = PLANAR_INTERFACE):
        slide_x, slide_y, yaw = interface.joints
        vel_x, vel_y, turn = interface.actuators
        self.sim = sim
        self._vx = sim.actuator_ids([f"{a}/{vel_x}" for a in agents])
        self._vy = sim.actuator_ids([f"{a}/{vel_y}" for a in agents])
        self._turn = sim.actuator_ids([f"{a}/{turn}" for a in agents])
        self._yaw = sim.joint_qpos_address([f"{a}/{yaw}" for a in agents])
        self._x = sim.joint_qpos_address([f"{a}/{slide_x}" for a in agents])
        self._y = sim.joint_qpos_address([f"{a}/{slide_y}" for a in agents])
        self._vxd = sim.joint_dof_address([f"{a}/{slide_x}" for a in agents])
        self._vyd = sim.joint_dof_address([f"{a}/{slide_y}" for a in agents])
        # (agents, 2) state columns of each robot's x and y slides, for xy() in one gather (a
        # batch's state rows; the bench's caller-owned rows have none and use qpos)
        self._xy_columns = self._velocity_columns = None
        # the state columns command() reads and writes: each robot's yaw, and its x, y and yaw
        # servo commands (agents, 3)
        self._yaw_columns = self._ctrl_columns = None
        self._scratch: dict[tuple[int, ...], tuple[np.ndarray, ...]] = {}  # command()'s
        self._no_rows = np.zeros(0, dtype=np.int64)  # positions() of every row
        if hasattr(sim, "state_columns"):
            self._xy_columns = np.stack(
                [sim.state_columns("qpos", self._x), sim.state_columns("qpos", self._y)], axis=-1
            )
            self._velocity_columns = np.stack(
                [sim.state_columns("qvel", self._vxd), sim.state_columns("qvel", self._vyd)], -1
            )
            self._yaw_columns = sim.state_columns("qpos", self._yaw)
            self._ctrl_columns = np.stack(
                [sim.state_columns("ctrl", ids) for ids in (self._vx, self._vy, self._turn)], -1
            )
        data = mujoco.MjData(sim.model)  # once: where qpos = 0 puts each robot
        mujoco.mj_kinematics(sim.model, data)
        bases = [
            mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, f"{a}/{interface.root_body}")
            for a in agents
        ]
        self.origin = data.xpos[bases, :2].copy()  # (agents, 2)
        self.height = data.xpos[bases, 2].copy()  # (agents,) the slides keep it

    @property
    def xy_columns(self) -> np.ndarray | None:
        """(n_agents, 2) the state columns of each robot's x and y slides (the position is
        these plus :attr:`origin`), for a kernel that reads poses itself; None with the
        caller-owned rows of the bench."""
        return self._xy_columns

    @property
    def velocity_columns(self) -> np.ndarray | None:
        """(n_agents, 2) the state columns of each robot's x and y slide velocities, for a
        kernel that reads them itself; None as :attr:`xy_columns`."""
        return self._velocity_columns

    @property
    def command_columns(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The state columns :meth:`command` reads and writes: each robot's yaw (n_agents,)
        and its x, y and yaw servo commands (n_agents, 3), for a kernel that writes the
        commands itself (:mod:`altruism_mj.planar_commands`); None as :attr:`xy_columns`."""
        if self._yaw_columns is None or self._ctrl_columns is None:
            return None
        return self._yaw_columns, self._ctrl_columns

    def xy(self, ids: np.ndarray | None = None) -> np.ndarray:
        """(n_envs, n_agents, 2) world position, m (rows ``ids`` only when given)."""
        columns = self._xy_columns
        if columns is None:
            qpos = self.sim.qpos if ids is None else self.sim.qpos[ids]
            return np.stack([qpos[:, self._x], qpos[:, self._y]], axis=-1) + self.origin
        # one gather of the slides' columns (a copy), then the origin added in place: the
        # same numbers as stacking the two qpos columns and adding it
        state = self.sim.state
        xy = state.take(columns, axis=1) if ids is None else state[ids[:, None, None], columns]
        return np.add(xy, self.origin, out=xy)

    def yaw(self) -> np.ndarray:
        """(n_envs, n_agents) body yaw, rad (unwrapped)."""
        return self.sim.qpos[:, self._yaw]

    def point(self, offset: np.ndarray, ids: np.ndarray | None = None) -> np.ndarray:
        """(n_envs, n_agents, 3) world position of the point ``offset`` (3,) of the root body.

        The body only slides and yaws, so a point on the yaw axis (offset x = y = 0, as the
        point mass's hull) is exactly the body's xy at its fixed height.
        """
        xy = self.xy(ids)
        if offset[0] or offset[1]:
            yaw = self.sim.qpos[:, self._yaw] if ids is None else self.sim.qpos[ids][:, self._yaw]
            c, s = np.cos(yaw), np.sin(yaw)
            shift = np.stack([c * offset[0] - s * offset[1], s * offset[0] + c * offset[1]], -1)
            xy = xy + shift
        z = np.broadcast_to(self.height + offset[2], xy.shape[:-1])
        return np.concatenate([xy, z[..., None]], axis=-1)

    def velocity(self, ids: np.ndarray | None = None) -> np.ndarray:
        """(n_envs, n_agents, 2) world-frame velocity, m/s (rows ``ids`` only when given)."""
        columns = self._velocity_columns
        if columns is None:
            qvel = self.sim.qvel if ids is None else self.sim.qvel[ids]
            return np.stack([qvel[:, self._vxd], qvel[:, self._vyd]], axis=-1)
        state = self.sim.state
        return state.take(columns, axis=1) if ids is None else state[ids[:, None, None], columns]

    def place(self, ids: np.ndarray, xy: np.ndarray) -> None:
        """Put the robots of environments ``ids`` at ``xy`` (len(ids), n_agents, 2)."""
        qpos, rows = self.sim.qpos, np.asarray(ids)[:, None]  # np.ix_'s cells, without its calls
        qpos[rows, self._x] = xy[..., 0] - self.origin[:, 0]
        qpos[rows, self._y] = xy[..., 1] - self.origin[:, 1]

    def write_pose(self, qpos: np.ndarray, xy: np.ndarray, yaw: np.ndarray) -> None:
        """Write poses (T, n_agents, 2) and yaws (T, n_agents) into qpos rows, for replays."""
        qpos[:, self._x] = xy[..., 0] - self.origin[:, 0]
        qpos[:, self._y] = xy[..., 1] - self.origin[:, 1]
        qpos[:, self._yaw] = yaw

    def set_pose(self, ids: np.ndarray, xy: np.ndarray, yaw: np.ndarray) -> None:
        """Pose the robots of environments ``ids`` ((len(ids), n_agents, 2) and (.., n_agents))
        and aim the yaw servo at ``yaw``, so a robot at rest keeps facing that way."""
        self.place(ids, xy)
        rows = np.asarray(ids)[:, None]
        self.sim.qpos[rows, self._yaw] = yaw
        self.sim.ctrl[rows, self._turn] = yaw

    def stop(self, env: np.ndarray, agent: np.ndarray) -> None:
        """Zero the drive commands of robots (env[k], agent[k]); the yaw servo keeps its
        target."""
        self.sim.ctrl[env, self._vx[agent]] = 0.0
        self.sim.ctrl[env, self._vy[agent]] = 0.0

    def halt(self, env: np.ndarray, agent: np.ndarray) -> None:
        """Stop robots (env[k], agent[k]) dead: zero commands and velocity."""
        self.sim.qvel[env, self._vxd[agent]] = 0.0
        self.sim.qvel[env, self._vyd[agent]] = 0.0
        self.stop(env, agent)

    def move_to(self, env: np.ndarray, agent: np.ndarray, xy: np.ndarray) -> None:
        """Teleport robots (env[k], agent[k]) to ``xy`` (k, 2), keeping their yaw."""
        qpos = self.sim.qpos
        qpos[env, self._x[agent]] = xy[:, 0] - self.origin[agent, 0]
        qpos[env, self._y[agent]] = xy[:, 1] - self.origin[agent, 1]

    def apply(self, heading: np.ndarray, speed: np.ndarray) -> None:
        """Write the commands of every environment (rows of ``heading`` and ``speed``)."""
        ctrl = self.sim.ctrl
        ctrl[:, self._vx] = speed * np.cos(heading)
        ctrl[:, self._vy] = speed * np.sin(heading)
        yaw = self.sim.qpos[:, self._yaw]
        target = yaw + np.angle(np.exp(1j * (heading - yaw)))
        ctrl[:, self._turn] = np.where(speed > 0, target, ctrl[:, self._turn])

    def command(self, heading: np.ndarray, moving: np.ndarray, speed: float) -> np.ndarray:
        """:meth:`apply` of ``speed * moving`` in two kernels around numpy's trigonometry
        (:mod:`altruism_mj.planar_commands`), the same numbers; returns ``speed * moving``.

        ``heading`` (n_envs, n_agents) float64 and ``moving`` bool, C-ordered."""
        if self._ctrl_columns is None:  # caller-owned rows (the bench): the numpy commands
            speeds = speed * moving
            self.apply(heading, speeds)
            return speeds
        commands, state = _planar_commands(), self.sim.state
        buffers = self._scratch.get(heading.shape) or self._command_buffers(heading.shape)
        rotation, turn_angle, cos_heading, sin_heading = buffers
        speeds = np.empty(heading.shape)  # returned: the caller may keep it
        commands.command_inputs(state, self._yaw_columns, heading, moving, speed, rotation, speeds)
        commands.trigonometry(heading, rotation, turn_angle, cos_heading, sin_heading)
        commands.write_commands(
            state, self._ctrl_columns, self._yaw_columns, speeds, cos_heading, sin_heading,
            turn_angle,
        )  # fmt: skip
        return speeds

    def _command_buffers(self, shape: tuple[int, ...]) -> tuple[np.ndarray, ...]:
        """:meth:`command`'s scratch arrays for ``shape``, made once: the complex rotation,
        the wrapped turn, the heading's cosine and sine."""
        buffers = self._scratch.get(shape)
        if buffers is None:
            buffers = (np.empty(shape, np.complex128), *(np.empty(shape) for _ in range(3)))
            self._scratch[shape] = buffers
        return buffers

    @property
    def compiled_rows(self) -> bool:
        """Whether the compiled accessors (:meth:`positions`, :meth:`park`,
        :meth:`stop_outside`) can work on the state rows (not on the bench's caller-owned
        rows)."""
        return self._ctrl_columns is not None

    def positions(self, ids: np.ndarray | None = None) -> np.ndarray:
        """:meth:`xy` in one compiled call, the same numbers (where :attr:`compiled_rows`)."""
        assert self._xy_columns is not None
        every = ids is None
        rows = self._no_rows if ids is None else ids
        out = np.empty((self.sim.n_envs if ids is None else len(ids), *self._xy_columns.shape))
        _planar_commands().positions(
            self.sim.state, self._xy_columns, self.origin, rows, every, out
        )
        return out

    def park(self, env: np.ndarray, agent: np.ndarray, spots: np.ndarray) -> None:
        """``move_to(env, agent, spots[agent])`` and ``halt(env, agent)`` in one compiled call
        (``spots`` (n_agents, 2)), the same writes (where :attr:`compiled_rows`)."""
        assert self._velocity_columns is not None and self._ctrl_columns is not None
        _planar_commands().park(
            self.sim.state,
            self._xy_columns,
            self._velocity_columns,
            self._ctrl_columns,
            self.origin,
            env,
            agent,
            spots,
        )

    def stop_outside(self, keep: np.ndarray) -> None:
        """:meth:`stop` of every robot not in ``keep`` (n_envs, n_agents), one compiled call
        (where :attr:`compiled_rows`)."""
        assert self._ctrl_columns is not None
        _planar_commands().stop_outside(self.sim.state, self._ctrl_columns, keep)


@functools.cache
def _planar_commands() -> ModuleType:
    """:mod:`altruism_mj.planar_commands`, imported on first use (numba's import is 0.3 s)."""
    from altruism_mj import planar_commands

    return planar_commands


def drive(driver: Any, heading: np.ndarray, moving: np.ndarray, speed: float) -> np.ndarray:
    """``driver.apply(heading, speed * moving)``, compiled where the driver offers it
    (``command``, as :class:`PlanarDriver` does); returns ``speed * moving``. The compiled
    cores' steps call this; their numpy reference calls ``apply``."""
    command = getattr(driver, "command", None)
    if command is not None and moving.dtype == np.bool_:
        return command(np.ascontiguousarray(heading, dtype=np.float64), moving, speed)
    speeds = speed * moving
    driver.apply(np.asarray(heading, dtype=np.float64), speeds)
    return speeds


#: The differential-drive robot: a free chassis and two velocity-driven wheel hinges.
DIFF_DRIVE_INTERFACE = RobotInterface(
    joints=("root", "wheel_left_joint", "wheel_right_joint"),
    actuators=("wheel_left_motor", "wheel_right_motor"),
    ground_contact=True,
)


class DiffDriveDriver:
    """Maps (heading, speed) arrays (n_envs, n_agents) onto differential-drive wheel speeds.

    A proportional heading loop: with heading error e (wrapped to [-pi, pi]), the forward
    speed is ``speed * max(cos e, 0)`` (turn on the spot when facing away) and the turn rate
    ``clip(turn_gain * e, -max_turn, max_turn)``. The command is held for a control period,
    so the gain is at most 0.8 / ``control_period``: a larger one would overshoot the heading
    within the period and oscillate. Each wheel gets
    ``(v -+ omega * track / 2) / wheel_radius``. Wheel geometry is read from the model, so a
    user's own diff-drive file with other sizes works unchanged. A robot with speed 0 stops.
    """

    max_timestep: ClassVar[float | None] = 0.002  # wheel-floor contact needs a fine step
    upright: ClassVar[bool] = False  # the chassis pitches and rolls on its wheels

    def __init__(
        self,
        sim,
        agents: Sequence[str],
        interface: RobotInterface = DIFF_DRIVE_INTERFACE,
        turn_gain: float = 4.0,
        max_turn: float = 4.0,
    ):
        model = sim.model
        root, left, right = interface.joints
        self.sim = sim
        period = sim.substeps * model.opt.timestep
        self.turn_gain, self.max_turn = min(turn_gain, 0.8 / period), max_turn
        self._root = sim.joint_qpos_address([f"{a}/{root}" for a in agents])
        self._root_joints = np.array(
            [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{a}/{root}") for a in agents]
        )
        self._dof = model.jnt_dofadr[self._root_joints]  # the free joint's 6 dofs start here
        wheels = [f"{a}/{j}" for a in agents for j in (left, right)]
        self._wheel_dof = sim.joint_dof_address(wheels).reshape(len(agents), 2)
        self._left = sim.actuator_ids([f"{a}/{interface.actuators[0]}" for a in agents])
        self._right = sim.actuator_ids([f"{a}/{interface.actuators[1]}" for a in agents])
        left_joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{agents[0]}/{left}")
        right_joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{agents[0]}/{right}")
        left_body, right_body = model.jnt_bodyid[left_joint], model.jnt_bodyid[right_joint]
        self.track = float(np.linalg.norm(model.body_pos[left_body] - model.body_pos[right_body]))
        wheel_geom = int(np.flatnonzero(model.geom_bodyid == left_body)[0])
        self.wheel_radius = float(model.geom_size[wheel_geom, 0])

    def yaw(self) -> np.ndarray:
        """(n_envs, n_agents) chassis heading from the free joint's quaternion, rad."""
        q = self.sim.qpos[:, self._root[:, None] + np.arange(3, 7)]  # w, x, y, z
        w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
        return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))

    def xy(self, ids: np.ndarray | None = None) -> np.ndarray:
        """(n_envs, n_agents, 2) chassis position in the world, m (rows ``ids`` when given)."""
        qpos = self.sim.qpos if ids is None else self.sim.qpos[ids]
        return qpos[:, self._root[:, None] + np.arange(2)]

    def point(self, offset: np.ndarray, ids: np.ndarray | None = None) -> np.ndarray:
        """(n_envs, n_agents, 3) world position of the point ``offset`` (3,) of the chassis.

        The chassis pitches and rolls on its wheels, so a point above the axle (the hull's
        centre) moves against the free joint's position; contacts see the moved point.
        """
        qpos = self.sim.qpos if ids is None else self.sim.qpos[ids]
        position = qpos[:, self._root[:, None] + np.arange(3)]
        q = qpos[:, self._root[:, None] + np.arange(3, 7)]
        w, u = q[..., :1], q[..., 1:]
        v = np.broadcast_to(np.asarray(offset, dtype=np.float64), u.shape)
        t = 2.0 * np.cross(u, v)  # v' = v + w t + u x t rotates v by the unit quaternion q
        return position + v + w * t + np.cross(u, t)

    def apply(self, heading: np.ndarray, speed: np.ndarray) -> None:
        error = np.angle(np.exp(1j * (heading - self.yaw())))
        forward = speed * np.maximum(np.cos(error), 0.0)
        turn = np.where(
            speed > 0, np.clip(self.turn_gain * error, -self.max_turn, self.max_turn), 0.0
        )
        half = turn * self.track / 2.0
        ctrl = self.sim.ctrl
        ctrl[:, self._left] = (forward - half) / self.wheel_radius
        ctrl[:, self._right] = (forward + half) / self.wheel_radius

    def velocity(self, ids: np.ndarray | None = None) -> np.ndarray:
        """(n_envs, n_agents, 2) world-frame chassis velocity, m/s (rows ``ids`` when given)."""
        qvel = self.sim.qvel if ids is None else self.sim.qvel[ids]
        return qvel[:, self._dof[:, None] + np.arange(2)]

    def place(self, ids: np.ndarray, xy: np.ndarray) -> None:
        """Put the robots of environments ``ids`` at ``xy`` (len(ids), n_agents, 2), at rest."""
        qpos = self.sim.qpos
        for axis in range(2):
            qpos[np.ix_(ids, self._root + axis)] = xy[..., axis]

    def write_pose(self, qpos: np.ndarray, xy: np.ndarray, yaw: np.ndarray) -> None:
        """Write poses (T, n_agents, 2) and yaws (T, n_agents) into qpos rows, for replays."""
        for axis in range(2):
            qpos[:, self._root + axis] = xy[..., axis]
        half = yaw / 2.0
        qpos[:, self._root + 3] = np.cos(half)
        qpos[:, self._root + 4] = 0.0
        qpos[:, self._root + 5] = 0.0
        qpos[:, self._root + 6] = np.sin(half)

    def set_pose(self, ids: np.ndarray, xy: np.ndarray, yaw: np.ndarray) -> None:
        """Pose the robots of environments ``ids`` ((len(ids), n_agents, 2) and (.., n_agents))
        upright at their spawn height (wheels on the floor)."""
        rows = self.sim.qpos[ids]
        self.write_pose(rows, xy, yaw)
        self.sim.qpos[ids] = rows

    def stop(self, env: np.ndarray, agent: np.ndarray) -> None:
        """Zero the wheel commands of robots (env[k], agent[k])."""
        self.sim.ctrl[env, self._left[agent]] = 0.0
        self.sim.ctrl[env, self._right[agent]] = 0.0

    def halt(self, env: np.ndarray, agent: np.ndarray) -> None:
        """Stop robots (env[k], agent[k]) dead: zero commands, chassis and wheel velocities."""
        qvel = self.sim.qvel
        for axis in range(6):  # over the free joint's dofs, not over robots
            qvel[env, self._dof[agent] + axis] = 0.0
        qvel[env, self._wheel_dof[agent, 0]] = 0.0
        qvel[env, self._wheel_dof[agent, 1]] = 0.0
        self.stop(env, agent)

    def move_to(self, env: np.ndarray, agent: np.ndarray, xy: np.ndarray) -> None:
        """Teleport robots (env[k], agent[k]) to ``xy`` (k, 2), keeping height and heading."""
        qpos = self.sim.qpos
        qpos[env, self._root[agent]] = xy[:, 0]
        qpos[env, self._root[agent] + 1] = xy[:, 1]


#: The kinds of planar robot the stag hunt and the room can drive, tried in order: each is an
#: interface (the elements a file must have) and the driver class that moves such a robot.
PLANAR_ROBOTS: list[tuple[RobotInterface, type[Driver]]] = [
    (PLANAR_INTERFACE, PlanarDriver),
    (DIFF_DRIVE_INTERFACE, DiffDriveDriver),
]


def register_planar_robot(interface: RobotInterface, driver: type[Driver]) -> None:
    """Teach the planar games a new kind of robot, from a user's package.

    Files that offer ``interface`` are then driven by ``driver(sim, agents, interface)``, which
    must offer :class:`PlanarDriver`'s accessors (``xy``, ``yaw``, ``velocity``, ``point``,
    ``apply``, ``place``, ``set_pose``, ``move_to``, ``stop``, ``halt``, ``write_pose``) and
    the class attributes ``max_timestep`` and ``upright``. Registered kinds are tried before
    the built-in ones. A package can also declare an entry point in the group
    ``altruism_mj.robots`` whose object, called without arguments, calls this function.
    """
    missing = [name for name in _DRIVER_API if not hasattr(driver, name)]
    if missing:
        raise TypeError(f"driver {driver.__name__} lacks {', '.join(missing)}")
    PLANAR_ROBOTS.insert(0, (interface, driver))


_DRIVER_API = (
    "xy", "yaw", "velocity", "point", "apply", "place", "set_pose", "move_to", "stop", "halt",
    "write_pose", "max_timestep", "upright",
)  # fmt: skip


def planar_robot(
    robot: str | Path, timestep: float | None = None
) -> tuple[RobotInterface, type[Driver]]:
    """The interface and driver class of a planar mobile robot file (point mass, diff drive or
    a registered kind).

    The file is recognised by its joints and actuators; one that fits none is refused naming
    what the point-mass interface misses. With ``timestep``, a robot whose driver needs a finer
    physics step (wheel contact) is refused naming the limit.
    """
    interface, driver = _recognise(robot)
    if timestep is not None and driver.max_timestep is not None and timestep > driver.max_timestep:
        raise ConfigError(
            f"robot '{robot}' needs game.timestep <= {driver.max_timestep} s "
            f"(wheel contact), got {timestep}"
        )
    return interface, driver


def _recognise(robot: str | Path) -> tuple[RobotInterface, type[Driver]]:
    load_entry_points("altruism_mj.robots")
    errors = {}
    for interface, driver in PLANAR_ROBOTS:
        try:
            load_robot_spec(robot, interface)
        except ModelError as exc:
            if "malformed" in str(exc):
                raise
            errors[interface] = str(exc)
            continue
        return interface, driver
    message = errors[PLANAR_INTERFACE]
    wheeled = errors[DIFF_DRIVE_INTERFACE].split(" has ", 1)[-1]
    others = len(errors) - 2
    extra = f"; nor any of {others} registered kind(s)" if others else ""
    raise ModelError(f"{message} (nor is it a diff-drive robot: {wheeled}{extra})")
