"""The first-call cost of the compiled kernels, for the bench's report.

The kernels (:mod:`training.learners.kernels` and ``.episodes``, each game's ``rules`` module,
:mod:`altruism_mj.planar_commands`, :mod:`altruism_mj.batch_ids` and the games' fused control
steps, ``training.games.<game>.control``) are compiled by numba on their first call and cached
on disk (:mod:`altruism_mj.kernels`). Each figure is a fresh
interpreter importing them and calling each once: **cold**, on an empty cache folder (what the
first process on a new machine or venv pays), then **warm**, on the cache that run left (what
every later process pays: a training, a test worker, a GA worker).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from typing import Any

from altruism_mj.kernels import cache_dir

_PROBE = """
import json, time
start = time.perf_counter()
from training.learners import episodes, kernels
from altruism_mj.games.hallway import rules as hallway
from altruism_mj.games.room import rules as room
from altruism_mj.games.stag_hunt import rules as stag_hunt
from altruism_mj import batch_ids, planar_commands
from training.games.hallway import control as hallway_step
from training.games.room import control as room_step
from training.games.stag_hunt import control as stag_hunt_step
imported = time.perf_counter()
for module in (kernels, episodes, hallway, stag_hunt, room, planar_commands, batch_ids,
               hallway_step, stag_hunt_step, room_step):
    module.compile_all()
done = time.perf_counter()
print(json.dumps({"import_seconds": imported - start, "first_call_seconds": done - imported}))
"""


def _probe(folder: str) -> dict[str, float]:
    """One fresh interpreter's import and first calls with the numba cache in ``folder``."""
    env = {**os.environ, "NUMBA_CACHE_DIR": folder}
    out = subprocess.run(
        [sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, check=True
    )
    times = json.loads(out.stdout.strip().splitlines()[-1])
    times["seconds"] = times["import_seconds"] + times["first_call_seconds"]
    return times


def compile_times() -> dict[str, Any]:
    """Cold and warm first-call times of every kernel, in seconds (see the module docstring)."""
    with tempfile.TemporaryDirectory(prefix="numba-cold-") as folder:
        cold = _probe(folder)
        warm = _probe(folder)
    return {"cold": cold, "warm": warm, "cache_dir": str(cache_dir())}
