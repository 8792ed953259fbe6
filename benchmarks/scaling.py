"""Training throughput as the batch grows and as workers grow (issue 9's scaling figures).

For one game, for each batch size and worker count, the trainer runs as ``altruism-mj bench``
measures it (one batch per worker process, one MuJoCo thread each, all workers at once), next to
the physics limit on the same number of threads. Prints a Markdown table and, with ``--json``,
writes the numbers.

    python benchmarks/scaling.py --game hallway --batches 1 8 32 128 --workers 1 2 --seconds 10
"""

from __future__ import annotations

import argparse
import json

from training.bench import (
    bench_game,
    machine_info,
    physics_limit,
    read_experiment,
    training_throughput,
)
from training.games import game_names


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--game", default="hallway", choices=game_names())
    parser.add_argument("--config", default=None, help="default: configs/GAME/quick.toml")
    parser.add_argument("--batches", type=int, nargs="+", default=[1, 8, 32, 128])
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    game = bench_game(args.game)
    if game.scene is None:
        parser.error(f"{args.game} declares no bench scene: no physics limit to scale against")
    exp, _ = read_experiment(game, "quick", args.config)
    if exp is None:
        parser.error(f"no quick config for {args.game}: pass --config PATH")
    scene = game.scene(exp.game)
    machine = machine_info()
    rows = []
    for workers in args.workers:
        limit = physics_limit(scene, args.seconds, workers)
        for batch in args.batches:
            trained = training_throughput(game.learning, exp, batch, args.seconds, workers)
            rows.append(
                {
                    "workers": workers,
                    "batch": batch,
                    "train_steps_per_s": trained["steps_per_s"],
                    "limit_steps_per_s": limit["steps_per_s"],
                    "ratio_limit": trained["steps_per_s"] / limit["steps_per_s"],
                }
            )
            print(json.dumps(rows[-1]), flush=True)
    load = machine["load_average_before"]
    print(f"\n{args.game}, {machine['cpu']}, {machine['cores']} cores, load average {load}")
    print("| workers | batch | training (steps/s) | limit (steps/s) | training / limit |")
    print("|---:|---:|---:|---:|---:|")
    for r in rows:
        print(
            f"| {r['workers']} | {r['batch']} | {r['train_steps_per_s']:,.0f} | "
            f"{r['limit_steps_per_s']:,.0f} | {r['ratio_limit']:.2f} |"
        )
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"game": args.game, "machine": machine, "rows": rows}, f, indent=2)


if __name__ == "__main__":
    main()
