"""A real two-node Ray cluster on this machine, as docs/cluster.md starts one.

A head and a second node are started with ``ray start`` (one CPU each, their own ports and temp
folder, loopback only, a token of their own). A tiny ``tune`` and a tiny ``repeat`` join them by
``--address``, spread over both nodes (seen from which raylet runs each task), lose a worker to
SIGKILL and then a whole node mid-run, and still write the serial executor's results. Joining
fails in one line with exit status 2 for a bad address, a refused token, and a node with
another version of the package or without it.

Only the processes these tests start are stopped: each node's process group and every process
below it. Never ``ray stop``, which stops every Ray process of the user on the machine.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from altruism_mj.errors import AltruismError
from training.study import cluster as cl

ROOT = Path(__file__).resolve().parents[1]
TIMING = ("wall_seconds", "elapsed_seconds")
PARAMS = "gamma_sharon=0.995,gamma_diana=0.995,w=0.5,sigma=0.5"

# Two iterations of 4 members in chunks of 2: each iteration is 2 tasks of a few seconds, one
# per node (each node has one CPU), long enough to be caught running and killed.
TINY = """
[train]
episodes = 150

[game]
max_episode_seconds = 10.0

[ga]
population = 4
iterations = 2
members_per_batch = 2
seed_extremes = true
mutation_rate = 0.5
genes = { gamma_sharon = [0.0, 1.0], gamma_diana = [0.0, 1.0], w = [0.0, 1.0], sigma = [0.0, 1.0] }
"""
REPEAT = ["--params", PARAMS, "--runs", "2", "--set", "train.episodes=60"]
REPEAT += ["--set", "repeat.runs_per_batch=1"]

# A module that, found first on a node's PYTHONPATH, makes it a node without the package.
HIDE_PACKAGE = """
import sys

class _Hide:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("altruism_mj", "training"):
            raise ModuleNotFoundError(f"No module named {name!r}")
        return None

sys.meta_path.insert(0, _Hide())
"""


# --- processes, read from /proc (no psutil needed) --------------------------------------------


def _procs() -> dict[int, tuple[int, int, list[str]]]:
    """pid -> (parent pid, process group, command line) of every process we can read."""
    table = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
            raw = Path(f"/proc/{entry}/cmdline").read_bytes()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()  # the name in parentheses may hold spaces
        cmd = [part.decode(errors="replace") for part in raw.split(b"\0") if part]
        table[int(entry)] = (int(fields[1]), int(fields[2]), cmd)
    return table


def _below(table: dict[int, tuple[int, int, list[str]]], roots: set[int]) -> set[int]:
    """``roots`` and every process descended from them."""
    found, frontier = set(roots), list(roots)
    while frontier:
        parent = frontier.pop()
        for pid, (ppid, _, _) in table.items():
            if ppid == parent and pid not in found:
                found.add(pid)
                frontier.append(pid)
    return found


@dataclass
class Node:
    """One ``ray start``: its processes are its process group (``ray start`` ran as a session
    leader), the processes whose command line names its temp folder (its raylet and log
    monitor: under the full suite's load on the 2-core VM, a lookup by group alone once found
    none of the second node's processes while its raylet still logged), and everything below
    them (Ray puts its workers in process groups of their own)."""

    name: str
    pgid: int
    temp: Path | None = None  # its --temp-dir, whose logs explain a node that went away

    def _own(self, table: dict[int, tuple[int, int, list[str]]]) -> set[int]:
        mark = f"{self.temp}/" if self.temp is not None else None
        return {
            pid
            for pid, (_, pg, cmd) in table.items()
            if pg == self.pgid or (mark is not None and any(mark in part for part in cmd))
        }

    def pids(self) -> set[int]:
        table = _procs()
        return _below(table, self._own(table))

    def raylet(self) -> int:
        table = _procs()
        for pid in self._own(table):
            cmd = table[pid][2]
            if cmd and cmd[0].endswith("/raylet"):
                return pid
        raylets = {
            p: (pg, cmd[1:2]) for p, (_, pg, cmd) in table.items() if cmd and "/raylet" in cmd[0]
        }
        raise AssertionError(
            f"no raylet in node {self.name} (group {self.pgid}); raylets: {raylets}{self.logs()}"
        )

    def logs(self, lines: int = 12) -> str:
        """The last ``lines`` of the node's raylet and GCS logs, for a failure message."""
        logs = self.temp / "session_latest" / "logs" if self.temp else None
        text = ""
        for name in ("raylet.out", "raylet.err", "gcs_server.out", "gcs_server.err"):
            path = logs / name if logs else None
            if path is not None and path.is_file():
                tail = path.read_text(errors="replace").splitlines()[-lines:]
                text += f"\n--- {path}\n" + "\n".join(tail)
        return text

    def kill(self) -> None:
        """SIGKILL every process of this node (and nothing else), until none is left."""
        deadline = time.monotonic() + 30
        while (pids := self.pids() - {os.getpid()}) and time.monotonic() < deadline:
            for pid in pids:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
            time.sleep(0.2)


def _free_ports(n: int) -> list[int]:
    sockets = [socket.socket() for _ in range(n)]
    for s in sockets:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in sockets]
    for s in sockets:
        s.close()
    return ports


