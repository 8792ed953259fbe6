"""``altruism-mj tune``: the GA over batched trainings, with a resumable run folder.

Each iteration's members are cut, in member order, into one batch per worker
(:func:`training.study.executors.batches`; more only where a batch would exceed
``ga.members_per_batch``, a memory bound); a batch is one :func:`training.games.train_and_test`
call (one batched training) and the batches go through the executor. A run's result depends on
its genes and seed only, never on its batch-mates, so serial, process and Ray runs, and any
worker count, write the same history.

The run folder:

- ``config.json``: command, game, root seed and the resolved experiment;
- ``environment.json``: versions, machine, seed tree (plus one entry per resume);
- ``history.jsonl``: one line per iteration (every member's genes, this iteration's score, its
  fitness estimate and evaluation count; mean and max fitness; the best so far; wall seconds);
- ``checkpoint.json``: after every iteration, the GA state to continue from;
- ``summary.json`` and ``fitness.png`` at the end (``summary.json`` last: it marks the GA done);
- ``best/``: the best genes retrained, with plots and a test video; ``best/done.json`` is written
  last, so ``--resume`` on a finished run redoes this stage if a kill cut it short
  (:mod:`training.study.tune_finish`).

The history line of an iteration is appended before its checkpoint is written. A run killed at
any moment therefore has a checkpoint at iteration n and n or n + 1 history lines (the last maybe
torn); ``--resume`` keeps the first n lines byte for byte and redoes iteration n, which the seed
tree makes identical. Elites are re-trained every iteration (see :mod:`training.study.ga`).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from altruism_mj.errors import RunFolderError
from training.config import load_game_experiment
from training.games import GameLearning, get_game, train_and_test
from training.run.folder import (
    RunFolder,
    RunLock,
    append_jsonl,
    atomic_write_bytes,
    environment_info,
    new_run_dir,
    read_json,
    read_jsonl,
    write_json,
)
from training.run.plots import plot_ga_fitness
from training.study import ga
from training.study.executors import Executor, batches, make_executor
from training.study.tune_finish import finish_tune, finished_best

COMMAND = "tune"
CHECKPOINT_VERSION = 1
SEED_TREE = {
    "population of iteration i": "SeedSequence(root, spawn_key=(i, 0))",
    "training of member m of iteration i": "SeedSequence(root, spawn_key=(i, 1, m))",
}


def tune_command(args: argparse.Namespace) -> int:
    """CLI entry: resolve config and folder, run the GA, call the video hook, print a summary."""
    game = get_game(args.game)
    if args.resume:
        folder = _resumed(game, args)
        run_dir, exp, seed = folder.path, folder.experiment, folder.seed
        if folder.finished:
            if args.no_video or finished_best(run_dir):
                print(f"tune run already finished: {run_dir} (nothing to do)")
                return 0
            print(f"tune run finished but its best/ stage did not: {run_dir} (redoing it)")
            summary = folder.summary()
            files = _finish(run_dir, game.name, exp, summary, seed, args)
            print(format_summary(summary, run_dir, files))
            return 0
    else:
        exp = load_game_experiment(game, args.config, args.overrides)
        seed = 0 if args.seed is None else args.seed
        source = args.config or "defaults"
        ga.check_config(exp.ga, game.genes, source)
        game.check(exp)
    with make_executor(args.executor, args.workers, args.address) as executor:
        if not args.resume:
            run_dir = new_run_dir(args.out, COMMAND, game.name)
        with RunLock(run_dir):
            summary = run_tune(
                game.name, exp, seed, run_dir, executor, progress=True, resume=bool(args.resume)
            )
    files = [] if args.no_video else _finish(run_dir, game.name, exp, summary, seed, args)
    print(format_summary(summary, run_dir, files))
    return 0


def _finish(
    run_dir: Path, game_name: str, exp: Any, summary: dict, seed: int, args: argparse.Namespace
) -> list[str]:
    """The post-GA stage: retrain the best genes, plot and render them into ``run_dir/best``."""
    media = Path(args.media) if getattr(args, "media", None) else None
    return [str(f) for f in finish_tune(run_dir, game_name, exp, summary["best"], seed, media)]


def run_tune(
    game_name: str,
    exp: Any,
    seed: int,
    run_dir: str | Path,
    executor: Executor,
    progress: bool = True,
    resume: bool = False,
) -> dict[str, Any]:
    """Run (or, with ``resume``, continue) the GA in ``run_dir``; returns the summary dict."""
    game = get_game(game_name)
    cfg = exp.ga
    ga.check_config(cfg, game.genes)
    if resume:
        folder = RunFolder.open(run_dir, kind=COMMAND)
        folder.check_resume(game_name, seed)
        folder.check_experiment(exp)
        if folder.finished:
            if progress:
                print(f"tune run already finished: {folder.path} (nothing to do)")
            return folder.summary()
        state = _reconcile(folder.path, cfg, seed)
        _note_resume(folder.path, seed, executor)
    else:  # refuses a non-empty folder
        environment = _environment(seed, executor)
        folder = RunFolder.create(run_dir, COMMAND, game_name, seed, exp, environment=environment)
        state = ga.initial_state(cfg, seed)
    state = _loop(game_name, exp, seed, folder.path, executor, state, progress)
    summary = _summary(game_name, cfg, seed, folder.path, state)
    plot_ga_fitness(folder.records(), folder.path / "fitness.png")
    folder.write_summary(summary)  # last: it marks the GA done
    return summary


# --- the loop ---------------------------------------------------------------------------------


def _loop(
    game_name: str,
    exp: Any,
    seed: int,
    run_dir: Path,
    executor: Executor,
    state: ga.GAState,
    progress: bool,
) -> ga.GAState:
    cfg = exp.ga
    per_batch = cfg.members_per_batch
    outer = tqdm(
        total=cfg.iterations,
        initial=state.iteration,
        desc="GA iterations",
        unit="it",
        disable=not progress,
        dynamic_ncols=True,
    )
    inner = tqdm(
        total=cfg.population,
        desc="members",
        unit="member",
        leave=False,
        disable=not progress,
        dynamic_ncols=True,
    )
    best = state.best()
    if best is not None:
        outer.set_postfix(best=f"{best.fitness:.3f}")
    clock = time.perf_counter()

    def evaluate(
        iteration: int, genes: list[ga.Genes], seeds: list[np.random.SeedSequence]
    ) -> list[float]:
        inner.reset(total=len(genes))
        inner.set_description(f"iteration {iteration} members")
        cut = batches(len(genes), executor.workers, per_batch)
        tasks = [(game_name, exp, genes[c.start : c.stop], seeds[c.start : c.stop]) for c in cut]

        def describe(index: int, task: tuple[Any, ...]) -> str:
            first = cut[index].start
            members = ", ".join(
                f"member {first + j} {task[2][j]} seed {_seed_name(s)}"
                for j, s in enumerate(task[3])
            )
            return f"GA iteration {iteration} batch {index} ({members})"

        chunks = executor.map(
            train_and_test, tasks, on_done=lambda i, res: inner.update(len(res)), describe=describe
        )
        return [run.fitness for chunk in chunks for run in chunk]

    def on_iteration(new: ga.GAState, record: dict[str, Any]) -> ga.GAState:
        nonlocal clock
        now = time.perf_counter()
        elapsed = float(new.extra.get("elapsed_seconds", 0.0)) + (now - clock)
        record["wall_seconds"] = now - clock
        record["elapsed_seconds"] = elapsed
        append_jsonl(run_dir / "history.jsonl", record)  # before the checkpoint: see module doc
        new = replace(new, extra={**new.extra, "elapsed_seconds": elapsed})
        _write_checkpoint(run_dir, seed, new)
        outer.update(1)
        outer.set_postfix(best=f"{record['best']['fitness']:.3f}")
        clock = time.perf_counter()
        return new

    try:
        return ga.run_ga(cfg, seed, evaluate, state=state, on_iteration=on_iteration)
    finally:
        inner.close()
        outer.close()


def _seed_name(seed: np.random.SeedSequence) -> str:
    return f"SeedSequence({seed.entropy}, spawn_key={tuple(seed.spawn_key)})"


# --- folder: checkpoint, resume, summary --------------------------------------------------------


def _write_checkpoint(run_dir: Path, seed: int, state: ga.GAState) -> None:
    write_json(
        run_dir / "checkpoint.json",
        {"version": CHECKPOINT_VERSION, "seed": seed, "state": state.to_json()},
    )


def _reconcile(run_dir: Path, cfg: Any, seed: int) -> ga.GAState:
    """The state to continue from, with history.jsonl cut back to the checkpoint's iterations."""
    checkpoint = run_dir / "checkpoint.json"
    if checkpoint.is_file():
        data = read_json(checkpoint)
        if data.get("version") != CHECKPOINT_VERSION or data.get("seed") != seed:
            raise RunFolderError(
                f"{checkpoint}: not a checkpoint of this run (version or seed differs)"
            )
        try:
            state = ga.GAState.from_json(data["state"])
        except (KeyError, TypeError, ValueError) as exc:
            raise RunFolderError(f"{checkpoint}: malformed GA state ({exc})") from None
        if len(state.population) != cfg.population or not 0 < state.iteration <= cfg.iterations:
            raise RunFolderError(f"{checkpoint}: GA state does not fit the config")
    else:  # killed before the first iteration finished
        state = ga.initial_state(cfg, seed)
    history = run_dir / "history.jsonl"
    records = read_jsonl(history, repair=True)  # drops a torn last line
    n = state.iteration
    if len(records) < n or any(r.get("iteration") != k for k, r in enumerate(records)):
        raise RunFolderError(
            f"{history}: {len(records)} iterations recorded, but the checkpoint is after iteration "
            f"{n - 1}; the folder was changed by hand"
        )
    if len(records) > n:  # the kill fell between the history line and the checkpoint
        lines = history.read_bytes().split(b"\n")
        atomic_write_bytes(history, b"".join(line + b"\n" for line in lines[:n]))
    return state


