"""The numba setup every compiled kernel of the package and of ``training`` shares.

Why one place: numba's on-disk cache must live outside the repository (a user cache folder),
and every kernel must be compiled with the same options (nopython, no ``fastmath``: the
kernels are bit-identical to the numpy code they replace, which reassociating sums would
break). Decorate a kernel with :func:`kernel`.

The cache folder: ``$NUMBA_CACHE_DIR`` when set, else ``$XDG_CACHE_HOME/altruism-mj/numba``
(default ``~/.cache/altruism-mj/numba``). A process that finds a kernel there loads its
machine code (well under a second for all of them) instead of compiling it (seconds).

numba's cache checks only the source file of the function it loads: a kernel that calls a
kernel of another module (the fused control steps do) would keep the machine code of the
callee it was compiled with after that module changed (numba issue 1833). So the kernels
live in a subfolder named by a digest of every kernel module's source (:func:`sources_key`):
changing any of them compiles every kernel afresh, once, in a new subfolder.
"""

from __future__ import annotations

import functools
import hashlib
import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

#: the kernel backends a setting may choose: the compiled kernels, or the numpy reference
BACKENDS = ("numba", "numpy")

#: the options of every kernel: cached on disk, the GIL released, numpy's float semantics for
#: division (inf and NaN, no ZeroDivisionError); never fastmath
JIT: dict[str, Any] = {"cache": True, "nogil": True, "error_model": "numpy"}

F = TypeVar("F", bound=Callable[..., Any])


#: the packages whose modules may define kernels, beside this one
_PACKAGES = ("altruism_mj", "training")
_DEFINES_KERNELS = re.compile(rb"from altruism_mj\.kernels import")


def cache_dir() -> Path:
    """Where numba keeps the compiled kernels (see the module docstring): the cache folder's
    subfolder for these kernel sources."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        base = Path(os.environ["NUMBA_CACHE_DIR"])
    else:
        user = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        base = Path(user) / "altruism-mj" / "numba"
    return base / sources_key()


@functools.cache
def sources_key(root: Path | None = None) -> str:
    """A digest (12 hex digits) of the path and text of every module of the packages under
    ``root`` (default: where this package is installed) that imports this module's
    decorators: every kernel module (a few ms, once)."""
    root = Path(__file__).resolve().parent.parent if root is None else root
    digest = hashlib.sha256()
    for package in _PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            text = path.read_bytes()
            if _DEFINES_KERNELS.search(text):
                digest.update(path.relative_to(root).as_posix().encode() + b"\0" + text)
    return digest.hexdigest()[:12]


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
    # would write __pycache__ files next to the source, inside the repository (and with
    # NUMBA_CACHE_DIR's own value, outside the sources' subfolder)
    folder = str(cache_dir())
    if folder != config.CACHE_DIR:
        config.CACHE_DIR = folder
    compiled: F = numba.njit(**options)(function)
    return compiled


def entry_point(compiled: Callable[..., Any], *args: Any) -> Callable[..., Any]:
    """The machine code of kernel ``compiled`` for the types of ``args``, compiled or loaded
    from the cache now, as a callable that skips numba's dispatch.

    Why: numba types every argument of every call to choose the compiled version (about 45
    ns an argument); a fused control step's kernel takes some forty arrays, so that is about
    2 us of a hallway control step of 45. Call the result only with arguments of the types of
    ``args``: it converts what it is given to those types without checking them, so a
    caller hands it the same arrays (their tuples built once) and plain ``bool`` and ``int``
    where ``args`` has them.
    """
    import numba

    dispatcher: Any = compiled
    return dispatcher.compile(tuple(numba.typeof(a) for a in args))


def check_backend(kernels: str) -> str:
    """``kernels`` if it names a backend, else a ValueError that lists them."""
    if kernels not in BACKENDS:
        raise ValueError(f"kernels must be one of {BACKENDS}, got {kernels!r}")
    return kernels
