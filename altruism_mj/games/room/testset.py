"""The room test set: its generating procedures and the shipped versions.

- **v1** (:func:`generate_room_v1`): starts in which "all go" crashes on the *straight* path to
  the door. Certified for the benchmark's scripts only: a learned "go" LLP curves, and with it
  16 of the 55 games pass with nobody waiting (an untrained HLP's fitness is 0.29, not 0).
- **v2** (:func:`certify_room`, the default): every game needs somebody to wait, for the
  scripts *and* for the learned go LLP that training uses. A candidate is kept only if "all go"
  crashes and the waiting script ``polite`` passes, each both on the straight path and on the
  LLP's path. The LLP is the learning side's (``training/games/room/certify.py`` runs the
  certification and writes the file); its weights are recorded in the file (``go_llp``), so
  the benchmark replays the procedure from the file alone (:func:`recorded_steer`) and never
  imports ``training``.

When the LLP changes (another config, robot or LLP setting), v2 is not certified for it: the
summary then reports the *floor* (the test games an untrained learner passes) next to the
fitness (``training.games.room.certify.floor``); a new shipped default LLP gets a new version.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from altruism_mj.testsets import load_starts, testset_path, write_set

_HERE = Path(__file__).resolve().parent

ROOM_VERSION = 2
ROOM_VERSIONS = (1, 2)
ROOM_SEED = 20_260_605
ROOM_COUNT = 55
ROOM_CANDIDATES = 64  # starts drawn and simulated per round

Steer = Callable[[np.ndarray], np.ndarray]  # xy (n, 5, 2) -> heading (n, 5)


def generate_room_v1(seed: int = ROOM_SEED, count: int = ROOM_COUNT) -> list[list[list[float]]]:
    """Starts (r0 ... r4) x (x, y) in which the all-go policy crashes, verified by simulation.

    Candidates are training starts (uniform in the room, at least 5 m from the door, no
    overlaps; default RoomConfig), rounded to 1 mm, drawn in rounds of ROOM_CANDIDATES from one
    seeded stream. Each round is played with every robot driving straight for the door without
    waiting (``altruism_mj.games.room.all_go``, batched); a candidate is kept only if at least
    two robots crash, so in every test game somebody has to wait. The first ``count`` kept, in
    draw order, form the set.
    """
    from altruism_mj.games.room import RoomBatch, RoomConfig, all_go
    from altruism_mj.play import play

    config = RoomConfig()
    sampler = RoomBatch(1, config)
    rng = np.random.default_rng(seed)
    starts: list[list[list[float]]] = []
    while len(starts) < count:
        candidates = np.round(sampler.sample_starts(rng, ROOM_CANDIDATES), 3)
        played = play(RoomBatch, config, candidates, all_go, nthread=1)
        crashed = (played.outcome["crash_step"] >= 0).any(axis=1)
        starts.extend(c.tolist() for c in candidates[crashed])
    return starts[:count]


def recorded_steer(table: Mapping[str, Any]) -> Steer:
    """The heading of a recorded go LLP (a fuzzy grid over (x, y), ``go_llp`` in the file).

    The arithmetic is that of the learning side's ``FuzzyGrid.fire`` and
    ``LowLevelPolicies.heading``, operation for operation, so the headings are bit-identical
    (``training/games/room/certify.py`` checks it): triangular MFs evenly spaced over each range,
    inputs clipped, the 4 firing rules' weights mixed by their strengths, the result clipped to
    +-pi around the recorded centre.
    """
    lo = np.array([r[0] for r in table["ranges"]], dtype=np.float64)
    hi = np.array([r[1] for r in table["ranges"]], dtype=np.float64)
    counts = np.array(table["mfs"], dtype=np.int64)
    actor = np.array(table["actor"], dtype=np.float64)
    centre = float(table["centre"])
    n_inputs = len(lo)
    strides = np.cumprod(np.r_[counts[1:], 1][::-1])[::-1].astype(np.int64)
    bits = ((np.arange(2**n_inputs)[:, None] >> np.arange(n_inputs)) & 1).astype(bool)
    scale = (counts - 1) / (hi - lo)
    offsets = (bits * strides).sum(axis=1)
    top = counts - 2
    columns = np.ascontiguousarray((np.arange(n_inputs) + n_inputs * bits).T)

    def steer(xy: np.ndarray) -> np.ndarray:
        shape = xy.shape[:-1]
        t = np.maximum(xy.reshape(-1, 2), lo)
        np.minimum(t, hi, out=t)
        t -= lo
        t *= scale
        lower = np.minimum(t.astype(np.int64), top)
        upper = t - lower
        index = (lower @ strides)[..., None] + offsets
        factors = np.concatenate((1.0 - upper, upper), axis=-1)
        strength = np.multiply.reduce(factors.take(columns, axis=-1), axis=-2)
        u = np.add.reduce(actor[index] * strength, axis=1)
        np.maximum(u, -np.pi, out=u)
        np.minimum(u, np.pi, out=u)
        u += centre
        return u.reshape(shape)

    return steer


def certify_room(
    go: Steer,
    seed: int = ROOM_SEED,
    count: int = ROOM_COUNT,
    nthread: int = 0,
) -> tuple[list[list[list[float]]], dict[str, Any]]:
    """Starts in which every robot going at once crashes and waiting passes, on both paths.

    Candidates are training starts (default RoomConfig: uniform in the room, at least 5 m from
    the door, 0.6 m apart, 0.3 m from the walls), rounded to 1 mm, drawn in rounds of
    ROOM_CANDIDATES from one seeded stream (the stream of v1). Each round is played, in one
    batched call, four ways: "all go" on the straight path (``all_go``) and on the go LLP's
    path ``go``, and the waiting script ``polite`` (go only if nobody ahead is within 1 m,
    re-decided every control step) on both paths. A candidate is kept only if both all-go games
    crash and both polite games pass (all five out, no crash). The first ``count`` kept, in draw
    order, form the set.

    Returns the starts and the counts: candidates drawn, rejected per condition (a candidate
    may fail several), ``certified`` (passed all four) and ``used`` (the first ``count``).
    """
    from altruism_mj.contract import mix
    from altruism_mj.games.room import RoomBatch, RoomConfig, all_go, go_along, polite
    from altruism_mj.play import play

    config = RoomConfig()
    sampler = RoomBatch(1, config)
    rng = np.random.default_rng(seed)
    n = ROOM_CANDIDATES
    ways = ("all_go_straight", "all_go_llp", "polite_straight", "polite_llp")
    which = np.repeat(np.arange(len(ways)), n)  # environment e plays way e // n
    start = time.perf_counter()
    kept: list[list[list[float]]] = []
    stats: dict[str, Any] = {"drawn": 0, "rounds": 0, **{f"failed_{w}": 0 for w in ways}}
    while len(kept) < count:
        candidates = np.round(sampler.sample_starts(rng, n), 3)
        policies = [all_go, go_along(go), polite(), polite(steer=go)]

        def policy(env: RoomBatch, policies: list = policies) -> Any:
            action = policies[0](env)
            for k in range(1, len(policies)):
                use = np.broadcast_to((which == k)[:, None], env.in_room.shape)
                action = mix(action, policies[k](env), use)
            return action

        played = play(
            RoomBatch, config, np.tile(candidates, (len(ways), 1, 1)), policy, nthread=nthread
        )
        crashed = (played.outcome["crash_step"] >= 0).any(axis=1).reshape(len(ways), n)
        passed = played.success.reshape(len(ways), n)
        good = np.stack([crashed[0], crashed[1], passed[2], passed[3]])
        for w, ok in zip(ways, good, strict=True):
            stats[f"failed_{w}"] += int((~ok).sum())
        stats["drawn"] += n
        stats["rounds"] += 1
        keep = good.all(axis=0)
        kept.extend(c.tolist() for c in candidates[keep])
    stats["certified"] = len(kept)
    stats["used"] = min(count, len(kept))
    stats["seconds"] = round(time.perf_counter() - start, 1)
    return kept[:count], stats


def _recorded(version: int) -> dict[str, Any]:
    return json.loads(testset_path(_HERE, "room", version).read_text())


def generate_room(
    seed: int = ROOM_SEED, count: int = ROOM_COUNT, version: int = ROOM_VERSION
) -> list[list[list[float]]]:
    """Re-run the documented procedure of ``version`` (a test compares it with the file).

    v2 replays the certification with the go LLP recorded in the shipped file.
    """
    if version == 1:
        return generate_room_v1(seed, count)
    if version == 2:
        table = _recorded(2)["certification"]["go_llp"]
        return certify_room(recorded_steer(table), seed, count, nthread=1)[0]
    raise ValueError(f"room test set v{version} does not exist (versions: {ROOM_VERSIONS})")


def room_tests(version: int = ROOM_VERSION) -> np.ndarray:
    """(n_tests, 5, 2) start positions of the room test games."""
    return load_starts(_HERE, "room", version)


def _layout() -> dict[str, float]:
    from altruism_mj.games.room import RoomConfig

    config = RoomConfig()
    return {
        "door_width": config.door_width,
        "speed": config.speed,
        "timestep": config.timestep,
        "control_period": config.control_period,
    }


def write_room() -> Path:
    """Regenerate the shipped v1 file (run by hand; v2 is written by the certification)."""
    return write_set(
        _HERE,
        "room",
        1,
        ROOM_SEED,
        generate_room_v1.__doc__ or "",
        generate_room_v1(),
        layout=_layout(),
    )


def write_room_v2(
    starts: list[list[list[float]]], certification: Mapping[str, Any], version: int = 2
) -> Path:
    """Write a certified set (``certification`` holds the go LLP, its key and the counts)."""
    procedure = (certify_room.__doc__ or "").split("Returns")[0]
    return write_set(
        _HERE,
        "room",
        version,
        ROOM_SEED,
        procedure,
        starts,
        layout=_layout(),
        certification={"procedure": " ".join(procedure.split()), **certification},
    )
