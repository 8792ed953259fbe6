"""Certify the room's test set against the go LLP that training uses, and measure the floor.

The room's test games must each need somebody to wait *for the policies actually used*. The
learned "go" LLP does not follow the straight path the benchmark's scripts drive, so the set is
certified with it (:func:`certify`, which runs the benchmark's documented procedure
:func:`altruism_mj.games.room.testset.certify_room` with this LLP as the go path) and the LLP's
weights are recorded in the file, so the benchmark can replay the procedure without importing
``training``.

What happens when the LLP changes (another config, robot or LLP setting, or a change to LLP
training): the shipped set is certified for one LLP only, that of the shipped configs
(``configs/room/quick.toml`` and ``paper.toml`` share it). For any other experiment
:func:`certified_for` is False and the summary reports the **floor** (:func:`floor`: the test
games an untrained learner, HLP output 0 everywhere = all go on the learned LLP, passes) next
to the fitness; a fitness is read against its floor, and only results with the same test-set
version are compared. When the shipped configs' LLP itself changes, re-run this module with
``--write --version N+1`` to cut a new version (never rewrite a shipped one).

``python -m training.games.room.certify [--config quick] [--write] [--version 2]``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from altruism_mj.games.room import testset as room_testset
from altruism_mj.games.room.testset import (
    ROOM_COUNT,
    ROOM_SEED,
    Steer,
    certify_room,
    recorded_steer,
    write_room_v2,
)
from altruism_mj.testsets import testset_path
from training.games.room import learning
from training.learners.hierarchical import LowLevelPolicies

QUICK = "configs/room/quick.toml"
_SETS = Path(room_testset.__file__).resolve().parent


#: how far a recorded LLP weight may be from the experiment's and still be the same LLP
LLP_TOLERANCE = 1e-9


def llp_table(exp: learning.RoomExperiment) -> dict[str, Any]:
    """The experiment's go LLP as the JSON table the test-set file records (``go_llp``)."""
    return llps_table(learning.low_level_policies(exp))


def llps_table(llps: LowLevelPolicies, which: int = learning.GO_LLP) -> dict[str, Any]:
    """LLP ``which`` of ``llps`` as a ``go_llp`` table (any game's heading LLP over (x, y))."""
    grid = llps.grid
    actor = [float(v) for v in llps.actor[which]]
    centre = float(llps.centre[which])
    table: dict[str, Any] = {
        "ranges": [[float(a), float(b)] for a, b in zip(grid.lo, grid.hi, strict=True)],
        "mfs": [int(k) for k in grid.counts],
        "centre": centre,
        "actor": actor,
    }
    table["sha256"] = _digest(table)
    return table


def _digest(table: dict[str, Any]) -> str:
    keep = {k: table[k] for k in ("ranges", "mfs", "centre", "actor")}
    return hashlib.sha256(json.dumps(keep, sort_keys=True).encode()).hexdigest()[:20]


def llp_steer(exp: learning.RoomExperiment) -> Steer:
    """The learned go path exactly as training and evaluation steer it."""
    llps = learning.low_level_policies(exp)

    def steer(xy: np.ndarray) -> np.ndarray:
        which = np.full(xy.shape[:-1], learning.GO_LLP, dtype=np.int64)
        return llps.heading(which, xy)

    return steer


def same_headings(exp: learning.RoomExperiment, table: dict[str, Any], n: int = 200_000) -> bool:
    """Whether the recorded table steers bit for bit as the learning side's LLP, on ``n``
    seeded points over and around the room (the clipped shoulders included)."""
    return steers_alike(recorded_steer(table), llp_steer(exp), n)


