"""The ``altruism-mj`` command line: train, evaluate, render, report, tune, bench.

Bad input (unknown keys, out-of-range values, missing files, malformed MJCF) ends with one line
naming the problem and exit status 2; ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from altruism_mj.errors import AltruismError


def _common(parser: argparse.ArgumentParser, out: bool = True, seed: bool = True) -> None:
    parser.add_argument(
        "--config",
        help="a scale (quick, paper, ...: the game's shipped config) or a TOML file "
        "(default: the built-in defaults)",
    )
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="K=V",
        help="override a config value, e.g. --set train.episodes=500 (repeatable)",
    )
    if seed:
        parser.add_argument(
            "--seed", type=int, default=None, help="root seed of the run (default 0)"
        )
    if out:
        parser.add_argument(
            "--out", help="run folder to write (default: runs/<command>-<game>-<time>)"
        )


def _executor_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--executor",
        choices=("serial", "process", "ray"),
        default="process",
        help="where batches run (default: process, on all local cores; ray: a local Ray "
        "instance, or a cluster with --address)",
    )
    parser.add_argument(
        "--workers", type=int, default=None, help="parallel workers (default: all cores)"
    )
    parser.add_argument(
        "--address",
        default=None,
        metavar="HOST:PORT",
        help="with --executor ray: the cluster to join, the address `ray start --head` prints "
        "(default: $RAY_ADDRESS, else a private local instance); see docs/cluster.md",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="altruism-mj", description=__doc__.splitlines()[0])
    parser.add_argument("--debug", action="store_true", help="show tracebacks for errors")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("train", help="train a batch of runs and test them on the fixed test games")
    p.add_argument("game")
    _common(p)

    p = sub.add_parser("evaluate", help="recompute a run folder's fitness from its saved weights")
    p.add_argument("run_dir")

    p = sub.add_parser(
        "render",
        help="render a test game of a run: labelled MP4 (H.264), optional GIF and key frames",
    )
    p.add_argument("run_dir")
    p.add_argument(
        "--test",
        type=int,
        default=None,
        help="test game index (default: the first passed game with an altruist, else the first "
        "passed, else 0)",
    )
    p.add_argument(
        "--run", type=int, default=None, help="which run of the batch (default: the best)"
    )
    p.add_argument(
        "--out",
        help="output .mp4 (default: RUN_DIR/test_<K>.mp4, RUN_DIR/test_<K>_selfish.mp4 with "
        "--compare)",
    )
    p.add_argument(
        "--size", default="1280x720", help="frame size WIDTHxHEIGHT of one panel (default 1280x720)"
    )
    p.add_argument("--width", type=int, default=None, help=argparse.SUPPRESS)  # the old --size
    p.add_argument("--height", type=int, default=None, help=argparse.SUPPRESS)
    p.add_argument("--fps", type=int, default=30, help="frames per second (default 30)")
    p.add_argument(
        "--camera",
        default=None,
        help="a scene camera (top, angled), follow (tracks the agents) or frame (one fixed "
        "framing of the whole game); default: follow for the hallway and the stag hunt, "
        "angled for the room",
    )
    p.add_argument(
        "--hud",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="names, states, clock and verdict on every frame (default: on)",
    )
    p.add_argument("--trails", action="store_true", help="draw each agent's path behind it")
    p.add_argument(
        "--speed",
        type=float,
        default=1.0,
        help="game seconds per video second (default 1; 2 plays a long game in half the time)",
    )
    p.add_argument(
        "--compare",
        choices=("selfish",),
        default=None,
        help="a second panel: the same game with the selfish counterfactual of the altruism "
        "measures (all agents, or --agent NAME)",
    )
    p.add_argument("--agent", default=None, help="with --compare: make only this agent selfish")
    p.add_argument(
        "--also-learned",
        nargs="?",
        const="",
        default=None,
        metavar="PATH",
        help="with --compare: also write the learned panel alone, from the same pass "
        "(default path: RUN_DIR/test_<K>.mp4)",
    )
    p.add_argument(
        "--gif",
        nargs="?",
        const="",
        default=None,
        metavar="PATH",
        help="also write a small GIF (default path: the MP4's, .gif)",
    )
    p.add_argument("--gif-width", type=int, default=480, help="GIF width in pixels (default 480)")
    p.add_argument(
        "--strip",
        nargs="?",
        const="",
        default=None,
        metavar="PATH",
        help="also write a PNG of four key frames (default path: the MP4's, _frames.png)",
    )

    p = sub.add_parser(
        "report", help="write report.md and figures of a train, tune or repeat folder"
    )
    p.add_argument("run_dir")
    p.add_argument(
        "--test",
        type=int,
        default=None,
        help="test game to plot (default 0; a tune folder: the one its best/ stage showed)",
    )
    p.add_argument(
        "--contrast-w",
        type=float,
        default=None,
        help="the selfish contrast: retrain the same genes at this w (default: 1.0, or 0.0 "
        "when the folder's w is 1)",
    )
    p.add_argument(
        "--contrast-runs",
        type=int,
        default=None,
        help="runs at the contrast w (default: the folder's runs; 4 for a repeat study)",
    )
    p.add_argument("--no-contrast", action="store_true", help="skip the contrast training")
    p.add_argument(
        "--format",
        choices=("png", "pdf", "svg"),
        default="png",
        help="figure format: pdf or svg also writes every figure as vector graphics beside its "
        "PNG (the report embeds the PNGs and links the vector files)",
    )
    p.add_argument(
        "--latex",
        action="store_true",
        help="also write the GA's and the repeat study's tables as booktabs .tex files that "
        "compile on their own",
    )

    p = sub.add_parser("compare", help="compare two repeat studies: statistics, P(A > B), CIs")
    p.add_argument("dir_a")
    p.add_argument("dir_b")
    p.add_argument("--seed", type=int, default=0, help="bootstrap seed (default 0)")

    p = sub.add_parser("tune", help="choose hyperparameters with the genetic algorithm")
    p.add_argument("game")
    _common(p)
    _executor_args(p)
    p.add_argument("--resume", help="continue the run in this folder")
    p.add_argument("--no-video", action="store_true", help="skip the test video at the end")
    p.add_argument("--media", help="also copy the final figures and video to MEDIA/<game>/")
    p = sub.add_parser("repeat", help="train one set of genes N times and report robust statistics")
    p.add_argument("game")
    source = p.add_mutually_exclusive_group()
    source.add_argument("--from", dest="from_dir", help="tune folder whose best genes to repeat")
    source.add_argument("--params", help="genes as name=value,name=value,...")
    p.add_argument("--runs", type=int, default=None, help="number of runs (default: repeat.runs)")
    _common(p)
    _executor_args(p)
    p.add_argument("--resume", help="continue the run in this folder")

    p = sub.add_parser(
        "reproduce",
        help="run the study's experiments for one game into one resumable folder, with "
        "reproduction.md",
    )
    p.add_argument("game")
    p.add_argument(
        "--scale",
        choices=("smoke", "quick", "medium", "paper"),
        default=None,
        help="the configs to run at (needed unless --resume)",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="K=V",
        help="override a value in every config the reproduction loads (repeatable)",
    )
    p.add_argument("--seed", type=int, default=None, help="root seed of every part (default 0)")
    p.add_argument("--out", help="folder to write (default: runs/reproduce-<game>-<time>)")
    p.add_argument("--resume", help="continue the reproduction in this folder")
    p.add_argument(
        "--redraw",
        action="store_true",
        help="with --resume of a finished folder: write its JSON, figures, video and "
        "reproduction.md again from its run folders (no training)",
    )
    _executor_args(p)

    p = sub.add_parser(
        "bench", help="training throughput against the physics limit and a naive baseline"
    )
    p.add_argument("--games", nargs="+", default=None, help="games to bench (default: all)")
    p.add_argument(
        "--batch", type=int, default=None, help="runs per batch (default: each game's GA batch)"
    )
    p.add_argument("--seconds", type=float, default=10.0, help="seconds per measurement")
    p.add_argument(
        "--workers", type=int, default=None, help="processes and threads (default: all cores)"
    )
    p.add_argument("--json", default=None, metavar="FILE", help="also write the report as JSON")
    p.add_argument(
        "--kernels",
        nargs="+",
        default=None,
        choices=("numba", "numpy"),
        help="learner kernel backends to time the training with, in turn (default: the config's;"
        " 'numba numpy' times both in this run); the first one feeds the ratios",
    )
    p.add_argument(
        "--paired",
        type=int,
        default=0,
        metavar="ROUNDS",
        help="also measure training / limit in ROUNDS rounds of adjacent windows on the same "
        "processes (a limit window, a training, ..., a limit window) and report their median:"
        " steadier on a host whose speed swings (default: 0, off)",
    )
    p.add_argument(
        "--no-compile-time",
        dest="compile_time",
        action="store_false",
        help="skip timing the kernels' first call on a cold and a warm cache (about 10 s)",
    )
    p.add_argument(
        "--config",
        action="append",
        default=[],
        metavar="GAME=PATH",
        help="a game's quick config file (default: the game's shipped quick config)",
    )
    p.add_argument(
        "--paper-config",
        action="append",
        default=[],
        metavar="GAME=PATH",
        help="a game's paper config file, for the projection (default: the shipped paper one)",
    )
    return parser


def _check_ray_address(args: argparse.Namespace) -> None:
    """Refuse an unreachable ``--address`` before a command makes its run folder (the full
    check, token and node versions, follows when the executor joins the cluster)."""
    if getattr(args, "executor", None) != "ray":
        return
    from training.study.cluster import check_reachable, resolve_address

    address = resolve_address(args.address)
    if address not in (None, "auto"):
        check_reachable(address)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        _check_ray_address(args)
        if args.command == "train":
            from training.run.commands import train_command

            return train_command(args)
        if args.command == "evaluate":
            from training.run.commands import evaluate_command

            return evaluate_command(args)
        if args.command == "render":
            from training.run.commands import render_command

            return render_command(args)
        if args.command == "report":
            from training.run.commands import report_command

            return report_command(args)
        if args.command == "compare":
            from training.study.repeat import compare_command

            return compare_command(args)
        if args.command == "repeat":
            from training.study.repeat import repeat_command

            return repeat_command(args)
        if args.command == "tune":
            from training.study.tune import tune_command

            return tune_command(args)
        if args.command == "reproduce":
            from training.study.reproduce_command import reproduce_command

            return reproduce_command(args)
        if args.command == "bench":
            from training.bench import bench_command

            return bench_command(args)
    except AltruismError as exc:
        if args.debug:
            raise
        print(f"altruism-mj {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:
        from training.study.executors import TaskFailed

        if args.debug or not isinstance(exc, TaskFailed):
            raise
        cause = f" ({type(exc.__cause__).__name__}: {exc.__cause__})" if exc.__cause__ else ""
        print(f"altruism-mj {args.command}: failed: {exc}{cause}", file=sys.stderr)
        print(
            "  the run folder keeps everything finished before; --resume continues", file=sys.stderr
        )
        return 1
    except KeyboardInterrupt:
        print(
            f"altruism-mj {args.command}: interrupted; the run folder holds what was finished",
            file=sys.stderr,
        )
        return 130
    parser.error(f"unknown command {args.command}")
    return 2


if __name__ == "__main__":
    os.environ.setdefault("PYTHONHASHSEED", "0")
    sys.exit(main())
