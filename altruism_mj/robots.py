"""Robots: an MJCF file plus what a game needs from it.

A robot file holds one root body named ``base`` with the joints and actuators its driver maps
commands onto. Games attach one copy per agent; a file that lacks a required element is refused
with a message naming it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from altruism_mj.errors import ModelError
from altruism_mj.models import model_path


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


class PlanarDriver:
    """Maps (heading, speed) arrays (n_envs, n_agents) onto planar robots' actuators.

    The slides get the velocity command speed * (cos, sin)(heading). The yaw servo gets the
    heading unwrapped to within pi of the current yaw, so the body turns the short way round
    instead of spinning when the heading crosses +-pi. A stopped agent keeps its yaw target.
    """

    max_timestep: float | None = None  # servo-driven slides are stable at any game timestep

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
        data = mujoco.MjData(sim.model)  # once: where qpos = 0 puts each robot
        mujoco.mj_kinematics(sim.model, data)
        bases = [
            mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, f"{a}/{interface.root_body}")
            for a in agents
        ]
        self.origin = data.xpos[bases, :2].copy()  # (agents, 2)

    def xy(self) -> np.ndarray:
        """(n_envs, n_agents, 2) world position, m."""
        qpos = self.sim.qpos
        return np.stack([qpos[:, self._x], qpos[:, self._y]], axis=-1) + self.origin

    def yaw(self) -> np.ndarray:
        """(n_envs, n_agents) body yaw, rad (unwrapped)."""
        return self.sim.qpos[:, self._yaw]

    def velocity(self) -> np.ndarray:
        """(n_envs, n_agents, 2) world-frame velocity, m/s."""
        qvel = self.sim.qvel
        return np.stack([qvel[:, self._vxd], qvel[:, self._vyd]], axis=-1)

    def place(self, ids: np.ndarray, xy: np.ndarray) -> None:
        """Put the robots of environments ``ids`` at ``xy`` (len(ids), n_agents, 2)."""
        qpos = self.sim.qpos
        qpos[np.ix_(ids, self._x)] = xy[..., 0] - self.origin[:, 0]
        qpos[np.ix_(ids, self._y)] = xy[..., 1] - self.origin[:, 1]

    def write_pose(self, qpos: np.ndarray, xy: np.ndarray, yaw: np.ndarray) -> None:
        """Write poses (T, n_agents, 2) and yaws (T, n_agents) into qpos rows, for replays."""
        qpos[:, self._x] = xy[..., 0] - self.origin[:, 0]
        qpos[:, self._y] = xy[..., 1] - self.origin[:, 1]
        qpos[:, self._yaw] = yaw

    def apply(self, heading: np.ndarray, speed: np.ndarray) -> None:
        """Write the commands of every environment (rows of ``heading`` and ``speed``)."""
        ctrl = self.sim.ctrl
        ctrl[:, self._vx] = speed * np.cos(heading)
        ctrl[:, self._vy] = speed * np.sin(heading)
        yaw = self.sim.qpos[:, self._yaw]
        target = yaw + np.angle(np.exp(1j * (heading - yaw)))
        ctrl[:, self._turn] = np.where(speed > 0, target, ctrl[:, self._turn])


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

    max_timestep: float | None = 0.002  # wheel-floor contact needs a fine step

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

    def xy(self) -> np.ndarray:
        """(n_envs, n_agents, 2) chassis position in the world, m."""
        return self.sim.qpos[:, self._root[:, None] + np.arange(2)]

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

    def velocity(self) -> np.ndarray:
        """(n_envs, n_agents, 2) world-frame chassis velocity, m/s."""
        dof = self.sim.model.jnt_dofadr[self._root_joints]
        return self.sim.qvel[:, dof[:, None] + np.arange(2)]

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


PLANAR_ROBOTS = ((PLANAR_INTERFACE, PlanarDriver), (DIFF_DRIVE_INTERFACE, DiffDriveDriver))


def planar_robot(robot: str | Path) -> tuple[RobotInterface, type]:
    """The interface and driver class of a planar mobile robot file: point mass or diff drive.

    The file is recognised by its joints; one that fits neither is refused naming what the
    closest interface misses.
    """
    errors = []
    for interface, driver in PLANAR_ROBOTS:
        try:
            load_robot_spec(robot, interface)
        except ModelError as exc:
            errors.append(str(exc))
            continue
        return interface, driver
    if any("malformed" in e for e in errors):
        raise ModelError(errors[0])
    raise ModelError(
        f"{errors[0]} (nor is it a diff-drive robot: {errors[1].split(' has ', 1)[-1]})"
    )
