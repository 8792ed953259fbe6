"""Certify the contact room's test set against the go LLP that training uses (v2), and say for
which experiments a shipped set is certified.

The benchmark's procedure (:func:`altruism_mj.games.room_contact.testset.certify_room_contact`)
keeps a start only if all-go fails and polite passes along the game's scripted go path *and*
along the learned go LLP; this module hands it the learned LLP as the table the file records
(``go_llp``, the room's format: :func:`training.games.room.certify.llps_table`), checked to steer
bit for bit as the learning side's LLP, so the benchmark replays the procedure from the file.

``python -m training.games.room_contact.certify [--config quick] [--write] [--version 2]``.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from altruism_mj.games.room_contact import DOOR, RoomContactConfig
from altruism_mj.games.room_contact import testset as contact_testset
from altruism_mj.games.room_contact.testset import (
    ROOM_CONTACT_VERSIONS,
    certify_room_contact,
    recorded_certification,
    recorded_go,
    recorded_llp,
    write_room_contact,
)
from altruism_mj.testsets import testset_path
from training.games.room.certify import certify_main, llps_table, same_llp, steers_alike
from training.games.room_contact import learning

QUICK = "configs/room_contact/quick.toml"
_SETS = Path(contact_testset.__file__).resolve().parent


def llp_table(exp: learning.RoomContactExperiment) -> dict[str, Any]:
    """The experiment's learned go LLP as the JSON table the test-set file records: the
    room's table, and the mirror axis when it was learned on the folded room."""
    table = llps_table(learning.low_level_policies(exp))
    return table | {"mirror_x": float(DOOR[0]) if exp.learner.llp.mirror else None}


def llp_record(exp: learning.RoomContactExperiment) -> dict[str, Any]:
    """What the file records of the learned go LLP: its table, the LLP settings and the
    physics it was trained in."""
    table = llp_table(exp)
    llp = learning.llp_steer(learning.low_level_policies(exp), exp.learner.llp.mirror)
    if not steers_alike(recorded_go(table), llp):
        raise RuntimeError("the recorded LLP table does not reproduce the LLP's headings exactly")
    return {"go_llp": table} | learning.llp_provenance(exp)


def certify(exp: learning.RoomContactExperiment) -> tuple[list[Any], dict[str, Any]]:
    """Run the certification on both go paths, the learned one as recorded; starts, counts."""
    table = llp_record(exp)["go_llp"]
    return certify_room_contact(go=recorded_go(table), nthread=exp.train.threads)


def write(exp: learning.RoomContactExperiment, version: int = 2) -> Path:
    """Certify and write ``room_contact_v<version>.json``; refuses to overwrite another set."""
    path = testset_path(_SETS, "room_contact", version)
    record = llp_record(exp)
    if path.is_file():
        old = json.loads(path.read_text())
        if old["certification"].get("go_llp", {}).get("sha256") != record["go_llp"]["sha256"]:
            raise RuntimeError(f"{path} exists for another LLP; cut a new version instead")
    return write_room_contact(version, record)


def certified(exp: learning.RoomContactExperiment, version: int | None = None) -> bool:
    """Whether test set ``version`` (default the experiment's) was certified for this
    experiment: the default game, and its go path among those the set was certified on (v1:
    the scripted path; v2: the scripted path and the learned LLP recorded in the file, which
    ``go = "recorded"`` steers by and ``go = "learned"`` matches only where training it gives
    the recorded weights)."""
    version = exp.test_version if version is None else version
    if exp.game != RoomContactConfig() or version not in ROOM_CONTACT_VERSIONS:
        return False
    if exp.learner.llp.go == "scripted":
        return True
    recorded = recorded_llp(version)
    if recorded is None:
        return False
    if exp.learner.llp.go == "recorded":
        return not learning.recorded_differences(exp, recorded_certification(version))
    table = llp_table(exp)
    return recorded.get("mirror_x") == table["mirror_x"] and same_llp(recorded, table)


def main(argv: list[str] | None = None) -> None:
    from training.games import floor
    from training.games.room_contact import LEARNING

    def counts(exp: learning.RoomContactExperiment) -> tuple[int, dict[str, Any]]:
        starts, found = certify(exp)
        return len(starts), found

    def floors(exp: learning.RoomContactExperiment, version: int) -> list[dict[str, Any]]:
        zero = np.zeros((1, learning.make_grid(exp).n_rules))  # type: ignore[arg-type]
        return [floor(LEARNING, replace(exp, test_version=v), zero) for v in ROOM_CONTACT_VERSIONS]

    description = (__doc__ or "").splitlines()[0]
    certify_main(argv, description, learning.RoomContactExperiment, QUICK, write, counts, floors)


if __name__ == "__main__":
    main()