def _env(token: Path | None, **extra: str) -> dict[str, str]:
    """This environment without any RAY_* setting of the user's, plus the test's own."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("RAY_")}
    env.update(
        PYTHONPATH=str(ROOT),
        RAY_USAGE_STATS_ENABLED="0",
        # find a killed node in about 2 s, not 30
        RAY_health_check_period_ms="500",
        RAY_health_check_timeout_ms="500",
        RAY_health_check_failure_threshold="3",
    )
    if token is not None:
        env["RAY_AUTH_TOKEN_PATH"] = str(token)
    env.update(extra)
    return env


def _ray(*args: str, env: dict[str, str], session: bool = False) -> tuple[int, str, int]:
    """Run the ``ray`` command line; (exit status, output, pid: the process group if session)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "ray.scripts.scripts", *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=session,
    )
    out, _ = proc.communicate(timeout=180)
    return proc.returncode, out, proc.pid


def _start_node(name: str, args: list[str], temp: Path, env: dict[str, str]) -> Node:
    agent, metrics = _free_ports(2)
    rc, out, pid = _ray(
        "start",
        *args,
        "--num-cpus=1",
        "--object-store-memory=100000000",
        f"--temp-dir={temp}",
        f"--dashboard-agent-listen-port={agent}",
        f"--metrics-export-port={metrics}",
        "--disable-usage-stats",
        env=env,
        session=True,
    )
    node = Node(name, pid, temp)
    if rc != 0:
        node.kill()
        raise AssertionError(f"ray start of the {name} node failed:\n{out}")
    return node


@dataclass
class Cluster:
    address: str
    token: Path
    base: Path
    head: Node
    second: Node

    def env(self, **extra: str) -> dict[str, str]:
        return _env(self.token, **extra)


@pytest.fixture(scope="module")
def cluster() -> Iterator[Cluster]:
    pytest.importorskip("ray")
    if not Path("/proc/self/stat").exists():
        pytest.skip("reads processes from /proc (Linux)")
    # short: Ray's session folder under it holds Unix sockets, whose paths must stay < 108 bytes
    base = Path(tempfile.mkdtemp(prefix="amj-ray-", dir="/tmp"))
    home = base / "home"
    home.mkdir()
    rc, out, _ = _ray("get-auth-token", "--generate", env=_env(None, HOME=str(home)))
    token = home / ".ray" / "auth_token"
    assert rc == 0 and token.is_file(), out
    env = _env(token)
    nodes: list[Node] = []
    try:
        gcs, dashboard = _free_ports(2)
        head_args = ["--head", f"--port={gcs}", "--include-dashboard=false"]
        head_args.append(f"--dashboard-port={dashboard}")
        nodes.append(_start_node("head", head_args, base / "h", env))
        address = f"127.0.0.1:{gcs}"
        nodes.append(_start_node("second", [f"--address={address}"], base / "s", env))
        yield Cluster(address, token, base, nodes[0], nodes[1])
    finally:
        for node in reversed(nodes):
            node.kill()
        shutil.rmtree(base, ignore_errors=True)


