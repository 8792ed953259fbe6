"""Run folders: one directory per run with config, environment, results and checkpoints.

Every write is atomic (write a temp file in the same folder, fsync, rename), so a run killed
at any instant leaves either the old or the new version of each file, never half of one.
``*.jsonl`` files are append-only; a torn last line (from a kill mid-append) is detected and
dropped when read.
"""

from __future__ import annotations

import json
import os
import platform
import socket
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from altruism_mj.errors import RunFolderError

_UMASK = os.umask(0)
os.umask(_UMASK)


def atomic_write_bytes(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, 0o666 & ~_UMASK)  # mkstemp makes 0600; give the file normal permissions
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def write_json(path: Path, data: Any) -> None:
    atomic_write_text(
        path, json.dumps(data, indent=2, sort_keys=False, default=_json_default) + "\n"
    )


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise RunFolderError(f"missing file: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise RunFolderError(f"unreadable file: {path} ({exc.__class__.__name__})") from None
    except json.JSONDecodeError as exc:
        raise RunFolderError(f"corrupt JSON in {path}: {exc.msg} at line {exc.lineno}") from None


def append_jsonl(path: Path, record: Any) -> None:
    """Append one line and fsync, so a completed record survives a crash."""
    line = json.dumps(record, default=_json_default, separators=(",", ":")) + "\n"
    with path.open("a") as handle:
        handle.write(line)
        handle.flush()
        os.fsync(handle.fileno())


def read_jsonl(path: Path, repair: bool = False) -> list[Any]:
    """Records of a JSONL file; a torn last line is dropped (and cut off the file with repair)."""
    if not path.exists():
        return []
    raw = path.read_bytes()
    lines = raw.split(b"\n")
    records, good_bytes = [], 0
    for i, line in enumerate(lines):
        if not line.strip():
            good_bytes += len(line) + (1 if i < len(lines) - 1 else 0)
            continue
        complete = i < len(lines) - 1  # a line without its newline was torn by a kill
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            record = None
        if record is None or not complete:
            if i >= len(lines) - 2 and not any(x.strip() for x in lines[i + 1 :]):
                break  # the torn tail: drop it
            raise RunFolderError(f"corrupt line {i + 1} in {path} (not a torn last line)")
        records.append(record)
        good_bytes += len(line) + 1
    if repair and good_bytes < len(raw):
        with path.open("r+b") as handle:
            handle.truncate(good_bytes)
    return records


def save_arrays(path: Path, **arrays: np.ndarray) -> None:
    """Atomic ``.npz`` of named arrays (weights, checkpoints)."""
    import io

    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    atomic_write_bytes(path, buffer.getvalue())


def load_arrays(path: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(path) as data:
            return {k: data[k] for k in data.files}
    except FileNotFoundError:
        raise RunFolderError(f"missing file: {path}") from None
    except Exception as exc:
        raise RunFolderError(f"unreadable arrays in {path}: {exc}") from None


def environment_info(seed: int | None = None) -> dict[str, Any]:
    """Versions, machine and seed: enough to say where a result came from."""
    import mujoco
    import scipy

    return {
        "python": sys.version.split()[0],
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor(),
        "cpus": os.cpu_count(),
        "hostname": socket.gethostname(),
        "seed": seed,
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "determinism": "bit-identical for the same seed on one machine and MuJoCo version",
    }


def new_run_dir(out: str | Path | None, command: str, game: str) -> Path:
    """``out`` if given (it must be empty or absent), else runs/<command>-<game>-<time>."""
    if out is None:
        stamp = time.strftime("%Y%m%d-%H%M%S")
        path = Path("runs") / f"{command}-{game}-{stamp}"
        suffix = 1
        while path.exists():
            path = Path("runs") / f"{command}-{game}-{stamp}-{suffix}"
            suffix += 1
    else:
        path = Path(out)
        if path.exists() and any(p.name != ".lock" for p in path.iterdir()):
            raise RunFolderError(
                f"output folder is not empty: {path} (use --resume to continue a run)"
            )
    path.mkdir(parents=True, exist_ok=True)
    return path


def require_run_dir(path: str | Path, needed: str = "config.json") -> Path:
    path = Path(path)
    if not path.is_dir():
        raise RunFolderError(f"run folder not found: {path}")
    if not (path / needed).is_file():
        raise RunFolderError(f"not a run folder (no {needed}): {path}")
    return path


def first_difference(saved: Any, given: Any, prefix: str = "") -> str | None:
    """The first key where two resolved configs differ, as a sentence, or None."""
    if isinstance(saved, dict) and isinstance(given, dict):
        for key in sorted(set(saved) | set(given)):
            name = f"{prefix}{key}"
            if key not in saved or key not in given:
                return f"'{name}' is only in the {'given config' if key in given else 'folder'}"
            found = first_difference(saved[key], given[key], f"{name}.")
            if found is not None:
                return found
        return None
    if saved != given:
        return f"'{prefix.rstrip('.')}' is {saved!r} in the folder, {given!r} given"
    return None


class RunLock:
    """An exclusive lock on a run folder, so that two processes never write the same one.

    ``flock`` on ``DIR/.lock``: the kernel drops it when the holder exits, even on SIGKILL, so a
    killed run never leaves a stale lock behind.
    """

    def __init__(self, run_dir: Path):
        self.path = Path(run_dir) / ".lock"
        self._handle: Any = None

    def __enter__(self) -> RunLock:
        import fcntl

        handle = self.path.open("a+")
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "unknown"
            handle.close()
            raise RunFolderError(
                f"run folder {self.path.parent} is in use by another process (pid {holder}); "
                "wait for it to finish or stop it first"
            ) from None
        handle.seek(0)
        handle.truncate()
        handle.write(str(os.getpid()))
        handle.flush()
        self._handle = handle
        return self

    def __exit__(self, *exc: object) -> None:
        import fcntl

        if self._handle is not None:
            fcntl.flock(self._handle.fileno(), fcntl.LOCK_UN)
            self._handle.close()
            self._handle = None
