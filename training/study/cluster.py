"""Joining a Ray cluster: check the address, connect, and check every node before work is sent.

A cluster is the place where a mistake costs hours: a wrong address, a missing token, or a
node that runs another version of the code (which would quietly give another history). So
:func:`connect` and :class:`NodeCheck` fail early, in one line (:class:`ClusterError`, exit
status 2 in the CLI):

1. the address must parse, resolve and answer as a gRPC server (a Ray GCS): Ray itself waits
   minutes on an unreachable address and forever on a port that speaks HTTP;
2. ``ray.init`` must succeed: a refused token becomes one line instead of a traceback, and
   Ray's own log lines about it are kept off the terminal;
3. every alive node with CPUs must report the same :func:`fingerprint` as this driver: the
   versions of Python, altruism-mj, mujoco and numpy, and a digest of the package's files
   (code, MJCF models, test sets), so two checkouts at different commits are told apart too.
   Nodes that join later are checked before the next batch of tasks (:meth:`NodeCheck.new`).

The project is *installed* on every node (docs/cluster.md), not shipped with ``runtime_env``:
the game registry reads installed entry points, the models travel inside the wheel, and
mujoco is a compiled wheel. Only ``$ALTRUISM_MJ_PLUGINS`` is passed on to the workers.
"""

from __future__ import annotations

import contextlib
import logging
import os
import socket
import sys
import tempfile
from collections.abc import Callable, Iterator
from typing import Any

from altruism_mj.errors import AltruismError

#: Seconds to wait for the address to accept a connection and answer the gRPC preface.
CONNECT_TIMEOUT_S = 10.0
#: Seconds for every node to start a worker and report its fingerprint.
PROBE_TIMEOUT_S = 180.0
#: What the version check compares, in the order a mismatch is reported.
CHECKED = ("altruism-mj", "source", "mujoco", "numpy", "python")
GUIDE = "docs/cluster.md"

# The client connection preface of HTTP/2 (RFC 9113, 3.4) and an empty SETTINGS frame; a gRPC
# server (the GCS) answers with a SETTINGS frame, type 0x04 in the fourth byte of its header.
_H2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + b"\x00\x00\x00\x04\x00\x00\x00\x00\x00"


class ClusterError(AltruismError):
    """The Ray cluster cannot be used: unreachable, refused, or its nodes differ from here."""


def resolve_address(address: str | None) -> str | None:
    """``--address``, else ``$RAY_ADDRESS`` (as ``ray.init`` itself would), else None (local)."""
    return address or os.environ.get("RAY_ADDRESS") or None


def parse_address(address: str) -> tuple[str, int]:
    """``HOST:PORT`` (``ray://`` stripped; IPv6 in brackets) or a ClusterError naming it."""
    rest = address.removeprefix("ray://")
    host, sep, port = rest.rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ClusterError(
            f"Ray address {address!r} is not HOST:PORT (the address `ray start --head` prints, "
            "e.g. 10.0.0.5:6379)"
        )
    return host, int(port)


def check_reachable(address: str, timeout: float = CONNECT_TIMEOUT_S) -> None:
    """Refuse, in seconds and in one line, an address that no Ray GCS answers at."""
    host, port = parse_address(address)
    try:
        socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror as exc:
        raise ClusterError(
            f"Ray address {address}: unknown host {host!r} ({exc.strerror})"
        ) from None
    try:
        with socket.create_connection((host, port), timeout=timeout) as sock:
            sock.sendall(_H2_PREFACE)
            header = b""
            while len(header) < 9:
                chunk = sock.recv(9 - len(header))
                if not chunk:
                    break
                header += chunk
    except ConnectionRefusedError:
        raise ClusterError(
            f"nothing listens at Ray address {address} (connection refused): start the head "
            f"there with `ray start --head --port={port}`, or fix the address"
        ) from None
    except TimeoutError:
        raise ClusterError(
            f"no answer from Ray address {address} within {timeout:g} s (no machine there, or a "
            "firewall in between)"
        ) from None
    except OSError as exc:
        raise ClusterError(f"cannot reach Ray address {address} ({exc.strerror or exc})") from None
    if len(header) < 9 or header[3] != 0x04:
        raise ClusterError(
            f"{address} answers, but not as a Ray cluster (no gRPC there): give the GCS address "
            "that `ray start --head` prints (port 6379 by default), not the dashboard's (8265)"
        )