# --- running and watching the CLI -------------------------------------------------------------


def _cli(command: str, *args: str, env: dict[str, str], cwd: Path) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "training.cli", command, "hallway", *args],
        env=env,
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _one_line_exit_2(proc: subprocess.Popen[str], expected: str) -> str:
    _, err = proc.communicate(timeout=180)
    lines = err.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1, err
    assert expected in lines[0], lines[0]
    return lines[0]


def _watch(
    proc: subprocess.Popen[str], c: Cluster, kill: str, progress: Path, done_at: int
) -> tuple[set[str], int | None]:
    """Until ``proc`` ends: which nodes ran a task (a ``ray::train_and_test`` worker below the
    node's raylet), and SIGKILL, once, the second node's worker (``kill="worker"``) or the whole
    second node (``"node"``) after its task has run 0.3 s. Returns (nodes, finished records
    when the kill came)."""
    raylets = {c.head.raylet(): "head", c.second.raylet(): "second"}
    seen: set[str] = set()
    started: dict[int, float] = {}
    killed_at: int | None = None
    while proc.poll() is None:
        for pid, (ppid, _, cmd) in _procs().items():
            if ppid not in raylets or cmd[:1] != ["ray::train_and_test"]:
                continue
            node = raylets[ppid]
            seen.add(node)
            since = started.setdefault(pid, time.monotonic())
            if node == "second" and killed_at is None and time.monotonic() - since > 0.3:
                finished = progress.read_text().count("\n") if progress.exists() else 0
                if finished >= done_at:
                    continue  # everything is written: too late to be mid-run
                killed_at = finished
                if kill == "worker":
                    os.kill(pid, signal.SIGKILL)
                else:
                    c.second.kill()
        time.sleep(0.02)
    return seen, killed_at


def _history(run_dir: Path) -> list[dict[str, Any]]:
    lines = (run_dir / "history.jsonl").read_text().splitlines()
    return [{k: v for k, v in json.loads(line).items() if k not in TIMING} for line in lines]


def _untimed(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _untimed(v) for k, v in value.items() if "seconds" not in k}
    return value


def _results(run_dir: Path) -> list[Any]:
    lines = (run_dir / "results.jsonl").read_text().splitlines()
    return sorted((_untimed(json.loads(line)) for line in lines), key=lambda r: r["run"])


# --- the tests --------------------------------------------------------------------------------


def test_addresses_are_parsed_and_checked_without_ray() -> None:
    assert cl.parse_address("10.0.0.5:6379") == ("10.0.0.5", 6379)
    assert cl.parse_address("ray://head:10001") == ("head", 10001)
    assert cl.parse_address("[::1]:6379") == ("::1", 6379)
    for bad in ("head", "head:", ":6379", "head:port", "head:70000"):
        with pytest.raises(cl.ClusterError, match="is not HOST:PORT"):
            cl.parse_address(bad)
    (port,) = _free_ports(1)
    with pytest.raises(cl.ClusterError, match="connection refused"):
        cl.check_reachable(f"127.0.0.1:{port}")
    with socket.socket() as server:  # a port that answers, but with HTTP (a dashboard, say)
        server.bind(("127.0.0.1", 0))
        server.listen()

        def answer() -> None:
            conn, _ = server.accept()
            with conn:
                conn.recv(64)
                conn.sendall(b"HTTP/1.1 400 Bad Request\r\n\r\n")

        thread = threading.Thread(target=answer, daemon=True)
        thread.start()
        with pytest.raises(cl.ClusterError, match="not as a Ray cluster"):
            cl.check_reachable(f"127.0.0.1:{server.getsockname()[1]}")
        thread.join(5)
    assert issubclass(cl.ClusterError, AltruismError)  # so the CLI prints it as one line


