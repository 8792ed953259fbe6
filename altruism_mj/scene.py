"""Scenes assembled from a scene file and one robot copy per agent, with ``mujoco.MjSpec``.

Each agent's robot is attached at the scene's site ``spawn_<agent>`` with the prefix
``<agent>/``, so its elements are named ``sharon/slide_x`` and so on. Swapping the robot is a
config value, never an edit of the scene.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import mujoco

from altruism_mj.errors import ModelError
from altruism_mj.models import model_path
from altruism_mj.robots import RobotInterface, load_robot_spec

#: Distinct agent colours (RGBA) so agents can be told apart in videos and plots.
AGENT_COLORS = (
    (0.12, 0.47, 0.71, 1.0),
    (1.0, 0.5, 0.05, 1.0),
    (0.17, 0.63, 0.17, 1.0),
    (0.84, 0.15, 0.16, 1.0),
    (0.58, 0.4, 0.74, 1.0),
)


def load_scene_spec(scene: str | Path) -> mujoco.MjSpec:
    path = model_path("scenes", str(scene))
    try:
        return mujoco.MjSpec.from_file(str(path))
    except Exception as exc:
        message = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ModelError(f"scene '{path.name}' is malformed MJCF: {message}") from None


def build_scene(
    scene: str | Path,
    robot: str | Path,
    agents: Sequence[str],
    interface: RobotInterface,
    timestep: float | None = None,
    edit: Callable[[mujoco.MjSpec, list[mujoco.MjsBody]], None] | None = None,
) -> mujoco.MjModel:
    """Compile the scene with one robot per agent attached at its spawn site.

    ``edit(spec, bodies)``, when given, changes the assembled spec before it compiles (the
    agents' attached root bodies in agent order): a game cuts its door or sets its robots'
    contact flags there instead of repeating the attachment.
    """
    spec = load_scene_spec(scene)
    if timestep is not None:
        spec.option.timestep = timestep
    bodies = []
    for index, agent in enumerate(agents):
        site = spec.site(f"spawn_{agent}")
        if site is None:
            raise ModelError(f"scene '{scene}' has no site named 'spawn_{agent}'")
        robot_spec = load_robot_spec(robot, interface)  # a fresh child spec per attachment
        body = site.attach_body(robot_spec.body(interface.root_body), f"{agent}/", "")
        color = AGENT_COLORS[index % len(AGENT_COLORS)]
        for geom in body.find_all(mujoco.mjtObj.mjOBJ_GEOM):
            if geom.rgba[0] == geom.rgba[1] == geom.rgba[2]:  # grey parts take the agent colour
                geom.rgba = color
        bodies.append(body)
    if interface.ground_contact:  # wheels (contype 2) must touch the floor planes
        contact_off = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        if spec.option.disableflags & contact_off:
            # the scene wanted no contacts: keep it so for everything but wheels on the floor
            spec.option.disableflags &= ~contact_off
            for geom in spec.geoms:
                geom.contype, geom.conaffinity = geom.contype & 2, geom.conaffinity & 2
        for geom in spec.geoms:
            if geom.type == mujoco.mjtGeom.mjGEOM_PLANE:
                geom.conaffinity = geom.conaffinity | 2
    if edit is not None:
        edit(spec, bodies)
    try:
        return spec.compile()
    except Exception as exc:
        raise ModelError(f"scene '{scene}' with robot '{robot}' does not compile: {exc}") from None


def unnamed_elements(model: mujoco.MjModel) -> list[str]:
    """Elements without a name, to enforce the 'name everything' convention in tests."""
    kinds = {
        "body": (model.nbody, mujoco.mjtObj.mjOBJ_BODY),
        "joint": (model.njnt, mujoco.mjtObj.mjOBJ_JOINT),
        "geom": (model.ngeom, mujoco.mjtObj.mjOBJ_GEOM),
        "site": (model.nsite, mujoco.mjtObj.mjOBJ_SITE),
        "actuator": (model.nu, mujoco.mjtObj.mjOBJ_ACTUATOR),
        "camera": (model.ncam, mujoco.mjtObj.mjOBJ_CAMERA),
        "light": (model.nlight, mujoco.mjtObj.mjOBJ_LIGHT),
    }
    missing = []
    for kind, (count, obj) in kinds.items():
        start = 1 if kind == "body" else 0  # body 0 is the world
        for i in range(start, count):
            if not mujoco.mj_id2name(model, obj, i):
                missing.append(f"{kind} {i}")
    return missing
