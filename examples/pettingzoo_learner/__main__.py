"""Command line: ``python -m examples.pettingzoo_learner --env hallway --iterations 20``.

Prints the team return (summed over agents) per iteration, then the mean team return of the
starting and the learned parameters on ``--eval`` fixed starts; ``--out FILE.json`` or
``FILE.csv`` writes the history.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path
from typing import Any

from altruism_mj import envs
from examples.pettingzoo_learner import ARSConfig, TrainResult, env_kwarg, evaluate, train

#: Start seeds of the before/after evaluation, apart from any the learner draws in training.
EVAL_SEED = 1_000_000


def write_history(path: Path, result: TrainResult, summary: dict[str, Any]) -> None:
    """JSON: the summary with ``history``; CSV: one row per iteration."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".csv":
        with path.open("w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(["iteration", "mean_team_return"])
            writer.writerows(enumerate(result.history))
    else:
        path.write_text(json.dumps({**summary, "history": result.history}, indent=2) + "\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m examples.pettingzoo_learner")
    parser.add_argument("--env", default="hallway", help=f"one of {envs.registered()}")
    parser.add_argument("--iterations", type=int, default=ARSConfig.iterations)
    parser.add_argument("--directions", type=int, default=ARSConfig.directions)
    parser.add_argument("--top", type=int, default=ARSConfig.top)
    parser.add_argument("--step-size", type=float, default=ARSConfig.step_size)
    parser.add_argument("--noise", type=float, default=ARSConfig.noise)
    parser.add_argument("--episodes", type=int, default=ARSConfig.episodes)
    parser.add_argument("--seed", type=int, default=ARSConfig.seed)
    parser.add_argument(
        "--set",
        dest="env_kwargs",
        type=env_kwarg,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="keyword argument of envs.make, e.g. max_episode_seconds=20",
    )
    parser.add_argument("--eval", type=int, default=10, help="starts for before/after (0: skip)")
    parser.add_argument("--out", type=Path, help="write the history as .json or .csv")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)

    env = envs.make(args.env, **dict(args.env_kwargs))
    config = ARSConfig(
        iterations=args.iterations,
        directions=args.directions,
        top=args.top,
        step_size=args.step_size,
        noise=args.noise,
        episodes=args.episodes,
        seed=args.seed,
    )

    def progress(i: int, mean_return: float) -> None:
        if not args.quiet:
            print(f"iteration {i:3d}  mean team return {mean_return:9.3f}", flush=True)

    result = train(env, config, progress)
    summary: dict[str, Any] = {
        "env": args.env,
        "env_kwargs": dict(args.env_kwargs),
        "config": vars(config),
        "agents": result.agents,
        "episodes": result.episodes,
        "env_steps": result.env_steps,
        "train_seconds": round(result.seconds, 3),
    }
    if args.eval > 0:
        seeds = list(range(EVAL_SEED, EVAL_SEED + args.eval))
        summary["eval_before"] = evaluate(env, result, seeds, initial=True)
        summary["eval_after"] = evaluate(env, result, seeds)
    print(
        f"{args.env}: {result.episodes} episodes, {result.env_steps} steps in "
        f"{result.seconds:.1f} s"
        + (
            f"; team return on {args.eval} fixed starts {summary['eval_before']:.3f} -> "
            f"{summary['eval_after']:.3f}"
            if args.eval > 0
            else ""
        )
    )
    if args.out is not None:
        write_history(args.out, result, summary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
