"""Robots: an MJCF file plus what a game needs from it.

A robot file holds one root body named ``base`` with the joints and actuators its driver maps
commands onto. Games attach one copy per agent; a file that lacks a required element is refused
with a message naming it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco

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
