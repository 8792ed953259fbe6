"""Where the batched cores level off at large N: physics alone against the whole core step.

For each game and N (one ``mujoco.batch.Batch`` of N simulations) and each MuJoCo thread count:

- **physics**: ``BatchedSim.step()`` of every simulation (the control period's substeps,
  nothing else), as microseconds per physics step per simulation;
- **core**: the game's ``step`` with random actions (rules, rewards, observations included),
  resetting ended games, as env-steps/s (one env-step = one control step of one game);
- the share of a core step that is the physics, and MuJoCo's memory per simulation (the
  ``MjData`` arena and buffer).

If the physics' microseconds per step stay flat in N, the core's env-steps/s can only level off
at 1 / (substeps x that cost) per thread: the limit is MuJoCo's own per-simulation work, not
Python. Run with the package's venv:

    python benchmarks/peers/cores_large_n.py --json out.json
"""

from __future__ import annotations

import argparse
import os
from typing import Any

import mujoco
import numpy as np
from vmas_side_by_side import write_json  # this folder's (torch is imported lazily)

from altruism_mj.games import game_spec
from training.bench.timing import time_calls


def measure(name: str, n: int, nthread: int, seconds: float, rounds: int) -> dict[str, Any]:
    """Physics alone and the whole core step of ``n`` games on ``nthread`` MuJoCo threads,
    alternated ``rounds`` times (the best of each kept: a loaded machine only slows)."""
    spec = game_spec(name)
    config = spec.config_type()
    env = spec.core(n, config, nthread=nthread)
    rng = np.random.default_rng(0)
    starts = env.sample_starts(rng, 4 * n)
    env.reset(np.arange(n), starts[:n])
    substeps = env.sim.substeps
    assert spec.random_action is not None
    pool = [spec.random_action(rng, env) for _ in range(8)]

    def step(k: int) -> None:
        out = env.step(pool[k % 8])
        ended = np.flatnonzero(out.terminated | out.truncated)
        if len(ended):
            env.reset(ended, starts[rng.integers(0, len(starts), len(ended))])

    physics, core = 0.0, 0.0  # env-steps/s
    for _ in range(rounds):
        calls, elapsed = time_calls(lambda k: env.sim.step(), seconds / rounds)
        physics = max(physics, calls * n / elapsed)
        calls, elapsed = time_calls(step, seconds / rounds)
        core = max(core, calls * n / elapsed)
    data = mujoco.MjData(env.sim.model)
    return {
        "physics_us_per_step": 1e6 / (physics * substeps),
        "physics_limit_env_steps_per_s": physics,
        "core_env_steps_per_s": core,
        "physics_share": core / physics,
        "substeps": substeps,
        "mjdata_bytes": int(data.narena + data.nbuffer),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--games", nargs="+", default=["hallway", "room"])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 8, 64, 512, 2048, 4096])
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--seconds", type=float, default=3.0, help="per cell, both parts")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    report: dict[str, Any] = {"load_average_before": os.getloadavg(), "games": {}}
    print("| game | N | threads | physics us/step | physics-only env-steps/s | core env-steps/s "
          "| physics share | MjData MB |")  # fmt: skip
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name in args.games:
        rows = report["games"].setdefault(name, {})
        for n in args.sizes:
            for nthread in args.threads:
                r = measure(name, n, nthread, args.seconds, args.rounds)
                rows[f"{n}x{nthread}"] = r
                print(
                    f"| {name} | {n} | {nthread} | {r['physics_us_per_step']:.2f} | "
                    f"{r['physics_limit_env_steps_per_s'] / 1e3:.1f} k | "
                    f"{r['core_env_steps_per_s'] / 1e3:.1f} k | {r['physics_share']:.2f} | "
                    f"{r['mjdata_bytes'] / 2**20:.2f} |",
                    flush=True,
                )
    report["load_average_after"] = os.getloadavg()
    if args.json:
        write_json(args.json, report)


if __name__ == "__main__":
    main()
