"""The numba setup every compiled kernel of the package and of ``training`` shares.

Why one place: numba's on-disk cache must live outside the repository (a user cache folder),
and every kernel must be compiled with the same options (nopython, no ``fastmath``: the
kernels are bit-identical to the numpy code they replace, which reassociating sums would
break). Decorate a kernel with :func:`kernel`.

The cache folder: ``$NUMBA_CACHE_DIR`` when set, else ``$XDG_CACHE_HOME/altruism-mj/numba``
(default ``~/.cache/altruism-mj/numba``). A process that finds a kernel there loads its
machine code (well under a second for all of them) instead of compiling it (seconds).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

#: the kernel backends a setting may choose: the compiled kernels, or the numpy reference
BACKENDS = ("numba", "numpy")

#: the options of every kernel: cached on disk, the GIL released, numpy's float semantics for
#: division (inf and NaN, no ZeroDivisionError); never fastmath
JIT: dict[str, Any] = {"cache": True, "nogil": True, "error_model": "numpy"}

F = TypeVar("F", bound=Callable[..., Any])


def cache_dir() -> Path:
    """Where numba keeps the compiled kernels (see the module docstring)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "altruism-mj" / "numba"


def kernel(function: F) -> F:
    """``numba.njit(**JIT)`` with the cache folder set: the decorator of every kernel.

    numba is imported here, not with this module, so that code which never runs a kernel does
    not pay for its import (about 0.3 s); a kernel module is itself imported on first use.
    """
    return _njit(function, JIT)


def inlined_kernel(function: F) -> F:
    """:func:`kernel`, inlined into its callers at numba's level (``inline="always"``).

    For the small helpers a kernel calls for every row (a weighted sum, a clip): called as a
    separate compiled function, each call passes its arrays as structs and indexes them
    through their strides, which at the hallway's 16 fired rules costs about twice the
    arithmetic; inlined, the caller's loop indexes them directly. Compiling the callers
    takes a little longer; the cache keeps that to the first run.
    """
    return _njit(function, {**JIT, "inline": "always"})


def _njit(function: F, options: dict[str, Any]) -> F:
    import numba

    config: Any = numba.config
    # numba reads NUMBA_CACHE_DIR when it is imported, and a cached function looks up its
    # cache folder when it is decorated, so setting it here is early enough; without it numba
    # would write __pycache__ files next to the source, inside the repository
    if not config.CACHE_DIR:
        config.CACHE_DIR = str(cache_dir())
    compiled: F = numba.njit(**options)(function)
    return compiled


def check_backend(kernels: str) -> str:
    """``kernels`` if it names a backend, else a ValueError that lists them."""
    if kernels not in BACKENDS:
        raise ValueError(f"kernels must be one of {BACKENDS}, got {kernels!r}")
    return kernels
