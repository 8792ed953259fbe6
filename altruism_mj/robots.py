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

    def __init__(self, sim, agents: Sequence[str], interface: RobotInterface = PLANAR_INTERFACE):
        yaw = interface.joints[2]
        vel_x, vel_y, turn = interface.actuators
        self.sim = sim
        self._vx = sim.actuator_ids([f"{a}/{vel_x}" for a in agents])
        self._vy = sim.actuator_ids([f"{a}/{vel_y}" for a in agents])
        self._turn = sim.actuator_ids([f"{a}/{turn}" for a in agents])
        self._yaw = sim.joint_qpos_address([f"{a}/{yaw}" for a in agents])

    def apply(self, heading: np.ndarray, speed: np.ndarray) -> None:
        """Write the commands of every environment (rows of ``heading`` and ``speed``)."""
        ctrl = self.sim.ctrl
        ctrl[:, self._vx] = speed * np.cos(heading)
        ctrl[:, self._vy] = speed * np.sin(heading)
        yaw = self.sim.qpos[:, self._yaw]
        target = yaw + np.angle(np.exp(1j * (heading - yaw)))
        ctrl[:, self._turn] = np.where(speed > 0, target, ctrl[:, self._turn])