def _resumed(game: GameLearning, args: argparse.Namespace) -> RunFolder:
    """The tune folder to resume; a --config, --set or --seed given must agree with it."""
    folder = RunFolder.open(args.resume, kind=COMMAND)
    folder.check_resume(game.name, args.seed)
    if args.config:  # --set with --config applies to that file; alone, to the folder's config
        folder.check_experiment(load_game_experiment(game, args.config, args.overrides))
    elif args.overrides:
        folder.check_experiment(folder.experiment_with(args.overrides))
    return folder


def _environment(seed: int, executor: Executor) -> dict[str, Any]:
    info = environment_info(seed)
    info["seed_tree"] = SEED_TREE
    info["executor"] = {"kind": executor.kind, "workers": executor.workers}
    return info


def _note_resume(run_dir: Path, seed: int, executor: Executor) -> None:
    path = run_dir / "environment.json"
    info = read_json(path) if path.is_file() else _environment(seed, executor)
    info.setdefault("resumes", []).append(_environment(seed, executor))
    write_json(path, info)


def _summary(
    game_name: str, cfg: Any, seed: int, run_dir: Path, state: ga.GAState
) -> dict[str, Any]:
    best = state.best()
    assert best is not None
    return {
        "command": COMMAND,
        "game": game_name,
        "seed": seed,
        "best": best.genes,
        "best_fitness": best.fitness,
        "best_evals": best.evals,
        "best_id": best.id,
        "iterations": cfg.iterations,
        "population": cfg.population,
        "wall_seconds": float(state.extra.get("elapsed_seconds", 0.0)),
        "run_dir": str(run_dir),
        "history": "history.jsonl",  # relative to the run folder, like the files below
        "checkpoint": "checkpoint.json",
        "plot": "fitness.png",
    }


def format_summary(summary: dict[str, Any], run_dir: Path, files: list[str] | None = None) -> str:
    """The one-screen end-of-run summary."""
    lines = [
        f"GA on {summary['game']}: {summary['iterations']} iterations x {summary['population']} "
        f"members, seed {summary['seed']}",
        f"best fitness: {summary['best_fitness']:.4f} (member {summary['best_id']}, "
        f"mean of {summary['best_evals']} training(s))",
        "best genes:",
        *(f"  {name:<14} {value:.6g}" for name, value in summary["best"].items()),
        f"wall time: {summary['wall_seconds']:.1f} s",
        *(f"wrote: {f}" for f in files or []),
        f"run folder: {run_dir}",
    ]
    return "\n".join(lines)


__all__ = ["format_summary", "run_tune", "tune_command"]
