"""Env-steps/s of the vector API against the batch-of-one PettingZoo env (issue 20).

For each game: one PettingZoo env (one game, random actions, reset when an episode ends), then
SuperSuit's tutorial path (``pettingzoo_env_to_vec_env_v1`` + ``concat_vec_envs_v1`` with N
copies, gymnasium base class) and ``envs.make_vector`` (N games in one MuJoCo batch, on one
MuJoCo thread and on all cores), at each N. An env-step is one control step of one game (all its
agents act), so the numbers compare with VMAS's env-steps/s (shared/DESIGN.md). Random actions
are drawn before the clock starts; episode ends and resets are inside the timing, at the games'
default episode lengths. Prints a Markdown table; ``--json`` writes the numbers.

    python benchmarks/vector_env.py --seconds 3 --json benchmarks/results/vector_env.json
"""

from __future__ import annotations

import argparse
import json
import os
import platform
from typing import Any

import numpy as np

from altruism_mj import envs
from training.bench.timing import time_calls

POOL = 32  # pre-drawn random action batches, cycled


def pettingzoo_rate(name: str, seconds: float) -> float:
    """Env-steps/s of one batch-of-one ParallelEnv, resetting when an episode ends."""
    env = envs.make(name)
    env.reset(seed=0)
    agents = env.possible_agents
    space = env.action_space(agents[0])
    space.seed(0)
    pool = [{a: space.sample() for a in agents} for _ in range(POOL)]

    def step(k: int) -> None:
        if not env.agents:
            env.reset()
        env.step(pool[k % POOL])

    calls, elapsed = time_calls(step, seconds)
    return calls / elapsed


def supersuit_rate(name: str, copies: int, seconds: float) -> float:
    """Env-steps/s of SuperSuit's concatenation of ``copies`` PettingZoo envs."""
    import supersuit as ss

    markov = ss.pettingzoo_env_to_vec_env_v1(envs.make(name))
    vec = ss.concat_vec_envs_v1(markov, copies, num_cpus=0, base_class="gymnasium")
    vec.reset(seed=0)
    space = vec.action_space
    space.seed(0)
    pool = [np.stack([space.sample() for _ in range(vec.num_envs)]) for _ in range(POOL)]
    calls, elapsed = time_calls(lambda k: vec.step(pool[k % POOL]), seconds)
    return calls * copies / elapsed


def vector_rate(name: str, games: int, seconds: float, nthread: int) -> float:
    """Env-steps/s of ``envs.make_vector(name, games)`` (every game steps in every call)."""
    vec = envs.make_vector(name, games, nthread=nthread)
    vec.reset(seed=0)
    vec.action_space.seed(0)
    pool = [vec.action_space.sample() for _ in range(POOL)]
    calls, elapsed = time_calls(lambda k: vec.step(pool[k % POOL]), seconds)
    return calls * games / elapsed


def bench(names: list[str], sizes: list[int], seconds: float, supersuit_max: int) -> dict[str, Any]:
    cores = os.cpu_count() or 1
    report: dict[str, Any] = {
        "machine": {
            "cores": cores,
            "platform": platform.platform(),
            "python": platform.python_version(),
            "load_average_before": os.getloadavg(),
        },
        "settings": {"seconds": seconds, "sizes": sizes, "supersuit_max": supersuit_max},
        "games": {},
    }
    for name in names:
        row: dict[str, Any] = {"pettingzoo": pettingzoo_rate(name, seconds), "sizes": {}}
        for n in sizes:
            cell = {
                "vector_1_thread": vector_rate(name, n, seconds, nthread=1),
                "vector_all_cores": vector_rate(name, n, seconds, nthread=0),
                "supersuit": supersuit_rate(name, n, seconds) if n <= supersuit_max else None,
            }
            row["sizes"][str(n)] = cell
            print(f"{name} N={n}: " + ", ".join(f"{k} {_k(v)}" for k, v in cell.items()))
        report["games"][name] = row
    report["machine"]["load_average_after"] = os.getloadavg()
    return report


def _k(rate: float | None) -> str:
    if rate is None:
        return "-"
    return f"{rate / 1e3:.1f} k" if rate >= 1e3 else f"{rate:.0f}"


def table(report: dict[str, Any]) -> str:
    """Markdown: per game and N, the vector API (1 thread, all cores), SuperSuit, and the
    batch-of-one env's rate with the vector API's speed-up over it."""
    cores = report["machine"]["cores"]
    lines = [
        f"| game | N | vector, 1 thread | vector, {cores} threads | SuperSuit, N copies "
        "| PettingZoo env (N = 1) | vector / PettingZoo |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for name, row in report["games"].items():
        base = row["pettingzoo"]
        for n, cell in row["sizes"].items():
            best = max(cell["vector_1_thread"], cell["vector_all_cores"])
            lines.append(
                f"| {name} | {n} | {_k(cell['vector_1_thread'])} | "
                f"{_k(cell['vector_all_cores'])} | {_k(cell['supersuit'])} | {_k(base)} | "
                f"{best / base:.1f}x |"
            )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--games", nargs="+", default=None, help="env ids (default: all)")
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 8, 64, 512])
    parser.add_argument("--seconds", type=float, default=3.0, help="per measurement")
    parser.add_argument(
        "--supersuit-max", type=int, default=64, help="largest N run through SuperSuit"
    )
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    names = args.games or envs.registered()
    report = bench(names, args.sizes, args.seconds, args.supersuit_max)
    print()
    print(table(report))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=2)
            f.write("\n")


if __name__ == "__main__":
    main()
