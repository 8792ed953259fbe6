"""Env-steps/s of the project's batched cores against VMAS, interleaved in one run (issue 17).

Pairs: the room against VMAS ``passage`` (five robots through a gap, contacts on both sides),
the hallway against VMAS ``give_way`` (two agents that must let each other pass). For each N,
the pair's two sides run one after the other in the same process, our side first, then
VMAS, then the next N, so both see the same machine load. Both sides take random actions drawn
before the clock starts and run on one thread (``nthread=1`` for MuJoCo,
``torch.set_num_threads(1)``); ours resets every game that ended, inside the timing; VMAS's
random agents seldom finish, and its envs are not reset (a reset is a Python loop per env).

An env-step is one control step of one game (every agent acts). Simulated seconds per second
is env-steps/s times the control step: ours 0.1 s (hallway) and 0.2 s (room), VMAS's
``world.dt``: 0.1 s (passage) and 0.05 s (give_way). What is and is not comparable is in
``benchmarks/README.md``.

Needs the package and ``benchmarks/peers/requirements.txt`` in one venv (never the package's
own dependencies):

    python -m venv /work/venv-peers && /work/venv-peers/bin/pip install -e . \\
        -r benchmarks/peers/requirements.txt
    /work/venv-peers/bin/python benchmarks/peers/vmas_side_by_side.py --json out.json
"""

from __future__ import annotations

import argparse
import json
import os
import platform
from typing import Any

import numpy as np

from training.bench.timing import time_calls

POOL = 16  # pre-drawn random action batches, cycled
PAIRS = {"room": "passage", "hallway": "give_way"}


def ours(name: str, n: int, seconds: float) -> dict[str, float]:
    """The game's batched core (``GameSpec.core``) with random actions, one MuJoCo thread: a
    step, its observations, and a reset (fresh training starts) of every game that ended."""
    from altruism_mj.games import game_spec

    spec = game_spec(name)
    config = spec.config_type()
    env = spec.core(n, config, nthread=1)
    rng = np.random.default_rng(0)
    starts = env.sample_starts(rng, 4 * n)
    env.reset(np.arange(n), starts[:n])
    assert spec.random_action is not None
    pool = [spec.random_action(rng, env) for _ in range(POOL)]

    def step(k: int) -> None:  # VMAS's step returns observations too: so does this one
        out = env.step(pool[k % POOL])
        env.observations()
        ended = np.flatnonzero(out.terminated | out.truncated)
        if len(ended):
            env.reset(ended, starts[rng.integers(0, len(starts), len(ended))])

    calls, elapsed = time_calls(step, seconds)
    rate = calls * n / elapsed
    return {"env_steps_per_s": rate, "sim_seconds_per_s": rate * config.control_period}


def vmas(scenario: str, n: int, seconds: float) -> dict[str, float]:
    """The VMAS scenario with ``n`` envs on the CPU, one torch thread, random actions."""
    import torch
    import vmas as vm

    torch.set_num_threads(1)
    env = vm.make_env(scenario, num_envs=n, device="cpu", continuous_actions=True, seed=0)
    env.reset()
    torch.manual_seed(0)  # VMAS draws its random actions from torch's global generator
    pool = [[env.get_random_action(agent) for agent in env.agents] for _ in range(POOL)]

    def step(k: int) -> None:
        env.step(pool[k % POOL])

    calls, elapsed = time_calls(step, seconds)
    rate = calls * n / elapsed
    return {"env_steps_per_s": rate, "sim_seconds_per_s": rate * float(env.world.dt)}


def run(sizes: list[int], seconds: float) -> dict[str, Any]:
    import torch
    import vmas as vm

    report: dict[str, Any] = {
        "machine": {
            "cores": os.cpu_count(),
            "platform": platform.platform(),
            "python": platform.python_version(),
            "torch": torch.__version__,
            "vmas": vm.__version__,
            "load_average_before": os.getloadavg(),
        },
        "settings": {"seconds": seconds, "sizes": sizes, "threads": 1},
        "pairs": {f"{a}/{b}": {} for a, b in PAIRS.items()},
    }
    for n in sizes:  # interleaved: every pair's two sides at one N, then the next N
        for game, scenario in PAIRS.items():
            cell = {"ours": ours(game, n, seconds), "vmas": vmas(scenario, n, seconds)}
            cell["load_average"] = os.getloadavg()
            report["pairs"][f"{game}/{scenario}"][str(n)] = cell
            print(
                f"N={n} {game} {_k(cell['ours']['env_steps_per_s'])} | {scenario} "
                f"{_k(cell['vmas']['env_steps_per_s'])}  (load {cell['load_average'][0]:.1f})",
                flush=True,
            )
    report["machine"]["load_average_after"] = os.getloadavg()
    return report


def write_json(path: str, report: dict[str, Any]) -> None:
    with open(path, "w") as f:
        json.dump(report, f, indent=2)
        f.write("\n")


def _k(rate: float) -> str:
    return f"{rate / 1e3:.1f} k" if rate >= 1e3 else f"{rate:.0f}"


def table(report: dict[str, Any]) -> str:
    """Markdown: per N, env-steps/s and simulated seconds per second of both sides."""
    pairs = list(report["pairs"])
    head = " | ".join(f"{p.split('/')[0]} | VMAS `{p.split('/')[1]}`" for p in pairs)
    lines = [
        f"| N | {head} | sim s/s: " + " | ".join(p.replace("/", " / ") for p in pairs) + " |",
        "|---:|" + "---:|" * (2 * len(pairs) + len(pairs)),
    ]
    for n in report["settings"]["sizes"]:
        cells, sims = [], []
        for p in pairs:
            cell = report["pairs"][p][str(n)]
            ours_, theirs = cell["ours"], cell["vmas"]
            cells += [_k(ours_["env_steps_per_s"]), _k(theirs["env_steps_per_s"])]
            sims.append(f"{_k(ours_['sim_seconds_per_s'])} / {_k(theirs['sim_seconds_per_s'])}")
        lines.append(f"| {n} | " + " | ".join(cells + sims) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 8, 64, 512, 2048, 4096])
    parser.add_argument("--seconds", type=float, default=2.0, help="per measurement")
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    report = run(args.sizes, args.seconds)
    print()
    print(table(report))
    if args.json:
        write_json(args.json, report)


if __name__ == "__main__":
    main()