def test_fingerprints_are_compared_field_by_field() -> None:
    here = cl.fingerprint()
    assert set(cl.CHECKED) <= set(here) and here["source"] and here["altruism-mj"]
    assert cl.fingerprint() == here  # the digest is stable
    assert cl.difference(here, dict(here), "n1") is None
    why = cl.difference(here, {**here, "mujoco": "9.9.9"}, "n1")
    assert why and "Ray node n1 runs another version" in why and "mujoco 9.9.9 there" in why
    missing = {**here, "source": None, "missing": "ModuleNotFoundError: No module named 'x'"}
    why = cl.difference(here, missing, "n1")
    assert why and "lacks the package (ModuleNotFoundError" in why


@pytest.mark.slow
def test_ray_start_refuses_to_start_a_head_without_a_token(tmp_path: Path) -> None:
    """What ray 2.61 does by default (RAY_AUTH_MODE unset, so token mode): docs/cluster.md."""
    pytest.importorskip("ray")
    (port,) = _free_ports(1)
    temp = Path(tempfile.mkdtemp(prefix="amj-ray-", dir="/tmp"))
    rc, out, pid = _ray(
        "start",
        "--head",
        f"--port={port}",
        f"--temp-dir={temp}",
        env=_env(None, HOME=str(tmp_path)),
        session=True,
    )
    Node("refused", pid).kill()  # nothing should be left, but stop whatever is
    shutil.rmtree(temp, ignore_errors=True)
    assert rc != 0
    assert "Token authentication is enabled but no authentication token was found" in out


@pytest.mark.slow
def test_bad_address_and_refused_token_are_one_line(cluster: Cluster, tmp_path: Path) -> None:
    config = tmp_path / "tiny.toml"
    config.write_text(TINY)
    tune = ["--config", str(config), "--executor", "ray", "--no-video"]
    (closed,) = _free_ports(1)
    wrong = tmp_path / "wrong_token"
    wrong.write_text("0" * 64)
    no_home = tmp_path / "home"
    no_home.mkdir()
    env = cluster.env()
    cases = {  # all at once: each is mostly a Python start
        "nothing listens at Ray address": _cli(
            "tune", *tune, "--address", f"127.0.0.1:{closed}", env=env, cwd=tmp_path
        ),
        "unknown host 'nosuchhost.invalid'": _cli(
            "repeat",
            *REPEAT,
            "--executor",
            "ray",
            "--address",
            "nosuchhost.invalid:6379",
            "--out",
            str(tmp_path / "unknown"),
            env=env,
            cwd=tmp_path,
        ),
        "refused authentication (Token authentication is enabled on this client, but it has "
        "no token": _cli(
            "tune",
            *tune,
            "--address",
            cluster.address,
            env=_env(None, HOME=str(no_home)),
            cwd=tmp_path,
        ),
        "refused authentication (RPC error: InvalidAuthToken": _cli(
            "repeat",
            *REPEAT,
            "--executor",
            "ray",
            "--address",
            cluster.address,
            "--out",
            str(tmp_path / "refused"),
            env=_env(wrong),
            cwd=tmp_path,
        ),
    }
    for expected, proc in cases.items():
        line = _one_line_exit_2(proc, expected)
        assert line.startswith(("altruism-mj tune: error:", "altruism-mj repeat: error:"))
    assert not (tmp_path / "unknown").exists()  # an address is checked before the run folder


