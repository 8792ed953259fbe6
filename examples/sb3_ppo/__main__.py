"""Command line: ``python -m examples.sb3_ppo --env hallway --path vector``.

Prints the training curve (team return of the last training episodes per rollout), then the
mean team return of the untrained and the trained policy on the fixed starts and the wall time
of training; ``--out FILE.json`` writes them.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from examples.pettingzoo_learner import env_kwarg
from examples.sb3_ppo import PATHS, PPOConfig, train


def main(argv: list[str] | None = None) -> int:
    defaults = PPOConfig()
    parser = argparse.ArgumentParser(prog="python -m examples.sb3_ppo")
    parser.add_argument("--env", default=defaults.env)
    parser.add_argument("--path", choices=PATHS, default=defaults.path)
    parser.add_argument("--timesteps", type=int, default=defaults.timesteps)
    parser.add_argument("--games", type=int, default=defaults.games)
    parser.add_argument("--seed", type=int, default=defaults.seed)
    parser.add_argument("--eval", type=int, default=defaults.eval_games, dest="eval_games")
    parser.add_argument(
        "--set",
        dest="env_kwargs",
        type=env_kwarg,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="keyword argument of envs.make (default max_episode_seconds=20)",
    )
    parser.add_argument("--out", type=Path, help="write the result as JSON")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)

    config = PPOConfig(
        env=args.env,
        path=args.path,
        timesteps=args.timesteps,
        games=args.games,
        seed=args.seed,
        eval_games=args.eval_games,
        env_kwargs={**defaults.env_kwargs, **dict(args.env_kwargs)},
    )

    def show(steps: int, mean: float) -> None:
        if not args.quiet:
            print(f"timesteps {steps:8d}  team return (training episodes) {mean:8.2f}")

    result = train(config, progress=show)
    summary = {
        "env": config.env,
        "path": config.path,
        "games": config.games,
        "timesteps": config.timesteps,
        "seed": config.seed,
        "env_kwargs": config.env_kwargs,
        "team_return_before": result.before,
        "team_return_after": result.after,
        "train_seconds": result.seconds,
        "curve": result.curve,
    }
    print(
        f"{config.env} via {config.path}: team return on {config.eval_games} fixed starts "
        f"{result.before:.2f} -> {result.after:.2f}, {result.seconds:.1f} s of training"
    )
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(summary, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
