"""The contact room's test set: its generating procedure and the shipped versions.

- **v1** (:func:`certify_room_contact` on the scripted go path only): starts in which everyone
  going at once fails (a jam that keeps someone inside until the time limit, or total damage at
  or above the threshold) and the polite script passes (all five out, damage under the
  threshold), both along the game's go path
  (:func:`~altruism_mj.games.room_contact.core.door_line_heading`). Certified for the scripts
  and for a learner whose go LLP is that path (``learner.llp.go = "scripted"``).
- **v2** (the default): the same procedure on two go paths, the scripted one and the learned go
  LLP that training uses (the FACL heading LLP trained on the wheeled robot in this scene): a
  candidate is kept only if all-go fails and polite passes on *both*. The LLP is the learning
  side's (``training/games/room_contact/certify.py`` runs the certification and writes the
  file); its weights are recorded in the file (``go_llp``), so the benchmark replays the
  procedure from the file alone (:func:`recorded_go`) and never imports ``training``.

Each file records the counts and the faster-is-slower ratio measured on the set
(``certification.counts``; v2 also per path, ``_llp`` for the learned one).
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from altruism_mj.games.room.testset import Steer, recorded_steer
from altruism_mj.testsets import load_starts, testset_path, write_set

_HERE = Path(__file__).resolve().parent

ROOM_CONTACT_VERSION = 2
ROOM_CONTACT_VERSIONS = (1, 2)
ROOM_CONTACT_SEED = 20_261_218
ROOM_CONTACT_COUNT = 12
CANDIDATES = 16  # starts drawn and simulated per round


def certify_room_contact(
    seed: int = ROOM_CONTACT_SEED,
    count: int = ROOM_CONTACT_COUNT,
    nthread: int = 0,
    go: Steer | None = None,
) -> tuple[list[list[list[float]]], dict[str, Any]]:
    """Starts in which "all go" fails and the polite script passes, verified by simulation.

    Candidates are training starts (default RoomContactConfig: uniform in the start box near
    the door, 0.5 m apart), rounded to 1 mm, drawn in rounds of CANDIDATES from one seeded
    stream. Each round is played, in one batched call, ``all_go`` and ``polite`` along the
    game's go path and, when a learned go LLP ``go`` is given (v2), both again along ``go``. A
    candidate is kept only if all-go fails on every path (someone still inside at the time
    limit, or total damage at or above ``damage_threshold``) and polite passes on every path
    (all out, damage under the threshold). The first ``count`` kept, in draw order, form the
    set.

    Returns the starts and the counts: candidates drawn, rejected per condition, kept, and the
    mean evacuation times and damage of both scripts on the set (the faster-is-slower ratio),
    per path (the learned path's keys end in ``_llp``).
    """
    from altruism_mj.contract import mix
    from altruism_mj.games.room import go_along, polite
    from altruism_mj.games.room_contact.core import RoomContactBatch, RoomContactConfig, steer
    from altruism_mj.play import play

    config = RoomContactConfig()
    sampler = RoomContactBatch(1, config)
    rng = np.random.default_rng(seed)
    n = CANDIDATES
    paths = {"": steer(config)} | ({} if go is None else {"_llp": go})
    ways = 2 * len(paths)  # way 2p: all-go on path p, 2p + 1: polite on it
    which = np.repeat(np.arange(ways), n)  # environment e plays way e // n
    start = time.perf_counter()
    kept: list[Any] = []
    outcomes: list[np.ndarray] = []  # per kept game and way: evacuation time and damage
    stats: dict[str, Any] = {"drawn": 0, "rounds": 0}
    for p in paths:
        stats |= {f"all_go{p}_passed": 0, f"polite{p}_failed": 0}
    while len(kept) < count:
        candidates = np.round(sampler.sample_starts(rng, n), 3)
        policies = [
            policy
            for path in paths.values()
            for policy in (go_along(path), polite(config.polite_distance, steer=path))
        ]

        def policy(env: Any, policies: list = policies) -> Any:
            action = policies[0](env)
            for k in range(1, ways):
                use = np.broadcast_to((which == k)[:, None], env.in_room.shape)
                action = mix(action, policies[k](env), use)
            return action

        played = play(
            RoomContactBatch, config, np.tile(candidates, (ways, 1, 1)), policy, nthread=nthread
        )
        passed = played.success.reshape(ways, n)
        keep = ~passed[0::2].any(axis=0) & passed[1::2].all(axis=0)
        stats["drawn"] += n
        stats["rounds"] += 1
        for k, p in enumerate(paths):
            stats[f"all_go{p}_passed"] += int(passed[2 * k].sum())
            stats[f"polite{p}_failed"] += int((~passed[2 * k + 1]).sum())
        evac = played.outcome["evacuation_time"].reshape(ways, n)
        damage = played.outcome["damage"].reshape(ways, n)
        for c in np.flatnonzero(keep):
            kept.append(candidates[c].tolist())
            outcomes.append(np.stack([evac[:, c], damage[:, c]]))
    table = np.array(outcomes[:count])  # (count, 2: evacuation, damage, ways)
    stats["certified"] = len(kept)
    stats["used"] = min(count, len(kept))
    for k, p in enumerate(paths):
        evac_go, evac_polite = table[:, 0, 2 * k], table[:, 0, 2 * k + 1]
        stats[f"all_go{p}_jammed"] = int((evac_go >= config.max_episode_seconds).sum())
        stats[f"all_go{p}_mean_evacuation_s"] = round(float(evac_go.mean()), 3)
        stats[f"polite{p}_mean_evacuation_s"] = round(float(evac_polite.mean()), 3)
        stats[f"faster_is_slower_ratio{p}"] = round(float(evac_go.mean() / evac_polite.mean()), 3)
        stats[f"all_go{p}_mean_damage"] = round(float(table[:, 1, 2 * k].mean()), 2)
        stats[f"polite{p}_mean_damage"] = round(float(table[:, 1, 2 * k + 1].mean()), 2)
    stats["seconds"] = round(time.perf_counter() - start, 1)
    return kept[:count], stats


def recorded_go(table: Mapping[str, Any]) -> Steer:
    """The go path of a recorded go LLP table: the room's
    :func:`~altruism_mj.games.room.testset.recorded_steer`, mirrored about ``mirror_x`` when
    the LLP was learned on the folded room (``learner.llp.mirror``)."""
    from altruism_mj.games.room_contact.core import mirrored

    go = recorded_steer(table)
    axis = table.get("mirror_x")
    return go if axis is None else mirrored(go, float(axis))


def recorded_certification(version: int = ROOM_CONTACT_VERSION) -> dict[str, Any]:
    """The ``certification`` record of a shipped version: the procedure and the counts, and
    for v2 the learned go LLP (``go_llp``), the LLP settings and the physics it was trained in."""
    data = json.loads(testset_path(_HERE, "room_contact", version).read_text())
    return data.get("certification", {})


def recorded_llp(version: int = ROOM_CONTACT_VERSION) -> dict[str, Any] | None:
    """The go LLP table a version was certified with (``go_llp``), or None (v1: none)."""
    return recorded_certification(version).get("go_llp")


def generate_room_contact(
    seed: int = ROOM_CONTACT_SEED,
    count: int = ROOM_CONTACT_COUNT,
    version: int = ROOM_CONTACT_VERSION,
) -> list[list[list[float]]]:
    """Re-run the documented procedure of ``version`` (a test compares it with the file); v2
    replays it with the go LLP recorded in the shipped file."""
    if version not in ROOM_CONTACT_VERSIONS:
        raise ValueError(f"room_contact test set v{version} does not exist")
    table = recorded_llp(version)
    go = None if table is None else recorded_go(table)
    return certify_room_contact(seed, count, nthread=1, go=go)[0]


def room_contact_tests(version: int = ROOM_CONTACT_VERSION) -> np.ndarray:
    """(n_tests, 5, 2) start positions of the contact room's test games."""
    return load_starts(_HERE, "room_contact", version)


def write_room_contact(
    version: int = ROOM_CONTACT_VERSION, record: Mapping[str, Any] | None = None
) -> Path:
    """Certify and write ``room_contact_v<version>.json`` (run by hand when the set changes);
    ``record`` holds the learned go LLP (``go_llp``, certified along with the scripted path)
    and what it was made from, None for the scripted path alone (v1)."""
    from dataclasses import asdict

    from altruism_mj.games.room_contact.core import RoomContactConfig

    record = dict(record or {})
    go = recorded_go(record["go_llp"]) if "go_llp" in record else None
    starts, stats = certify_room_contact(go=go)
    procedure = (certify_room_contact.__doc__ or "").split("Returns")[0]
    layout = {k: v for k, v in asdict(RoomContactConfig()).items()}
    return write_set(
        _HERE,
        "room_contact",
        version,
        ROOM_CONTACT_SEED,
        procedure,
        starts,
        layout=layout,
        certification={"procedure": " ".join(procedure.split()), **record, "counts": stats},
    )


if __name__ == "__main__":  # v1's procedure and counts, written nowhere (shipped sets stay)
    print(certify_room_contact()[1])