@contextlib.contextmanager
def _stderr_captured() -> Iterator[Callable[[], str]]:
    """Send file descriptor 2 to a temporary file, so Ray's C++ log lines can be withheld."""
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as sink:
        os.dup2(sink.fileno(), 2)

        def read() -> str:
            sys.stderr.flush()
            sink.seek(0)
            return sink.read().decode(errors="replace")

        try:
            yield read
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)


def _first_sentence(text: str) -> str:
    line = " ".join(text.split())
    cut = line.find(". ")
    return line if cut < 0 else line[: cut + 1]


def connect(ray: Any, address: str, runtime_env: dict[str, Any] | None = None) -> None:
    """``ray.init(address=...)``; a failure is one ClusterError line, Ray's log lines dropped."""
    if address != "auto":
        check_reachable(address)
    with _stderr_captured() as captured:
        try:
            ray.init(
                address=address,
                log_to_driver=False,
                logging_level=logging.WARNING,
                runtime_env=runtime_env,
            )
        except Exception as exc:
            with contextlib.suppress(Exception):
                ray.shutdown()
            reason = _first_sentence(str(exc)) or type(exc).__name__
            if isinstance(exc, ray.exceptions.AuthenticationError):
                raise ClusterError(
                    f"the Ray cluster at {address} refused authentication ({reason}): copy the "
                    "token that `ray get-auth-token` prints on the head to ~/.ray/auth_token "
                    "here or point RAY_AUTH_TOKEN_PATH at it; a cluster started with "
                    f"RAY_AUTH_MODE=disabled needs it here too ({GUIDE})"
                ) from None
            raise ClusterError(f"cannot join the Ray cluster at {address}: {reason}") from None
        noise = captured()
    if noise.strip():  # warnings of a successful connection still reach the user
        sys.stderr.write(noise)


def _make_fingerprint() -> Callable[[], dict[str, Any]]:
    """The fingerprint function, built in a closure so that cloudpickle ships it *by value*: a
    node without the package can still run it, and say so."""

    def fingerprint() -> dict[str, Any]:
        import hashlib
        import importlib.metadata as metadata
        import platform
        from pathlib import Path

        out: dict[str, Any] = {"python": platform.python_version()}
        for dist in ("altruism-mj", "mujoco", "numpy"):
            try:
                out[dist] = metadata.version(dist)
            except metadata.PackageNotFoundError:
                out[dist] = None
        try:
            import altruism_mj
            import training
            from altruism_mj.models import models_root
        except Exception as exc:  # the package is not there: report it, do not fail the probe
            out["source"] = None
            out["missing"] = f"{type(exc).__name__}: {exc}"
            return out

        def files(root: Path, skip: set[Path]) -> list[Path]:
            found = []
            for path in root.rglob("*"):
                parts = path.relative_to(root).parts
                if any(p.startswith(".") or p == "__pycache__" for p in parts):
                    continue
                if (
                    path.is_file()
                    and path.suffix not in {".pyc", ".pyo"}
                    and not any(path.is_relative_to(s) for s in skip)
                ):
                    found.append(path)
            return found

        digest = hashlib.sha256()
        models = models_root().resolve()
        entries: list[tuple[str, Path]] = []
        for package in (altruism_mj, training):
            root = Path(str(package.__file__)).resolve().parent
            skip = {root / "models", root / "configs"}  # models: below; configs: driver-only
            entries += [(f"{root.name}/{p.relative_to(root)}", p) for p in files(root, skip)]
        entries += [(f"models/{p.relative_to(models)}", p) for p in files(models, set())]
        for name, path in sorted(entries):
            digest.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
        out["source"] = digest.hexdigest()[:16]
        return out

    return fingerprint


