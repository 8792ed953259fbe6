"""MuJoCo's two batched steppers on each game's bench scene, at a trainer's size and call length.

Why: the bench's physics limit is the faster of ``mujoco.batch.Batch`` and ``mujoco.rollout``,
while the trainers step through ``Batch``, one control period per call (they change the
controls every period). If ``rollout`` steps a scene faster than ``Batch`` does, that gap caps
training / limit whatever the trainer does. This script measures it on one thread, in CPU
seconds, the steppers interleaved over ``--rounds`` rounds (median reported). Every call but
the last kind steps the same states, one control period from the same training-like starts
(``rollout`` starts each call from its initial states, so the ``Batch`` rows are written back
before each call):

- ``batch_step``: ``Batch.step(None, substeps)`` (what the trainers call);
- ``batch_rollout``: ``Batch.rollout(substeps)`` recording qpos (what the contact room calls);
- ``rollout``: ``mujoco.rollout.Rollout(nthread=0).rollout`` with one MjData, from full
  physics states, recording the states (what the limit may use);
- ``batch_step_chained``: ``Batch.step`` running on from call to call, as this script measured
  until 2026-12-22: the robots drift into the fences and walls, whose constraints and contacts
  make a step dearer, which read as ``Batch`` being slower than ``rollout``.

It also checks that ``Batch.step`` and ``mujoco.rollout`` reach the same states bit for bit
after one control period from the same starts (they run the same ``mj_step``).

    python benchmarks/batch_vs_rollout.py --json out.json
    python benchmarks/batch_vs_rollout.py --games room --envs 32 --rounds 5
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Callable
from typing import Any

import mujoco
import mujoco.batch
import numpy as np
from mujoco import rollout

from training.bench.game import bench_game, read_experiment

#: environments a trainer steps at the quick GA's batch: 4 runs, x 8 games for the hierarchical
DEFAULT_ENVS = {"hallway": 4, "stag_hunt": 32, "room": 32}


def cpu_rate(call: Callable[[], Any], steps_per_call: int, seconds: float) -> float:
    """Physics steps per CPU second of ``call`` over about ``seconds`` (after a warm-up)."""
    call()
    calls, started = 0, time.process_time()
    while time.process_time() - started < seconds:
        call()
        calls += 1
    return calls * steps_per_call / (time.process_time() - started)


def measure(game: str, n_envs: int, rounds: int, seconds: float) -> dict[str, Any]:
    bench = bench_game(game)
    exp, _ = read_experiment(bench, "quick")
    scene = bench.scene(exp.game)
    model, nstep = scene.model, scene.substeps
    qpos, ctrl = np.tile(model.qpos0, (n_envs, 1)), np.zeros((n_envs, model.nu))
    scene.randomize(qpos, ctrl, np.random.default_rng(0))

    def new_batch() -> mujoco.batch.Batch:
        sims = mujoco.batch.Batch(model, n_envs, nthread=1, persistent=True)
        sims.reset()
        sims.bind("qpos")[:] = qpos
        sims.bind("ctrl")[:] = ctrl
        sims.forward()
        return sims

    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    data = mujoco.MjData(model)
    state = np.empty((n_envs, mujoco.mj_stateSize(model, spec)))
    for i in range(n_envs):  # set-up, once
        mujoco.mj_resetData(model, data)
        data.qpos[:], data.ctrl[:] = qpos[i], ctrl[i]
        mujoco.mj_forward(model, data)
        mujoco.mj_getState(model, data, state[i], spec)
    control = np.repeat(ctrl[:, None, :], nstep, axis=1)
    stepping, recording, chained = new_batch(), new_batch(), new_batch()
    start = stepping.state.copy()
    record = {"qpos": np.empty((n_envs, nstep, model.nq))}
    runner = rollout.Rollout(nthread=0)

    def from_start(sims: mujoco.batch.Batch, call: Callable[[], Any]) -> Callable[[], Any]:
        def restarted() -> Any:
            sims.state[:] = start
            return call()

        return restarted

    calls = {
        "batch_step": from_start(stepping, lambda: stepping.step(None, nstep)),
        "batch_rollout": from_start(recording, lambda: recording.rollout(nstep, out=record)),
        "rollout": lambda: runner.rollout(model, data, state, control),
        "batch_step_chained": lambda: chained.step(None, nstep),
    }
    rates: dict[str, list[float]] = {name: [] for name in calls}
    for _ in range(rounds):
        for name, call in calls.items():
            rates[name].append(cpu_rate(call, n_envs * nstep, seconds))

    # identity: one control period each way from the same starts. (Chaining calls would not
    # compare: rollout's initial states carry no solver warm start, a Batch row does.)
    sims = new_batch()
    sims.step(None, nstep)
    out, _ = runner.rollout(model, data, state, control)
    full = np.empty_like(state)
    for i in range(n_envs):
        mujoco.mj_getState(model, sims.get_data(i), full[i], spec)
    median = {name: statistics.median(r) for name, r in rates.items()}
    return {
        "game": game,
        "envs": n_envs,
        "substeps": nstep,
        "steps_per_cpu_s": median,
        "rounds": rates,
        "rollout_over_batch_step": median["rollout"] / median["batch_step"],
        "batch_step_over_chained": median["batch_step"] / median["batch_step_chained"],
        "identical": bool(np.array_equal(full, out[:, -1])),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--games", nargs="+", default=list(DEFAULT_ENVS))
    parser.add_argument("--envs", type=int, help="simulations per call (default: the trainer's)")
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--seconds", type=float, default=1.0, help="CPU seconds per timing")
    parser.add_argument("--json", help="also write the results here")
    args = parser.parse_args()
    results = {"mujoco": mujoco.__version__, "games": {}}
    for game in args.games:
        n_envs = args.envs or DEFAULT_ENVS.get(game, 32)
        row = measure(game, n_envs, args.rounds, args.seconds)
        results["games"][game] = row
        rates = ", ".join(f"{k} {v / 1e3:.0f} k" for k, v in row["steps_per_cpu_s"].items())
        print(
            f"{game}: {n_envs} sims x {row['substeps']} steps a call: {rates} steps/CPU-s; "
            f"rollout / Batch.step {row['rollout_over_batch_step']:.2f}; "
            f"Batch.step from the starts / chained {row['batch_step_over_chained']:.2f}; "
            f"same states: {row['identical']}",
            flush=True,
        )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
