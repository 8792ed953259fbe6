"""The one seam through which parallel work runs: serial, local processes, or Ray.

An executor maps a module-level function over a list of argument tuples and returns the results
in input order. Which executor runs the work never changes a result: every task carries its own
seeds, and a run's result never depends on which runs share its batch, so callers may split work
by the worker count (:func:`batches`: one lockstep batch per worker, as large as memory allows).

A task that raises is retried (``retries`` times, default 2) and then fails the whole map with
:class:`TaskFailed`, which names the task (callers pass ``describe`` to name members and seeds).
A failure is never turned into a default result. On Ray, a task whose worker or node was lost
is resubmitted without counting as a failure (up to ``lost_retries`` times), and joining a
cluster checks the address, the token and every node's versions first
(:mod:`training.study.cluster`, docs/cluster.md).
"""

from __future__ import annotations

import itertools
import multiprocessing
import os
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from types import TracebackType
from typing import Any

from altruism_mj.errors import ConfigError
from training.study import cluster

Task = tuple[Any, ...]
OnDone = Callable[[int, Any], None]
Describe = Callable[[int, Task], str]

EXECUTORS = ("serial", "process", "ray")
DEFAULT_RETRIES = 2
DEFAULT_LOST_RETRIES = 5


def batches(n: int, workers: int, most: int) -> list[range]:
    """Cut ``n`` runs, in order, into as few contiguous batches as keep ``workers`` busy.

    That is ``workers`` batches (fewer when there are fewer runs), or more where a batch would
    exceed ``most`` runs (a memory bound: ``ga.members_per_batch``); their sizes differ by at
    most one. Bigger batches amortise a control step's fixed cost over more environments, and
    since every run carries its own seeds, the cut changes no result.
    """
    if n <= 0:
        return []
    count = min(n, max(workers, -(-n // max(most, 1))))
    size, extra = divmod(n, count)
    edges = [k * size + min(k, extra) for k in range(count + 1)]
    return [range(a, b) for a, b in itertools.pairwise(edges)]


class TaskFailed(RuntimeError):
    """A task kept raising after its retries; the message names it, the cause is chained."""


def _describe_default(index: int, args: Task) -> str:
    return f"task {index}"


class Executor:
    """Base: context manager plumbing and the retry/ordering contract of :meth:`map`."""

    kind = "base"

    def __init__(self, workers: int, retries: int = DEFAULT_RETRIES) -> None:
        self.workers = workers
        self.retries = retries

    def map(
        self,
        fn: Callable[..., Any],
        tasks: Sequence[Task],
        on_done: OnDone | None = None,
        describe: Describe | None = None,
    ) -> list[Any]:
        """``[fn(*t) for t in tasks]`` in input order; ``on_done(i, result)`` as each ends."""
        raise NotImplementedError

    def close(self, wait: bool = True) -> None:
        """Release workers (idempotent); ``wait=False`` abandons work in flight (on errors)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close(wait=exc is None)

    def _failed(
        self, index: int, task: Task, exc: BaseException, describe: Describe | None
    ) -> TaskFailed:
        name = (describe or _describe_default)(index, task)
        attempts = self.retries + 1
        return TaskFailed(
            f"{name} failed {attempts} time(s) on the {self.kind} executor: "
            f"{type(exc).__name__}: {exc}"
        )


class SerialExecutor(Executor):
    """In this process, one task after another: for debugging and for tests."""

    kind = "serial"

    def map(
        self,
        fn: Callable[..., Any],
        tasks: Sequence[Task],
        on_done: OnDone | None = None,
        describe: Describe | None = None,
    ) -> list[Any]:
        results = []
        for i, task in enumerate(tasks):
            for attempt in range(self.retries + 1):
                try:
                    result = fn(*task)
                    break
                except Exception as exc:
                    if attempt == self.retries:
                        raise self._failed(i, task, exc, describe) from exc
            results.append(result)
            if on_done is not None:
                on_done(i, result)
        return results


class ProcessExecutor(Executor):
    """A local process pool (``spawn`` start method: no inherited MuJoCo or thread state).

    The pool lives as long as the executor, so workers import the game once. A worker that dies
    (a segfault or the OOM killer) breaks the pool; it is rebuilt and the unfinished tasks are
    retried like tasks that raised.
    """

    kind = "process"

    def __init__(self, workers: int, retries: int = DEFAULT_RETRIES) -> None:
        super().__init__(workers, retries)
        self._context = multiprocessing.get_context("spawn")
        self._pool: ProcessPoolExecutor | None = None

    def _get_pool(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=self._context)
        return self._pool

    def map(
        self,
        fn: Callable[..., Any],
        tasks: Sequence[Task],
        on_done: OnDone | None = None,
        describe: Describe | None = None,
    ) -> list[Any]:
        results: list[Any] = [None] * len(tasks)
        failures = [0] * len(tasks)
        pending: dict[Future[Any], int] = {}
        todo = list(range(len(tasks)))
        while todo or pending:
            pool = self._get_pool()
            for i in todo:
                pending[pool.submit(fn, *tasks[i])] = i
            todo = []
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            broken = False
            for future in done:
                i = pending.pop(future)
                exc = future.exception()
                if exc is None:
                    results[i] = future.result()
                    if on_done is not None:
                        on_done(i, results[i])
                    continue
                broken |= isinstance(exc, BrokenProcessPool)
                failures[i] += 1
                if failures[i] > self.retries:
                    raise self._failed(i, tasks[i], exc, describe) from exc
                todo.append(i)
            if broken:  # every other in-flight task is lost with the pool: run them again
                todo.extend(pending.values())
                for i in pending.values():
                    failures[i] += 1
                pending.clear()
                self._pool.shutdown(wait=False, cancel_futures=True)  # type: ignore[union-attr]
                self._pool = None
            todo.sort()
        return results

    def close(self, wait: bool = True) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=wait, cancel_futures=True)
            self._pool = None


class RayExecutor(Executor):
    """Ray tasks, on a local instance or on a cluster joined with ``address``.

    Ray's own retries are off (``max_retries=0``) so that failures follow the same rule as the
    other executors: a task that raises is retried ``retries`` times. A task whose worker or
    node was lost (SIGKILL, the OOM killer, a node leaving) did nothing wrong; it is resubmitted
    up to ``lost_retries`` times, so a long GA survives losing nodes.

    Joining a cluster (``address``, or ``$RAY_ADDRESS``) goes through
    :mod:`training.study.cluster`: an unreachable address, a refused token and a node with
    another version of the package each end in one :class:`~training.study.cluster.ClusterError`
    before any task is sent, and nodes that join later are checked before the next map. Only a
    Ray instance (or connection) started here is shut down by :meth:`close`.
    """

    kind = "ray"

    def __init__(
        self,
        workers: int | None,
        address: str | None,
        retries: int = DEFAULT_RETRIES,
        lost_retries: int = DEFAULT_LOST_RETRIES,
    ) -> None:
        try:
            import ray
        except ImportError:
            raise ConfigError("ray is not installed: pip install 'altruism-mj[ray]'") from None
        self._ray = ray
        self._started = False
        self._nodes: cluster.NodeCheck | None = None
        self.lost_retries = lost_retries
        address = cluster.resolve_address(address)
        if not ray.is_initialized():
            if address is not None:
                cluster.connect(ray, address, _worker_env())
                self._started = True
                try:
                    self._nodes = cluster.NodeCheck(ray, address)
                    self._nodes.new()
                except BaseException:
                    self.close()
                    raise
                print(self._nodes.summary(), file=sys.stderr)
            else:  # "local": a private instance, even where `ray start` runs a cluster
                ray.init(
                    address="local",
                    num_cpus=workers or os.cpu_count() or 1,
                    include_dashboard=False,
                    log_to_driver=False,
                    runtime_env={"env_vars": {"PYTHONPATH": _pythonpath()}},
                )
                self._started = True
        total = int(ray.cluster_resources().get("CPU", 1))
        super().__init__(workers or total, retries)
        self._remote: dict[Callable[..., Any], Any] = {}

    def map(
        self,
        fn: Callable[..., Any],
        tasks: Sequence[Task],
        on_done: OnDone | None = None,
        describe: Describe | None = None,
    ) -> list[Any]:
        ray = self._ray
        if self._nodes is not None:
            self._nodes.new()  # nodes that joined since the last map, before they get work
        remote = self._remote.get(fn)
        if remote is None:
            remote = self._remote[fn] = ray.remote(max_retries=0, num_cpus=1)(fn)
        lost_kinds = cluster.lost_errors(ray)
        results: list[Any] = [None] * len(tasks)
        failures = [0] * len(tasks)
        lost = [0] * len(tasks)
        refs = {remote.remote(*task): i for i, task in enumerate(tasks)}
        while refs:
            done, _ = ray.wait(list(refs), num_returns=1)
            for ref in done:
                i = refs.pop(ref)
                try:
                    results[i] = ray.get(ref)
                except Exception as exc:
                    if isinstance(exc, lost_kinds) and lost[i] < self.lost_retries:
                        lost[i] += 1
                    else:
                        failures[i] += 1
                        if failures[i] > self.retries:
                            for other in refs:
                                ray.cancel(other)
                            cause = (
                                exc.cause if isinstance(exc, ray.exceptions.RayTaskError) else exc
                            )
                            raise self._failed(i, tasks[i], cause or exc, describe) from exc
                    refs[remote.remote(*tasks[i])] = i
                    continue
                if on_done is not None:
                    on_done(i, results[i])
        return results

    def close(self, wait: bool = True) -> None:
        if self._started:
            self._ray.shutdown()
            self._started = False


def _worker_env() -> dict[str, Any] | None:
    """What a cluster's workers need from this driver's environment: only the plugin list (the
    package itself is installed on every node; see docs/cluster.md)."""
    from altruism_mj.plugins import PLUGINS_VARIABLE

    plugins = os.environ.get(PLUGINS_VARIABLE)
    return {"env_vars": {PLUGINS_VARIABLE: plugins}} if plugins else None


def _pythonpath() -> str:
    """The driver's import path, so local Ray workers import this checkout's ``training``."""
    parts = [p for p in (os.getcwd(), *os.environ.get("PYTHONPATH", "").split(os.pathsep)) if p]
    import training

    root = os.path.dirname(os.path.dirname(os.path.abspath(training.__file__)))
    return os.pathsep.join(dict.fromkeys([root, *parts]))


def make_executor(
    kind: str,
    workers: int | None = None,
    address: str | None = None,
    retries: int = DEFAULT_RETRIES,
) -> Executor:
    """The executor ``kind``: ``serial``, ``process`` (default workers: all cores) or ``ray``."""
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers must be at least 1, got {workers}")
    if address is not None and kind != "ray":
        raise ConfigError(f"--address joins a Ray cluster; it needs --executor ray (got {kind})")
    if kind == "serial":
        return SerialExecutor(1, retries)
    if kind == "process":
        return ProcessExecutor(workers or os.cpu_count() or 1, retries)
    if kind == "ray":
        return RayExecutor(workers, address, retries)
    raise ConfigError(f"unknown executor '{kind}' (choose from {', '.join(EXECUTORS)})")


__all__ = [
    "EXECUTORS",
    "Executor",
    "ProcessExecutor",
    "RayExecutor",
    "SerialExecutor",
    "TaskFailed",
    "make_executor",
]
