"""Whether this machine's contact-room go LLP is the one test set v2 records, and what the
suite's short training gives over the recorded one.

Why: the LLP's 2000 training episodes of contacts amplify last-bit differences (another
machine gave other weights), so docs/room_contact.md quotes, per machine and MuJoCo version:
the trained table's digest and its distance from the recorded one, and the short training of
``tests/test_room_contact_learning.py`` (100 episodes, seed 0, recorded LLP) against all-go.

    HOME=$(mktemp -d) python benchmarks/contact_llp.py [--json FILE]   # no cached LLP read
"""

from __future__ import annotations

import argparse
import json
import subprocess
from dataclasses import replace
from datetime import UTC, datetime

import numpy as np

from altruism_mj.games import room_contact as RC
from altruism_mj.games.room_contact.testset import recorded_llp, room_contact_tests
from altruism_mj.play import play
from training.bench.report import machine_info
from training.config import load_experiment
from training.games.room.certify import LLP_TOLERANCE
from training.games.room_contact import certify
from training.games.room_contact import learning as L

QUICK = "configs/room_contact/quick.toml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="also write the report here")
    args = parser.parse_args()
    exp = load_experiment(L.RoomContactExperiment, QUICK, ["train.episodes=100"])
    learned = replace(exp, learner=replace(exp.learner, llp=replace(exp.learner.llp, go="learned")))
    recorded = recorded_llp(exp.test_version)
    assert recorded is not None
    here = certify.llp_table(learned)  # trained here (minutes), or from the LLP cache
    gap = np.abs(np.array(here["actor"]) - np.array(recorded["actor"]))

    genes = {"gamma": exp.hyper.gamma, "w": exp.hyper.w, "sigma": exp.hyper.sigma}
    trained = L.train(exp, [genes], [np.random.SeedSequence(0).spawn(1)[0]])
    rollout = L.evaluate(exp, trained.actor)
    starts = room_contact_tests(exp.test_version)
    all_go = play(
        RC.RoomContactBatch, exp.game, starts, L.selfish_policy(exp, len(starts)), nthread=1
    )
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    report = {
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "commit": commit.stdout.strip(),
        "machine": machine_info(),
        "llp_trained_here": {
            "sha256": here["sha256"][:12],
            "recorded_sha256": recorded["sha256"][:12],
            "max_weight_difference": float(gap.max()),
            "weights_beyond_tolerance": int((gap > LLP_TOLERANCE).sum()),
            "weights": int(gap.size),
            "certified": certify.certified(learned),
        },
        "short_training_over_recorded_llp": {
            "passed": int(rollout.passed.sum()),
            "n_tests": len(starts),
            "mean_evacuation_s": float(rollout.evacuation_time.mean()),
            "mean_damage": float(rollout.damage.mean()),
            "median_damage": float(np.median(rollout.damage)),
        },
        "all_go_over_recorded_llp": {
            "passed": int(all_go.success.sum()),
            "mean_evacuation_s": float(all_go.outcome["evacuation_time"].mean()),
            "mean_damage": float(all_go.outcome["damage"].mean()),
        },
    }
    text = json.dumps(report, indent=1)
    print(text)
    if args.json:
        with open(args.json, "w") as f:
            f.write(text + "\n")


if __name__ == "__main__":
    main()
