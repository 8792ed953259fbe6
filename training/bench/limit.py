"""The physics limit: raw MuJoCo stepping of a game's bench scene, with nothing else in the loop.

Every simulation holds the constant control its scene drew from a training-like start; the
faster of ``mujoco.batch.Batch`` and ``mujoco.rollout`` on ``threads`` threads, 64 simulations
per thread, whole control periods of about 100 steps per call.

Both steppers measure the same states: the first ~100 steps from those starts. ``rollout``
starts every call from its initial states, so ``Batch`` writes its start rows back before each
call. (Until 2026-12-22 ``Batch`` ran on from call to call instead: its robots drifted into
the field's fences and walls, whose constraints and contacts cost about 1.6x per step, and it
read 1.5x below ``rollout`` on the stag hunt and the room. From the same states the two step
at the same rate, ``benchmarks/batch_vs_rollout.py``.)

Beside it, and not part of it: :func:`batch_per_control_period`, the same scene on a
one-thread ``Batch`` of the trainer's own size (its environments), one control period per
call, as a trainer must step (it changes the controls every period), one per worker process,
as the trainings run: the limit at the trainer's granularity, over the same ~100 steps from the
starts (the start rows are written back every ~100 steps).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from altruism_mj.bench_scene import BenchScene
from training.bench.timing import time_calls

#: the limit's simulations per thread
SIMS_PER_THREAD = 64


def _rate(call: Callable[[], Any], steps_per_call: int, seconds: float) -> float:
    """Steps per second of ``call`` over about ``seconds`` (after one warm-up call)."""
    calls, elapsed = time_calls(lambda _: call(), seconds, warmup=1, min_calls=1)
    return calls * steps_per_call / elapsed


def batch_window_rate(
    scene: BenchScene, n_envs: int, steps_per_call: int, seconds: float, seed: int
) -> float:
    """Physics steps per second of one one-thread ``Batch`` of ``n_envs`` simulations stepping
    ``steps_per_call`` steps per call over the limit's window (about 100 steps from the starts:
    the start rows are written back every ``100 // steps_per_call`` calls)."""
    import mujoco
    import mujoco.batch

    sims = mujoco.batch.Batch(scene.model, n_envs, nthread=1, persistent=True)
    sims.reset()
    scene.randomize(sims.bind("qpos"), sims.bind("ctrl"), np.random.default_rng(seed))
    sims.forward()
    start = sims.state.copy()
    calls_per_window = max(1, 100 // steps_per_call)
    calls = [0]

    def window_call() -> None:
        if calls[0] % calls_per_window == 0:
            sims.state[:] = start
        sims.step(None, steps_per_call)
        calls[0] += 1

    return _rate(window_call, n_envs * steps_per_call, seconds)


def batch_per_control_period(scene: BenchScene, n_envs: int, seconds: float, seed: int) -> float:
    """Physics steps per second of one one-thread ``Batch`` of ``n_envs`` simulations stepping
    one control period (``substeps``) per call: one training process's ceiling. The bench runs
    one per worker, each in its own process (:mod:`training.bench.workers`)."""
    return batch_window_rate(scene, n_envs, scene.substeps, seconds, seed)


def process_limit(scene: BenchScene, seconds: float, seed: int) -> float:
    """The limit's ``Batch`` measured in one process on one thread: 64 simulations, whole
    control periods of about 100 steps a call. The paired bench (:mod:`training.bench.paired`)
    runs one in each worker process, between that worker's trainings."""
    nstep = scene.substeps * max(1, 100 // scene.substeps)
    return batch_window_rate(scene, SIMS_PER_THREAD, nstep, seconds, seed)


def physics_limit(
    scene: BenchScene, seconds: float, threads: int, rounds: int = 4
) -> dict[str, Any]:
    """Raw stepping of ``scene`` on ``threads`` threads, by Batch and by rollout.

    The two methods alternate in ``rounds`` short windows and each keeps its best window: on a
    shared machine that is the estimate least disturbed by other work. (The training is
    measured as a mean over its whole run, so the ratio errs against the trainer.)
    """
    import mujoco
    import mujoco.batch
    from mujoco import rollout

    model, substeps, randomize = scene.model, scene.substeps, scene.randomize
    rng = np.random.default_rng(0)
    nsim = SIMS_PER_THREAD * threads
    nstep = substeps * max(1, 100 // substeps)  # whole control periods, about 100 steps a call

    sims = mujoco.batch.Batch(model, nsim, nthread=threads, persistent=True)
    sims.reset()
    randomize(sims.bind("qpos"), sims.bind("ctrl"), rng)
    sims.forward()
    start = sims.state.copy()

    def batch_call() -> None:
        sims.state[:] = start  # rollout's states: the first nstep steps from the starts
        sims.step(None, nstep)

    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    data = mujoco.MjData(model)
    qpos, ctrl = np.tile(model.qpos0, (nsim, 1)), np.zeros((nsim, model.nu))
    randomize(qpos, ctrl, rng)
    state = np.empty((nsim, mujoco.mj_stateSize(model, spec)))
    for i in range(nsim):  # set-up, once: rollout takes full states, computed one by one
        mujoco.mj_resetData(model, data)
        data.qpos[:] = qpos[i]
        mujoco.mj_forward(model, data)
        mujoco.mj_getState(model, data, state[i], spec)
    control = np.repeat(ctrl[:, None, :], nstep, axis=1)
    datas = [mujoco.MjData(model) for _ in range(threads)]

    window = seconds / (2 * rounds)
    results = {"batch": 0.0, "rollout": 0.0}
    with rollout.Rollout(nthread=threads) as runner:
        for _ in range(rounds):
            rate = _rate(batch_call, nsim * nstep, window)
            results["batch"] = max(results["batch"], rate)
            rate = _rate(lambda: runner.rollout(model, datas, state, control), nsim * nstep, window)
            results["rollout"] = max(results["rollout"], rate)
    best = max(results, key=lambda k: results[k])
    return {"steps_per_s": results[best], "method": best, "by_method": results, "nsim": nsim}
