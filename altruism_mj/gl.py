"""Pick an offscreen OpenGL backend before mujoco is imported.

MuJoCo reads ``MUJOCO_GL`` once, at import. With no display and nothing chosen, use OSMesa
when its library is installed (Debian: libosmesa6), else EGL (Mesa 25.1 removed OSMesa).
``PYOPENGL_PLATFORM`` is left to mujoco, which sets it to match.
"""

from __future__ import annotations

import ctypes.util
import os


def choose_backend() -> str | None:
    if (
        os.environ.get("MUJOCO_GL")
        or os.environ.get("DISPLAY")
        or os.environ.get("WAYLAND_DISPLAY")
    ):
        return os.environ.get("MUJOCO_GL")
    backend = "osmesa" if ctypes.util.find_library("OSMesa") else "egl"
    os.environ["MUJOCO_GL"] = backend
    return backend


choose_backend()