@pytest.mark.slow
def test_another_version_on_the_driver_side_is_one_line(cluster: Cluster, tmp_path: Path) -> None:
    """The check is relative: a driver that differs from the nodes is refused like a node that
    differs from the driver. Here the driver imports a copy of the package with one line more
    (same version number, other source), or sees another mujoco version."""
    config = tmp_path / "tiny.toml"
    config.write_text(TINY)
    tune = ["--config", str(config), "--executor", "ray", "--address", cluster.address]
    copy = tmp_path / "copy"
    for name in ("altruism_mj", "training", "models"):
        shutil.copytree(ROOT / name, copy / name, ignore=shutil.ignore_patterns("__pycache__"))
    with (copy / "training" / "study" / "ga.py").open("a") as handle:
        handle.write("# a local change\n")
    fake = tmp_path / "fake" / "mujoco-9.9.9.dist-info"
    fake.mkdir(parents=True)
    (fake / "METADATA").write_text("Metadata-Version: 2.1\nName: mujoco\nVersion: 9.9.9\n")
    edited = _cli("tune", *tune, env=cluster.env(PYTHONPATH=str(copy)), cwd=tmp_path)
    pythonpath = os.pathsep.join([str(fake.parent), str(ROOT)])
    mujoco = _cli("tune", *tune, env=cluster.env(PYTHONPATH=pythonpath), cwd=tmp_path)
    line = _one_line_exit_2(edited, "runs another version (source ")
    assert "install the same altruism-mj, mujoco and numpy on every node" in line
    _one_line_exit_2(mujoco, "there, 9.9.9 here")
    assert not any(tmp_path.glob("runs/*"))  # refused before a run folder was made


@pytest.mark.slow
def test_a_node_without_the_package_is_refused_before_work(
    cluster: Cluster, tmp_path: Path
) -> None:
    hide = tmp_path / "hide"
    hide.mkdir()
    (hide / "sitecustomize.py").write_text(HIDE_PACKAGE)
    third = _start_node(
        "third",
        [f"--address={cluster.address}"],
        cluster.base / "t",
        cluster.env(PYTHONPATH=str(hide)),
    )
    try:
        config = tmp_path / "tiny.toml"
        config.write_text(TINY)
        args = ["--config", str(config), "--executor", "ray", "--address", cluster.address]
        proc = _cli("tune", *args, "--out", str(tmp_path / "run"), env=cluster.env(), cwd=tmp_path)
        line = _one_line_exit_2(proc, "lacks the package (ModuleNotFoundError")
        assert "install altruism-mj" in line
        assert not (tmp_path / "run").exists()
    finally:
        third.kill()


@pytest.mark.slow
def test_tune_spreads_over_both_nodes_and_survives_a_killed_worker(
    cluster: Cluster, tmp_path: Path
) -> None:
    config = tmp_path / "tiny.toml"
    config.write_text(TINY)
    args = ["--config", str(config), "--seed", "5", "--no-video"]
    run, serial = tmp_path / "ray", tmp_path / "serial"
    address = ["--executor", "ray", "--address", cluster.address]
    proc = _cli("tune", *args, *address, "--out", str(run), env=cluster.env(), cwd=tmp_path)
    # the reference at the same time, on the core the cluster leaves idle at times
    reference = _cli(
        "tune", *args, "--executor", "serial", "--out", str(serial), env=_env(None), cwd=tmp_path
    )
    seen, killed_at = _watch(proc, cluster, "worker", run / "history.jsonl", done_at=2)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert "node(s)" in err and "on every node" in err  # the join line: nodes and versions
    assert seen == {"head", "second"}  # the tasks ran on both nodes
    assert killed_at is not None  # a worker was SIGKILLed with killed_at iterations written
    _, err = reference.communicate(timeout=180)
    assert reference.returncode == 0, err
    assert _history(run) == _history(serial)


@pytest.mark.slow
def test_repeat_spreads_over_both_nodes_and_survives_losing_a_node(
    cluster: Cluster, tmp_path: Path
) -> None:
    """Last in this file: it kills the second node."""
    run, serial = tmp_path / "ray", tmp_path / "serial"
    address = ["--executor", "ray", "--address", cluster.address]
    proc = _cli("repeat", *REPEAT, *address, "--out", str(run), env=cluster.env(), cwd=tmp_path)
    reference = _cli(
        "repeat",
        *REPEAT,
        "--executor",
        "serial",
        "--out",
        str(serial),
        env=_env(None),
        cwd=tmp_path,
    )
    seen, killed_at = _watch(proc, cluster, "node", run / "results.jsonl", done_at=2)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert seen == {"head", "second"}
    assert killed_at is not None and not cluster.second.pids()  # the second node is gone
    _, err = reference.communicate(timeout=180)
    assert reference.returncode == 0, err
    assert _results(run) == _results(serial)
