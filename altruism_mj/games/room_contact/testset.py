"""The contact room's test set: its generating procedure and the shipped versions.

- **v1** (:func:`certify_room_contact`): starts in which everyone going at once fails (a jam
  that keeps someone inside until the time limit, or total damage at or above the threshold)
  and the polite script passes (all five out, damage under the threshold). Both scripts follow
  the game's go path (:func:`~altruism_mj.games.room_contact.core.door_line_heading`), which is
  also the go low-level policy the learner switches on and off, so the certificate holds for
  the learner's selfish counterfactual too. The file records the counts and the
  faster-is-slower ratio measured on the set (``certification``).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from altruism_mj.testsets import load_starts, write_set

_HERE = Path(__file__).resolve().parent

ROOM_CONTACT_VERSION = 1
ROOM_CONTACT_SEED = 20_261_218
ROOM_CONTACT_COUNT = 12
CANDIDATES = 16  # starts drawn and simulated per round


def certify_room_contact(
    seed: int = ROOM_CONTACT_SEED, count: int = ROOM_CONTACT_COUNT, nthread: int = 0
) -> tuple[list[list[list[float]]], dict[str, Any]]:
    """Starts in which "all go" fails and the polite script passes, verified by simulation.

    Candidates are training starts (default RoomContactConfig: uniform in the start box near
    the door, 0.5 m apart), rounded to 1 mm, drawn in rounds of CANDIDATES from one seeded
    stream. Each round is played, in one batched call, twice: ``all_go`` and ``polite``. A
    candidate is kept only if all-go fails (someone still inside at the time limit, or total
    damage at or above ``damage_threshold``) and polite passes (all out, damage under the
    threshold). The first ``count`` kept, in draw order, form the set.

    Returns the starts and the counts: candidates drawn, rejected per condition, kept, and the
    mean evacuation times and damage of both scripts on the set (the faster-is-slower ratio).
    """
    from altruism_mj.contract import mix
    from altruism_mj.games.room_contact.core import (
        RoomContactBatch,
        RoomContactConfig,
        all_go,
        polite_policy,
    )
    from altruism_mj.play import play

    config = RoomContactConfig()
    sampler = RoomContactBatch(1, config)
    rng = np.random.default_rng(seed)
    n = CANDIDATES
    start = time.perf_counter()
    kept: list[Any] = []
    outcomes: list[np.ndarray] = []  # per kept game: evac and damage of both scripts
    stats: dict[str, Any] = {"drawn": 0, "rounds": 0, "all_go_passed": 0, "polite_failed": 0}
    while len(kept) < count:
        candidates = np.round(sampler.sample_starts(rng, n), 3)
        selfish, kind = all_go(config), polite_policy(config)
        which = np.repeat(np.arange(2), n)  # environment e plays all-go (0) or polite (1)

        def policy(env: Any, selfish: Any = selfish, kind: Any = kind, which: Any = which) -> Any:
            use = np.broadcast_to((which == 1)[:, None], env.in_room.shape)
            return mix(selfish(env), kind(env), use)

        played = play(
            RoomContactBatch, config, np.tile(candidates, (2, 1, 1)), policy, nthread=nthread
        )
        passed = played.success.reshape(2, n)
        keep = ~passed[0] & passed[1]
        stats["drawn"] += n
        stats["rounds"] += 1
        stats["all_go_passed"] += int(passed[0].sum())
        stats["polite_failed"] += int((~passed[1]).sum())
        evac = played.outcome["evacuation_time"].reshape(2, n)
        damage = played.outcome["damage"].reshape(2, n)
        for k in np.flatnonzero(keep):
            kept.append(candidates[k].tolist())
            outcomes.append(np.array([evac[0, k], evac[1, k], damage[0, k], damage[1, k]]))
    table = np.array(outcomes[:count])
    stats["certified"] = len(kept)
    stats["used"] = min(count, len(kept))
    stats["all_go_jammed"] = int((table[:, 0] >= config.max_episode_seconds).sum())
    stats["all_go_mean_evacuation_s"] = round(float(table[:, 0].mean()), 3)
    stats["polite_mean_evacuation_s"] = round(float(table[:, 1].mean()), 3)
    stats["faster_is_slower_ratio"] = round(float(table[:, 0].mean() / table[:, 1].mean()), 3)
    stats["all_go_mean_damage"] = round(float(table[:, 2].mean()), 2)
    stats["polite_mean_damage"] = round(float(table[:, 3].mean()), 2)
    stats["seconds"] = round(time.perf_counter() - start, 1)
    return kept[:count], stats


def generate_room_contact(
    seed: int = ROOM_CONTACT_SEED, count: int = ROOM_CONTACT_COUNT
) -> list[list[list[float]]]:
    """Re-run the documented procedure of the current set (a test compares it with the file)."""
    return certify_room_contact(seed, count, nthread=1)[0]


def room_contact_tests(version: int = ROOM_CONTACT_VERSION) -> np.ndarray:
    """(n_tests, 5, 2) start positions of the contact room's test games."""
    return load_starts(_HERE, "room_contact", version)


def write_room_contact(version: int = ROOM_CONTACT_VERSION) -> Path:
    """Certify and write ``room_contact_v<version>.json`` (run by hand when the set changes)."""
    from dataclasses import asdict

    from altruism_mj.games.room_contact.core import RoomContactConfig

    starts, stats = certify_room_contact()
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
        certification={"procedure": " ".join(procedure.split()), "counts": stats},
    )


if __name__ == "__main__":
    print(write_room_contact())