fingerprint = _make_fingerprint()


def difference(here: dict[str, Any], there: dict[str, Any], node: str) -> str | None:
    """One line on how ``node``'s fingerprint differs from this driver's, or None."""
    if there.get("missing") or (there.get("altruism-mj") is None and here.get("altruism-mj")):
        why = there.get("missing") or "altruism-mj is not installed"
        return (
            f"Ray node {node} lacks the package ({why}): install altruism-mj "
            f"{here.get('altruism-mj')} on every node ({GUIDE})"
        )
    diffs = [
        f"{key} {there.get(key)} there, {here.get(key)} here"
        for key in CHECKED
        if there.get(key) != here.get(key)
    ]
    if not diffs:
        return None
    return (
        f"Ray node {node} runs another version ({'; '.join(diffs)}): install the same "
        f"altruism-mj, mujoco and numpy on every node ({GUIDE})"
    )


def lost_errors(ray: Any) -> tuple[type[BaseException], ...]:
    """Ray's errors for a task whose worker or node went away (not the task's own fault)."""
    e = ray.exceptions
    return (
        e.WorkerCrashedError,
        e.NodeDiedError,
        e.LocalRayletDiedError,
        e.ObjectLostError,
        e.OutOfMemoryError,
    )


class NodeCheck:
    """The nodes checked so far; :meth:`new` checks those that have joined since."""

    def __init__(self, ray: Any, address: str) -> None:
        self._ray = ray
        self._address = address
        self._here = fingerprint()
        self.checked: dict[str, dict[str, Any]] = {}

    def new(self) -> list[str]:
        """Check every alive node with CPUs not seen before; returns their ids."""
        ray = self._ray
        from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

        nodes = [
            n
            for n in ray.nodes()
            if n.get("Alive")
            and n.get("Resources", {}).get("CPU", 0) > 0
            and n["NodeID"] not in self.checked
        ]
        if not nodes and not self.checked:
            raise ClusterError(f"the Ray cluster at {self._address} has no node with CPUs")
        probe = ray.remote(num_cpus=0, max_retries=0)(fingerprint)
        refs = {
            n["NodeID"]: probe.options(
                scheduling_strategy=NodeAffinitySchedulingStrategy(n["NodeID"], soft=False)
            ).remote()
            for n in nodes
        }
        names = {n["NodeID"]: f"{n.get('NodeManagerAddress')} ({n['NodeID'][:8]})" for n in nodes}
        for node_id, ref in refs.items():
            try:
                there = ray.get(ref, timeout=PROBE_TIMEOUT_S)
            except ray.exceptions.GetTimeoutError:
                raise ClusterError(
                    f"Ray node {names[node_id]} did not answer the version check within "
                    f"{PROBE_TIMEOUT_S:g} s"
                ) from None
            except (*lost_errors(ray), ray.exceptions.TaskUnschedulableError):
                continue  # the node left the cluster: it gets no work, so it needs no check
            except Exception as exc:
                raise ClusterError(
                    f"Ray node {names[node_id]} failed the version check: "
                    f"{_first_sentence(str(exc)) or type(exc).__name__}"
                ) from None
            why = difference(self._here, there, names[node_id])
            if why is not None:
                raise ClusterError(why)
            self.checked[node_id] = there
        return [node_id for node_id in refs if node_id in self.checked]

    def summary(self) -> str:
        """One line for the user: nodes, CPUs and the versions they all share."""
        ray = self._ray
        cpus = int(ray.cluster_resources().get("CPU", 0))
        h = self._here
        return (
            f"ray: joined {self._address}: {len(self.checked)} node(s), {cpus} CPU(s); "
            f"altruism-mj {h['altruism-mj']} (source {h['source']}), mujoco {h['mujoco']}, "
            f"numpy {h['numpy']} on every node"
        )


__all__ = [
    "ClusterError",
    "NodeCheck",
    "check_reachable",
    "connect",
    "difference",
    "fingerprint",
    "lost_errors",
    "parse_address",
    "resolve_address",
]
