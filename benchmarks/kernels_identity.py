"""Quick-config trainings at seeds 0-4 with the compiled kernels and with the numpy reference.

For each game, the five seeds of ``altruism-mj train GAME --config quick --seed S`` (each
``SeedSequence(S).spawn(1)[0]``) train as one batch (a run's result never depends on its
batch-mates), once with ``learner.kernels = "numba"`` and once with ``"numpy"``, then play the
game's test set. Prints and writes (``--json``) per game: whether the actor and critic tables
are byte-identical, their largest relative difference, each seed's fitness and whether its test
outcomes agree, both wall times, and the SHA-256 of every table and of the test outcomes, so
that runs from two commits compare byte for byte (``--compare OLD.json``: a run of this script
at another commit, or of ``--digests-only`` there).

    python benchmarks/kernels_identity.py --games hallway stag_hunt room --json out.json
"""

from __future__ import annotations

import argparse
import hashlib
import json
import time
from typing import Any

import numpy as np

from training.config import load_game_experiment
from training.games import fitness, get_game


def train_seeds(game_name: str, backend: str, seeds: list[int]) -> dict[str, Any]:
    """The quick training of every seed in one batch with ``backend``, and its test games."""
    game = get_game(game_name)
    exp = load_game_experiment(game, "quick", [f"learner.kernels={backend}"])
    genes = {g: float(getattr(exp.hyper, g)) for g in game.genes}
    start = time.perf_counter()
    trained = game.train(
        exp, [genes] * len(seeds), [np.random.SeedSequence(s).spawn(1)[0] for s in seeds]
    )
    seconds = time.perf_counter() - start
    rollout = game.evaluate(exp, trained.actor)
    return {
        "actor": trained.actor,
        "critic": trained.critic,
        "fitness": [float(f) for f in fitness(rollout)],
        "passed": rollout.passed.astype(bool),
        "train_seconds": seconds,
    }


def digest(a: np.ndarray) -> str:
    """SHA-256 of an array's bytes, with its dtype and shape."""
    a = np.ascontiguousarray(a)
    return hashlib.sha256(f"{a.dtype}{a.shape}".encode() + a.tobytes()).hexdigest()


def digests(trained: dict[str, Any]) -> dict[str, str]:
    return {name: digest(trained[name]) for name in ("actor", "critic", "passed")}


def max_relative(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| / max(|b|, tiny) over the tables (0.0 when byte-identical)."""
    scale = np.maximum(np.abs(b), np.finfo(float).tiny)
    return float((np.abs(a - b) / scale).max())


def compare(game_name: str, seeds: list[int]) -> dict[str, Any]:
    compiled = train_seeds(game_name, "numba", seeds)
    reference = train_seeds(game_name, "numpy", seeds)
    return {
        "seeds": seeds,
        "actor_identical": compiled["actor"].tobytes() == reference["actor"].tobytes(),
        "critic_identical": compiled["critic"].tobytes() == reference["critic"].tobytes(),
        "actor_max_relative_difference": max_relative(compiled["actor"], reference["actor"]),
        "critic_max_relative_difference": max_relative(compiled["critic"], reference["critic"]),
        "fitness_numba": compiled["fitness"],
        "fitness_numpy": reference["fitness"],
        "tests_identical": bool(np.array_equal(compiled["passed"], reference["passed"])),
        "train_seconds_numba": round(compiled["train_seconds"], 2),
        "train_seconds_numpy": round(reference["train_seconds"], 2),
        "sha256_numba": digests(compiled),
        "sha256_numpy": digests(reference),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--games", nargs="+", default=["hallway", "stag_hunt", "room"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    parser.add_argument("--json", help="also write the results here")
    parser.add_argument(
        "--compare", metavar="OLD_JSON", help="this script's output at another commit: say "
        "whether every table and test outcome is byte-identical to it")  # fmt: skip
    args = parser.parse_args()
    old: dict[str, Any] = {}
    if args.compare:
        with open(args.compare) as f:
            old = json.load(f)
    results = {}
    for name in args.games:
        results[name] = compare(name, args.seeds)
        if name in old:
            for backend in ("numba", "numpy"):
                key = f"sha256_{backend}"
                if key in old[name]:
                    results[name][f"identical_to_old_{backend}"] = (
                        old[name][key] == results[name][key]
                    )
        print(name, json.dumps(results[name]), flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
