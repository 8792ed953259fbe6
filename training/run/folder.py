"""Run folders: one directory per run with config, environment, results and checkpoints.

:class:`RunFolder` owns a folder once it exists: its kind, its game and experiment (read back
from ``config.json`` here and nowhere else), its summary, weights and records, and the checks
a resume makes. It is built on the atomic file primitives that come first in this module.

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

from altruism_mj.config import apply_overrides, from_mapping, to_dict
from altruism_mj.errors import RunFolderError
from altruism_mj.plugins import import_plugins, plugin_modules
from training.games import GameLearning, get_game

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
    np.savez_compressed(buffer, **arrays)  # type: ignore[arg-type]  # numpy's stub: **kwds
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


# --- the run folder ---------------------------------------------------------------------------

#: The kinds of folder a command writes. ``evaluate`` and ``render`` read a train folder (tune's
#: ``best/`` is one); ``report`` reads all three.
KINDS = ("train", "tune", "repeat")
CONFIG, SUMMARY, WEIGHTS = "config.json", "summary.json", "weights.npz"
#: The append-only records of a kind: one line per GA iteration or per repeat run.
RECORDS = {"tune": "history.jsonl", "repeat": "results.jsonl"}
#: Old names of arrays in ``weights.npz``, read under their new names.
_RENAMED_ARRAYS = {"together": "success"}


def _normal(data: Any) -> Any:
    """``data`` as it reads back from JSON (tuples become lists, numpy scalars numbers)."""
    return json.loads(json.dumps(data, default=_json_default))


class RunFolder:
    """One run folder: kind, game, experiment, summary, weights, records and resume checks.

    Every command that reads a folder back opens it here, so ``config.json`` is parsed and
    checked in one place and a missing or corrupt folder always fails with one line.
    """

    def __init__(self, path: Path, config: dict[str, Any]):
        self.path = Path(path)
        self.config = config
        self._experiment: Any = None

    # -- opening and creating

    @classmethod
    def open(cls, path: str | Path, kind: str | None = None) -> RunFolder:
        """The folder at ``path``; with ``kind``, refuse a folder of another kind."""
        path = require_run_dir(path)
        config = read_json(path / CONFIG)
        if not isinstance(config, dict) or "game" not in config or "experiment" not in config:
            raise RunFolderError(f"{path / CONFIG} is not an altruism-mj run config")
        import_plugins(config.get("plugins", []), source=str(path / CONFIG))
        folder = cls(path, config)
        found = folder.kind
        if kind is not None and found != kind:
            raise RunFolderError(f"{path}: not a {kind} run (command {found!r})")
        return folder

    @classmethod
    def create(
        cls,
        path: str | Path | None,
        kind: str,
        game: str,
        seed: int,
        experiment: Any,
        genes: dict[str, float] | None = None,
        environment: dict[str, Any] | None = None,
    ) -> RunFolder:
        """Write ``config.json`` and ``environment.json`` into a new (empty or absent) folder."""
        if kind not in KINDS:
            raise ValueError(f"unknown run folder kind {kind!r}")
        path = new_run_dir(path, kind, game)
        config: dict[str, Any] = {"command": kind, "game": game, "seed": seed}
        if plugin_modules():  # the game came from a plugin: opening the folder imports it again
            config["plugins"] = plugin_modules()
        if genes is not None:
            config["genes"] = genes
        config["experiment"] = to_dict(experiment)
        write_json(path / CONFIG, config)
        write_json(path / "environment.json", environment or environment_info(seed))
        folder = cls(path, _normal(config))
        folder._experiment = experiment  # the caller's object, not a copy read back
        return folder

    def sub(self, name: str) -> RunFolder | None:
        """A run folder inside this one (tune's ``best/``), or None when it has none."""
        return RunFolder.open(self.path / name) if (self.path / name / CONFIG).is_file() else None

    # -- what the folder is

    @property
    def kind(self) -> str:
        kind = self.config.get("command", "train")  # older train folders have no command
        if kind not in KINDS:
            raise RunFolderError(f"{self.path}: unknown run folder kind {kind!r}")
        return kind

    @property
    def game(self) -> GameLearning:
        return get_game(self.config["game"])

    @property
    def seed(self) -> int:
        return int(self.config["seed"])

    @property
    def genes(self) -> dict[str, float]:
        """The genes a train or repeat folder trained (tune: the best, once finished)."""
        if "genes" in self.config:
            return {k: float(v) for k, v in self.config["genes"].items()}
        summary = self.summary()
        if "best" not in summary:
            raise RunFolderError(f"{self.path / SUMMARY}: no 'best' genes")
        return {k: float(v) for k, v in summary["best"].items()}

    @property
    def experiment(self) -> Any:
        """The resolved experiment of ``config.json``, as the game's experiment type."""
        if self._experiment is None:
            source = str(self.path / CONFIG)
            self._experiment = from_mapping(self.game.experiment, self.config["experiment"], source)
        return self._experiment

    def experiment_with(self, overrides: list[str], runs: int | None = None) -> Any:
        """The folder's experiment with ``--set`` overrides (and repeat's ``--runs``) applied."""
        data = apply_overrides(self.config["experiment"], overrides)
        if runs is not None:
            data.setdefault("repeat", {})["runs"] = runs
        return from_mapping(self.game.experiment, data, f"{self.path / CONFIG} (with --set)")

    # -- results

    @property
    def finished(self) -> bool:
        """True once the command wrote ``summary.json``: it is always written last."""
        return (self.path / SUMMARY).is_file()

    def summary(self) -> dict[str, Any]:
        return read_json(self.path / SUMMARY)

    def write_summary(self, summary: dict[str, Any]) -> None:
        write_json(self.path / SUMMARY, summary)

    def records(self, repair: bool = False) -> list[dict[str, Any]]:
        """The append-only lines of a tune (per iteration) or repeat (per run) folder."""
        if self.kind not in RECORDS:
            raise RunFolderError(f"{self.path}: a {self.kind} folder has no records")
        return read_jsonl(self.path / RECORDS[self.kind], repair=repair)

    def weights(self) -> dict[str, np.ndarray]:
        """``weights.npz`` of a train folder; arrays under old names come back renamed."""
        arrays = load_arrays(self.path / WEIGHTS)
        for old, new in _RENAMED_ARRAYS.items():
            if old in arrays and new not in arrays:
                arrays[new] = arrays.pop(old)
        return arrays

    def write_weights(self, **arrays: np.ndarray) -> None:
        save_arrays(self.path / WEIGHTS, **arrays)

    def extra(self, name: str) -> Any:
        """A JSON file that a later command left in the folder (``report``'s contrast
        trainings), or None when there is none."""
        path = self.path / name
        return read_json(path) if path.is_file() else None

    def write_extra(self, name: str, data: Any) -> None:
        write_json(self.path / name, data)

    def run_weights_path(self, run: int) -> Path:
        """Where a repeat folder keeps the actor of run ``run``."""
        return self.path / "weights" / f"run_{run:04d}.npz"

    def run_actor(self, run: int) -> np.ndarray:
        return load_arrays(self.run_weights_path(run))["actor"]

    def best_run(self, requested: int | None, runs: int) -> int:
        """``requested`` if in range, else the summary's best run (0 before there is one)."""
        if requested is not None:
            if not 0 <= requested < runs:
                raise RunFolderError(
                    f"--run {requested} is out of range: the folder holds runs 0..{runs - 1}"
                )
            return requested
        return int(self.summary().get("best_run", 0)) if self.finished else 0

    # -- resuming

    def lock(self) -> RunLock:
        return RunLock(self.path)

    def check_resume(self, game: str, seed: int | None = None) -> None:
        """Refuse to continue this folder as another game's run, or under another seed."""
        if self.config["game"] != game:
            raise RunFolderError(
                f"{self.path}: run folder is for game {self.config['game']!r}, not {game!r}"
            )
        if seed is not None and seed != self.seed:
            raise RunFolderError(f"{self.path}: run folder has seed {self.seed}, not {seed}")

    def check_experiment(self, given: Any) -> None:
        """Refuse an experiment that differs from the folder's, naming the first difference.

        The folder's config is read as its experiment type, so a setting added since the folder
        was written compares at its default, which is the behaviour the folder ran with (the
        project's rule for new settings: ``learner.gamma_step``, ``learner.clip_exploration``).
        """
        saved = _normal(to_dict(self.experiment))
        difference = first_difference(saved, _normal(to_dict(given)))
        if difference is not None:
            raise RunFolderError(
                f"{self.path}: config does not match the run folder's ({difference})"
            )
