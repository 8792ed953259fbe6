"""Peak resident memory of `tune` over 2 versus 10 GA iterations (issue 8: bounded resources).

Runs the real CLI in a child process per length (serial executor, so the training happens in
that process) and reads the child's peak RSS from ``resource.getrusage(RUSAGE_CHILDREN)``.

    .venv/bin/python benchmarks/memory_tune.py [--episodes 100]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
QUICK = str(ROOT / "configs" / "hallway" / "quick.toml")


def peak_rss_mb(iterations: int, episodes: int) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        script = (
            "import resource, sys; from training.cli import main; "
            f"code = main(['tune', 'hallway', '--config', {QUICK!r}, "
            f"'--set', 'train.episodes={episodes}', '--set', 'ga.population=4', "
            f"'--set', 'ga.iterations={iterations}', '--set', 'ga.members_per_batch=2', "
            f"'--executor', 'serial', '--no-video', '--out', {str(Path(tmp) / 'run')!r}]); "
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss); sys.exit(code)"
        )
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        out = subprocess.run(
            [sys.executable, "-c", script], env=env, capture_output=True, text=True
        )
        if out.returncode != 0:
            raise SystemExit(out.stderr)
        return int(out.stdout.strip().splitlines()[-1]) / 1024.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--lengths", type=int, nargs="+", default=[2, 10])
    args = parser.parse_args()
    first = None
    for iterations in args.lengths:
        peak = peak_rss_mb(iterations, args.episodes)
        first = peak if first is None else first
        print(f"peak RSS, tune {iterations:3d} iterations: {peak:7.1f} MB ({peak - first:+.1f} MB)")


if __name__ == "__main__":
    main()