def steers_alike(a: Steer, b: Steer, n: int = 200_000) -> bool:
    """Whether two go paths give bit-identical headings on ``n`` seeded points over and around
    the room (the clipped shoulders included)."""
    xy = np.random.default_rng(0).uniform(-1.0, 12.0, size=(n // 5, 5, 2))
    return bool(np.array_equal(a(xy), b(xy)))


def certify(
    exp: learning.RoomExperiment, seed: int = ROOM_SEED, count: int = ROOM_COUNT
) -> tuple[list[list[list[float]]], dict[str, Any]]:
    """Run the certification with the experiment's go LLP; the starts and the record to write.

    The record holds the LLP table, what it was made from (the LLP settings and the game's
    physics) and the counts: candidates drawn, rejected per condition, kept, seconds.
    """
    table = llp_table(exp)
    if not same_headings(exp, table):
        raise RuntimeError("the recorded LLP table does not reproduce the LLP's headings exactly")
    starts, stats = certify_room(llp_steer(exp), seed, count, nthread=exp.train.threads)
    game = exp.game
    record = {
        "go_llp": table,
        "llp_settings": {k: v for k, v in asdict(exp.learner.llp).items() if k != "cache"},
        "game": {
            k: getattr(game, k)
            for k in ("timestep", "control_period", "max_episode_seconds", "door_width", "speed")
        }
        | {"robot": game.robot},
        "counts": stats,
    }
    return starts, record


def write(exp: learning.RoomExperiment, version: int = 2) -> Path:
    """Certify and write ``room_v<version>.json``; refuses to overwrite a different set."""
    path = testset_path(_SETS, "room", version)
    starts, record = certify(exp)
    if path.is_file():
        old = json.loads(path.read_text())
        if old["starts"] != starts:
            raise RuntimeError(f"{path} exists with other games; cut a new version instead")
    return write_room_v2(starts, record, version=version)


def certified_for(exp: learning.RoomExperiment, version: int | None = None) -> bool:
    """Whether test set ``version`` (default the experiment's) was certified with this
    experiment's go LLP (v1 was certified on the straight path only)."""
    version = exp.test_version if version is None else version
    path = testset_path(_SETS, "room", version)
    recorded = json.loads(path.read_text()).get("certification", {}).get("go_llp")
    return recorded is not None and same_llp(recorded, llp_table(exp))


def same_llp(recorded: dict[str, Any], table: dict[str, Any]) -> bool:
    """Whether a recorded ``go_llp`` table is the LLP of ``table`` (:func:`llps_table`)."""
    if recorded["sha256"] == table["sha256"]:
        return True
    # The LLP's training sums in an order that can differ between CPUs and numpy builds, so
    # the same procedure can give weights that differ in the last bits (seen: 5.6e-15 between
    # the machine that certified v2 and a fresh one). The certificate is for the procedure's
    # LLP: same grid, same centre, weights equal to LLP_TOLERANCE.
    return (
        recorded["ranges"] == table["ranges"]
        and recorded["mfs"] == table["mfs"]
        and recorded["centre"] == table["centre"]
        and bool(np.allclose(recorded["actor"], table["actor"], rtol=0.0, atol=LLP_TOLERANCE))
    )


@dataclass(frozen=True)
class Floor:
    """Test games passed by an untrained learner (HLP output 0 everywhere: all go on the LLP)."""

    test_version: int
    n_tests: int
    passed: int
    certified: bool  # the set was certified with this experiment's LLP (then passed is 0)

    @property
    def fraction(self) -> float:
        return self.passed / self.n_tests

    def to_dict(self) -> dict[str, Any]:
        return {
            "test_version": self.test_version,
            "n_tests": self.n_tests,
            "passed": self.passed,
            "fraction": self.fraction,
            "certified_for_this_llp": self.certified,
        }


def floor(exp: learning.RoomExperiment, version: int | None = None) -> Floor:
    """The floor of ``exp`` on test set ``version`` (default its own), by the public
    ``evaluate(exp, actor)`` with a zero HLP actor: one batched play of the test games."""
    exp = exp if version is None else replace(exp, test_version=version)
    zero = np.zeros((1, learning.make_grid(exp).n_rules))
    passed = np.asarray(learning.evaluate(exp, zero).passed)
    return Floor(exp.test_version, passed.shape[-1], int(passed.sum()), certified_for(exp))


def certify_main(
    argv: list[str] | None,
    description: str,
    experiment: type,
    quick: str,
    write: Callable[[Any, int], Path],
    counts: Callable[[Any], tuple[int, dict[str, Any]]],
    floors: Callable[[Any, int], list[dict[str, Any]]],
) -> None:
    """``python -m training.games.<room game>.certify [--config] [--set] [--write] [--version]``:
    certify (and with ``--write`` write) a test set, then print the floors; shared by the
    room's and the contact room's certification."""
    from training.config import load_experiment

    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--config", default=quick)
    parser.add_argument("--set", action="append", default=[], help="config override a.b=v")
    parser.add_argument("--write", action="store_true", help="write the set's JSON file")
    parser.add_argument("--version", type=int, default=2)
    args = parser.parse_args(argv)
    exp: Any = load_experiment(experiment, args.config, args.set)
    start = time.perf_counter()
    if args.write:
        path = write(exp, args.version)
        written = json.loads(path.read_text())["certification"]["counts"]
        print(f"wrote {path}: {json.dumps(written)}")
    else:
        games, found = counts(exp)
        print(json.dumps(found), f"{games} games")
    for record in floors(exp, args.version):
        print(json.dumps(record))
    print(f"{time.perf_counter() - start:.1f} s")


def main(argv: list[str] | None = None) -> None:
    def counts(exp: learning.RoomExperiment) -> tuple[int, dict[str, Any]]:
        starts, record = certify(exp)
        return len(starts), record["counts"]

    def floors(exp: learning.RoomExperiment, version: int) -> list[dict[str, Any]]:
        return [floor(exp, v).to_dict() for v in (1, version)]

    certify_main(
        argv, __doc__.splitlines()[0], learning.RoomExperiment, QUICK, write, counts, floors
    )


if __name__ == "__main__":
    main()
