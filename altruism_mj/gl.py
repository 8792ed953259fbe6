"""Pick an offscreen OpenGL backend before mujoco is imported.

MuJoCo reads ``MUJOCO_GL`` once, at import. With no display and nothing chosen, use OSMesa
when its library is installed (Debian: libosmesa6), else EGL (Mesa 25.1 removed OSMesa).
``PYOPENGL_PLATFORM`` is left to mujoco, which sets it to match.
"""

from __future__ import annotations

import ctypes.util
import os
import sys

#: True when mujoco was imported before this module and without MUJOCO_GL: too late to choose.
CHOSEN_TOO_LATE = False


def choose_backend() -> str | None:
    if (
        os.environ.get("MUJOCO_GL")
        or os.environ.get("DISPLAY")
        or os.environ.get("WAYLAND_DISPLAY")
    ):
        return os.environ.get("MUJOCO_GL")
    global CHOSEN_TOO_LATE
    CHOSEN_TOO_LATE = "mujoco" in sys.modules
    backend = "osmesa" if ctypes.util.find_library("OSMesa") else "egl"
    os.environ["MUJOCO_GL"] = backend
    return backend


def offscreen_renderer(model, height: int, width: int):
    """A ``mujoco.Renderer``, or one line saying why there is no OpenGL context.

    The usual cause on a machine without a display: a script imported ``mujoco`` before
    ``altruism_mj``, so mujoco settled on GLFW before the backend above was chosen.
    """
    import mujoco

    from altruism_mj.errors import AltruismError

    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:
        hint = (
            "mujoco was imported before altruism_mj, so it could not pick an offscreen backend: "
            "import altruism_mj first or set MUJOCO_GL=egl (or osmesa)"
            if CHOSEN_TOO_LATE
            else f"MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r}; install libosmesa6 or libegl1"
        )
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise AltruismError(
            f"no OpenGL context for offscreen rendering ({first}); {hint}"
        ) from None


choose_backend()
