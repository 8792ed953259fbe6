"""``altruism-mj bench``: training throughput against the physics limit and a naive baseline.

For every registered game, in one run on one machine (issue 9), in physics steps per second:

- **physics limit** (:mod:`~training.bench.limit`): raw MuJoCo stepping of the game's bench
  scene (``bench_scene(config)``, declared by the game next to its core: same model, timestep
  and contacts, robots posed and driven by their registered driver), every simulation holding
  a constant control from a random training start: the faster of ``mujoco.batch.Batch`` and
  ``mujoco.rollout`` on all cores (``--workers`` threads), many steps per call;
- **training** (:mod:`~training.bench.workers`): the game's batched trainer
  (``GameLearning.train``), learning included, at the batch size its GA uses
  (``ga.members_per_batch`` of the quick config, or ``--batch``), on ``--workers`` processes
  at once (each one batch, one MuJoCo thread, as the GA's process executor runs them); the sum;
- **naive**: the straightforward first implementation in ``training.bench.naive.<game>`` (one
  environment at a time, dense over all K^n rules), on ``--workers`` processes at once; the sum;
- the ratios training / limit and training / naive, against the issue's targets (0.5 and 20);
- with ``--paired ROUNDS``, training / limit from windows adjacent in time on the same worker
  processes (:mod:`~training.bench.paired`): a limit window, a training, ..., a limit window;
  the median of the rounds' ratios, steadier than the one long training against the limit's
  best earlier window on a host whose speed swings;
- a **paper-scale projection** (:mod:`~training.bench.report`): the trainer measured again at
  the paper config's physics and batch, and the CPU-hours of the paper-scale GA (SPEC 2) at
  that throughput, with its wall time on 64 cores.

Every number comes from the same run, so ratios are like for like even on a shared machine; the
load average before and after is recorded with the machine. What a game lacks (bench scene,
naive baseline, paper config) is None and named under the table (:mod:`~training.bench.game`).
Configs are read from ``configs/<game>/quick.toml`` and ``paper.toml`` under the current
directory unless ``--config GAME=PATH`` / ``--paper-config GAME=PATH`` say otherwise; a game
without a quick config is benched at its experiment's defaults.
"""

from __future__ import annotations

from training.bench.command import bench_command, bench_one, run_bench
from training.bench.game import BenchGame, bench_game, read_experiment
from training.bench.limit import physics_limit
from training.bench.report import format_table, machine_info
from training.bench.workers import TrainSample, naive_throughput, training_throughput

__all__ = [
    "BenchGame",
    "TrainSample",
    "bench_command",
    "bench_game",
    "bench_one",
    "format_table",
    "machine_info",
    "naive_throughput",
    "physics_limit",
    "read_experiment",
    "run_bench",
    "training_throughput",
]
