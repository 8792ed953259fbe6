"""Whether ``Batch.rollout`` can stand in for a near room's single physics steps, bit for bit.

Why: the room's near rooms step one physics step at a time, two Python-level calls each (the C
step and the crash judge), because a crash or an exit must be judged at the step it happens.
``Batch.rollout`` steps a whole period in one call and records a state after every step; if
its records are the single steps' states bit for bit, and stepping on from a record written
back reproduces them, a period could be one rollout, one judge over its records, and single
steps only for the rooms where something happened, from there. This checks both on each
game's bench scene (``altruism_mj/games/<game>/bench_scene.py``), after ``--warmup`` physics
steps so that robots have reached fences and each other (contacts, warm starts):

    python benchmarks/rollout_resume.py room room_contact stag_hunt [--sims 32] [--steps 10]

Prints, per game, four yes/no answers and the contacts in force at the end.
"""

from __future__ import annotations

import argparse

import mujoco
import mujoco.batch
import numpy as np

from training.bench.game import bench_game, read_experiment

STATE = mujoco.mjtState.mjSTATE_INTEGRATION  # what a Batch's state rows hold


def check(game: str, n: int, k_steps: int, warmup: int) -> str:
    """The four answers for one game's bench scene, as a line."""
    bench = bench_game(game)
    exp, _ = read_experiment(bench, "quick", None)
    assert bench.scene is not None, f"{game} has no bench scene"
    scene = bench.scene(exp.game)

    def fresh() -> mujoco.batch.Batch:
        sims = mujoco.batch.Batch(scene.model, n, nthread=1, persistent=True)
        sims.reset()
        scene.randomize(sims.bind("qpos"), sims.bind("ctrl"), np.random.default_rng(3))
        sims.forward()
        sims.step(None, warmup)
        return sims

    single = fresh()
    assert single.nstate == mujoco.mj_stateSize(scene.model, STATE)
    states = []
    for _ in range(k_steps):
        single.step(None, 1)
        states.append(single.state.copy())
    rolled = fresh()
    record = rolled.rollout(k_steps, record=[STATE])[STATE]  # (n, steps, nstate)
    records_equal = all(record[:, k].tobytes() == states[k].tobytes() for k in range(k_steps))
    end_equal = rolled.state.tobytes() == states[-1].tobytes()
    middle = k_steps // 2 - 1
    resumed = fresh()
    resumed.state[:] = record[:, middle]
    for _ in range(k_steps - middle - 1):
        resumed.step(None, 1)
    resume_equal = resumed.state.tobytes() == states[-1].tobytes()
    some = np.arange(1, n, 4)
    part = fresh().rollout(k_steps, record=[STATE], ids=some)[STATE]
    some_equal = all(part[:, k].tobytes() == states[k][some].tobytes() for k in range(k_steps))
    contacts = sum(single.get_data(i).ncon for i in range(n))
    return (
        f"{game}: records == single steps {records_equal}; state after == single steps "
        f"{end_equal}; resumed from record {middle} == single steps {resume_equal}; "
        f"some ids {some_equal}; contacts at the end in the {n}: {contacts}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("games", nargs="+")
    parser.add_argument("--sims", type=int, default=32)
    parser.add_argument("--steps", type=int, default=10, help="physics steps a period")
    parser.add_argument("--warmup", type=int, default=200, help="physics steps before")
    args = parser.parse_args()
    for game in args.games:
        print(check(game, args.sims, args.steps, args.warmup))


if __name__ == "__main__":
    main()
