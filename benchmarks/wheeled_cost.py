"""What the wheeled robot costs against the point mass, in the stag hunt's and the room's scenes.

Issue 18 asks what running the stag hunt and the room on the wheeled ``diff_drive`` robot would
cost. Two things multiply: each physics step of the wheeled scene is dearer (free bodies, wheel
and caster contacts with the floor), and the wheels need a 0.002 s timestep where the point
mass runs at the config's (0.05 s stag hunt, 0.02 s room), so one simulated second takes many
more steps. This script measures both with the bench's physics limit
(``training.bench.limit.physics_limit``: raw stepping of the game's bench scene, one thread,
the faster of Batch and rollout), alternating the two robots over ``--rounds`` rounds in one
process and keeping each one's median, and reports physics steps per second and simulated game
seconds per second (steps/s x timestep, summed over the simulations). Only ratios measured in one
run mean anything on a shared machine.

    python benchmarks/wheeled_cost.py --json benchmarks/results/wheeled_cost.json
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
from dataclasses import replace
from typing import Any

from altruism_mj.games import game_spec
from training.bench.limit import physics_limit
from training.config import load_game_experiment
from training.games import get_game

WHEELED_TIMESTEP = 0.002  # what diff_drive needs (models/robots/diff_drive.xml)


def configs(game: str, scale: str) -> dict[str, Any]:
    """The scale's game config, and the same with the wheeled robot at its timestep."""
    base = load_game_experiment(get_game(game), scale).game
    return {
        "point_mass": base,
        "diff_drive": replace(base, robot="diff_drive", timestep=WHEELED_TIMESTEP),
    }


def measure(games: list[str], scale: str, seconds: float, rounds: int) -> dict[str, Any]:
    rows: dict[str, Any] = {}
    for game in games:
        spec = game_spec(game)
        assert spec.bench_scene is not None, f"{game} declares no bench scene"
        variants = configs(game, scale)
        scenes = {robot: spec.bench_scene(config) for robot, config in variants.items()}
        rates: dict[str, list[float]] = {robot: [] for robot in variants}
        for _ in range(rounds):
            for robot, scene in scenes.items():
                rates[robot].append(physics_limit(scene, seconds, threads=1)["steps_per_s"])
        row: dict[str, Any] = {}
        for robot, config in variants.items():
            steps = statistics.median(rates[robot])
            row[robot] = {
                "timestep": config.timestep,
                "substeps": config.substeps,
                "steps_per_s": steps,
                "steps_per_s_rounds": rates[robot],
                "simulated_s_per_s": steps * config.timestep,
            }
        wheel, point = row["diff_drive"], row["point_mass"]
        row["cost_per_step"] = point["steps_per_s"] / wheel["steps_per_s"]
        row["cost_per_simulated_second"] = point["simulated_s_per_s"] / wheel["simulated_s_per_s"]
        rows[game] = row
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--games", nargs="+", default=["stag_hunt", "room"])
    parser.add_argument("--scale", default="medium", help="the configs' scale (default medium)")
    parser.add_argument("--seconds", type=float, default=2.0, help="seconds a measurement")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--json", help="also write the result here")
    args = parser.parse_args()
    rows = measure(args.games, args.scale, args.seconds, args.rounds)
    print("| game | robot | timestep | physics steps/s | simulated s/s | wheeled cost |")
    print("|---|---|---:|---:|---:|---:|")
    for game, row in rows.items():
        for robot in ("point_mass", "diff_drive"):
            r = row[robot]
            cost = "" if robot == "point_mass" else f"{row['cost_per_simulated_second']:.1f}x"
            print(
                f"| {game} | {robot} | {r['timestep']:g} s | {r['steps_per_s'] / 1e3:.1f} k | "
                f"{r['simulated_s_per_s']:.0f} | {cost} |"
            )
    if args.json:
        with open(args.json, "w") as out:
            meta = {"machine": platform.node(), "cpus": os.cpu_count(), "load": os.getloadavg()}
            json.dump({"scale": args.scale, "rows": rows, **meta}, out, indent=2)


if __name__ == "__main__":
    main()
