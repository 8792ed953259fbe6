"""``altruism-mj reproduce``: run every stage of a reproduction that is not finished, then
write its document (the plan and the studies live in :mod:`training.study.reproduce`, the
document in :mod:`training.study.reproduce_report`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from altruism_mj.errors import ConfigError
from training.config import load_game_experiment
from training.games import get_game
from training.run.folder import RunLock
from training.study.executors import Executor, make_executor
from training.study.reproduce import (
    PLANS,
    Reproduction,
    all_studies,
    check_scales,
    create,
    finished,
    note_session,
    open_reproduction,
    run_study,
    run_tune_stage,
    unique,
)
from training.study.reproduce_report import headline, write_reproduction


def run_reproduction(rep: Reproduction, executor: Executor, progress: bool = True) -> Path:
    """Run every stage that is not finished, then write the JSON, figures and markdown."""
    summary = run_tune_stage(rep, executor, progress)
    found = {k: float(v) for k, v in summary["best"].items()}
    for study in unique(all_studies(rep, found)):
        run_study(rep, study, executor, progress)
    return write_reproduction(rep, found)


def reproduce_command(args: argparse.Namespace) -> int:
    """CLI entry: a new reproduction folder (``--scale``) or ``--resume DIR``."""
    if args.redraw and not args.resume:
        raise ConfigError("--redraw needs --resume DIR (a finished reproduction)")
    if args.resume:
        rep = open_reproduction(args.resume, args)
        if finished(rep) and not args.redraw:
            print(
                f"reproduction already finished: {rep.path} (nothing to do; --redraw writes "
                "its document again)"
            )
            return 0
    else:
        if args.scale is None:
            raise ConfigError("reproduce needs --scale (smoke, quick, medium, paper) or --resume")
        game = get_game(args.game)
        check_scales(game, args.scale)
        for scale in dict.fromkeys((args.scale, PLANS[args.scale].sweep_scale)):
            load_game_experiment(game, scale, args.overrides)  # bad --set fails before any work
        seed = 0 if args.seed is None else args.seed
    # the executor first: a cluster that refuses us (address, token, versions) leaves no folder
    with make_executor(args.executor, args.workers, args.address) as executor:
        if not args.resume:
            rep = create(game, args.scale, seed, list(args.overrides), args.out)
        check_scales(rep.game, rep.scale)
        with RunLock(rep.path):
            if args.resume:
                note_session(rep)
            md = run_reproduction(rep, executor, progress=True)
    print(headline(rep.path))
    print(f"wrote {md}")
    return 0
