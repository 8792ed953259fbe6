"""``altruism-mj reproduce GAME --scale S``: the study's experiments for one game, one folder.

A reproduction is a plan of ordinary, resumable run folders, run in this order:

1. ``tune/``: the GA at the scale's config (:func:`training.study.tune.run_tune`);
2. ``studies/<key>/``: repeat studies (:func:`training.study.repeat.run_repeat`) of the genes it
   found, of those genes with w = 0.9 (the actor-weight table), of the reference's contrasts, of
   a sweep over each discount gene and of the ablations (the headline contrast again with one
   game per run);
3. ``reproduction.json``, the figures in ``figures/`` and ``reproduction.md``, which is rendered
   from ``reproduction.json`` alone (:mod:`training.study.reproduce_report`).

Every study's genes, config and run count follow from the plan (:data:`PLANS`), the tune's best
genes and the root seed, so ``--resume DIR`` rebuilds the same list, skips each finished folder,
and resumes the one a kill cut short; at most the batch in flight is lost. ``reproduction.md`` is
written last: when it exists and every folder is finished, ``--resume`` does nothing. Every study
trains from the same root seed (run r from ``SeedSequence(root, spawn_key=(r,))``), so run r of
two studies shares its training starts and noise streams: common random numbers for the
comparisons.

``reproduce.json`` holds the plan (game, scale, seed, overrides) and every session that worked
on the folder (date, git commit, machine); ``stages.json`` records, for each finished folder,
the scale, finish date, commit and machine that every figure and table quotes.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import socket
import subprocess
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from altruism_mj.config import from_mapping, to_dict
from altruism_mj.errors import ConfigError, RunFolderError
from training.config import load_game_experiment
from training.games import GameLearning, get_game
from training.run.folder import (
    RunFolder,
    RunLock,
    environment_info,
    new_run_dir,
    read_json,
    write_json,
)
from training.study import ga
from training.study.executors import Executor

COMMAND = "reproduce"
FORMAT = 1
PLAN_FILE, STAGES_FILE = "reproduce.json", "stages.json"
RESULT_JSON, RESULT_MD = "reproduction.json", "reproduction.md"
SCALES = ("smoke", "quick", "medium", "paper")
#: the discount values of the sweep (issue 15)
SWEEP_VALUES = (0.0, 0.03, 0.3, 0.7, 0.9, 0.99, 1.0)
#: the w of the second row of the actor-weight table (the reference's Table 5 form)
CONTRAST_W = 0.9
#: a study is cut into at least this many chunks (the cores of the 2-core machine)
PARALLEL_CHUNKS = 2
#: the config switches of the ablations (see :data:`ABLATIONS`)
GAMES_PER_RUN = "learner.games_per_run"
SEQUENTIAL_SWITCH = "learner.hlp_update"  # "synchronous" | "sequential" (the room's shared HLP)
CLIP_SWITCH = "learner.clip_exploration"  # bool


@dataclass(frozen=True)
class Ablation:
    """A documented deviation from the reference's procedure that could change a finding: the
    headline contrast is trained at the config's own ``switch`` setting and at ``alternative``,
    at equal total games. A game whose experiment lacks the switch does not have the deviation
    (its report says so)."""

    name: str
    switch: str
    alternative: Any


ABLATIONS = (
    Ablation("games side by side, updates summed", GAMES_PER_RUN, 1),
    Ablation(
        "shared HLP: synchronous update of all robots against a sequential one",
        SEQUENTIAL_SWITCH,
        "sequential",
    ),
    Ablation("clipping of exploration", CLIP_SWITCH, False),
)


def config_value(value: Any) -> str:
    """A setting as ``--set`` reads it back (TOML: true/false, quoted strings)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    return str(value)


@dataclass(frozen=True)
class Plan:
    """How big each part of a reproduction is at one scale (the sweep and the ablations may
    run at a smaller scale than the GA, where the larger one does not fit the machine's time)."""

    contrast_runs: int  # runs of each contrast study and of the w = 0.9 study
    sweep_runs: int  # runs per point of the discount sweep
    sweep_scale: str
    ablation_runs: int  # runs of each side of an ablation's headline contrast
    ablation_scale: str


#: found-genes runs are the scale's own ``repeat.runs``
PLANS = {
    "smoke": Plan(contrast_runs=2, sweep_runs=1, sweep_scale="smoke", ablation_runs=2,
                  ablation_scale="smoke"),
    "quick": Plan(contrast_runs=10, sweep_runs=4, sweep_scale="quick", ablation_runs=10,
                  ablation_scale="quick"),
    "medium": Plan(contrast_runs=10, sweep_runs=4, sweep_scale="quick", ablation_runs=10,
                   ablation_scale="quick"),
    "paper": Plan(contrast_runs=20, sweep_runs=4, sweep_scale="medium", ablation_runs=20,
                  ablation_scale="medium"),
}  # fmt: skip


@dataclass(frozen=True)
class Variant:
    """A change of the found genes: a contrast of the reference's, or a sweep point."""

    name: str  # folder-safe
    label: str  # for the document
    changes: dict[str, float]


@dataclass(frozen=True)
class Contrasts:
    """The reference's contrasts of one game: studies, and the pairs compared (A, B)."""

    variants: tuple[Variant, ...]
    pairs: tuple[tuple[str, str], ...]  # names; "found" is the found genes
    headline: tuple[str, str] | None  # the pair the ablations are measured on


FOUND = "found"
W_CONTRAST = f"w_{CONTRAST_W:g}"


def game_contrasts(game: GameLearning) -> Contrasts:
    """The reference's contrasts (issue 15), by game; a game it names none for gets none."""
    if game.name == "hallway":
        both = {"gamma_sharon": 0.5, "gamma_diana": 0.5}
        return Contrasts(
            (
                Variant("gamma_both_0.5", "gamma_sharon = gamma_diana = 0.5", both),
                Variant("w_0.2", "w = 0.2", {"w": 0.2}),
                Variant("w_0.8", "w = 0.8", {"w": 0.8}),
            ),
            ((FOUND, "gamma_both_0.5"), ("w_0.2", "w_0.8"), (FOUND, "w_0.2"), (FOUND, "w_0.8")),
            (FOUND, "gamma_both_0.5"),
        )
    if game.name == "stag_hunt":
        all_09 = {"gamma_nora": 0.9, "gamma_jean": 0.9, "gamma_ivan": 0.9}
        return Contrasts(
            (
                Variant("gamma_all_0.9", "gamma 0.9, 0.9, 0.9 (found w and sigma)", all_09),
                Variant(
                    "gamma_all_0.9_w_0.5_sigma_0.5",
                    "gamma 0.9, 0.9, 0.9, w = 0.5, sigma = 0.5",
                    {**all_09, "w": 0.5, "sigma": 0.5},
                ),
            ),
            ((FOUND, "gamma_all_0.9"), (FOUND, "gamma_all_0.9_w_0.5_sigma_0.5")),
            (FOUND, "gamma_all_0.9"),
        )
    if game.name == "room":
        return Contrasts(
            (
                Variant("gamma_0.99", "gamma = 0.99 (found w and sigma)", {"gamma": 0.99}),
                Variant("gamma_0.018", "gamma = 0.018 (found w and sigma)", {"gamma": 0.018}),
            ),
            (("gamma_0.99", "gamma_0.018"), (FOUND, "gamma_0.99"), (FOUND, "gamma_0.018")),
            ("gamma_0.99", "gamma_0.018"),
        )
    return Contrasts((), (), None)


def gamma_genes(game: GameLearning) -> list[str]:
    return [g for g in game.genes if g.startswith("gamma")]


# --- the studies --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Study:
    """One repeat study of the plan; ``key`` is its folder under ``studies/``."""

    key: str
    role: str  # found | weights | contrast | sweep | ablation
    variant: str
    label: str
    scale: str
    genes: dict[str, float]
    runs: int
    overrides: tuple[str, ...] = ()
    extra: dict[str, Any] = field(default_factory=dict)  # sweep gene/value, ablation setting

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


def _key(scale: str, variant: str, runs: int, prefix: str = "") -> str:
    return f"{scale}-{prefix}{variant}-n{runs}"


def plan_studies(
    game: GameLearning, scale: str, found: dict[str, float], found_runs: int, ablation_exp: Any
) -> list[Study]:
    """Every repeat study of a reproduction, in the order they run; two that would train the
    same folder share its key (:func:`unique`)."""
    plan = PLANS[scale]
    contrasts = game_contrasts(game)
    key = _key(scale, FOUND, found_runs)
    studies = [Study(key, "found", FOUND, "found genes", scale, found, found_runs)]
    if "w" in found:
        studies.append(
            Study(
                _key(scale, W_CONTRAST, plan.contrast_runs),
                "weights",
                W_CONTRAST,
                f"w = {CONTRAST_W:g} (other genes found)",
                scale,
                {**found, "w": CONTRAST_W},
                plan.contrast_runs,
            )
        )
    for v in contrasts.variants:
        key = _key(scale, v.name, plan.contrast_runs)
        genes = {**found, **v.changes}
        studies.append(Study(key, "contrast", v.name, v.label, scale, genes, plan.contrast_runs))
    for gene in gamma_genes(game):
        for value in SWEEP_VALUES:
            name = f"sweep-{gene}-{value:g}"
            studies.append(
                Study(
                    _key(plan.sweep_scale, name, plan.sweep_runs),
                    "sweep",
                    name,
                    f"{gene} = {value:g}",
                    plan.sweep_scale,
                    {**found, gene: value},
                    plan.sweep_runs,
                    extra={"gene": gene, "value": value},
                )
            )
    if contrasts.headline is None:
        return studies
    variants = {FOUND: found, **{v.name: {**found, **v.changes} for v in contrasts.variants}}
    labels = {FOUND: "found genes", **{v.name: v.label for v in contrasts.variants}}
    for ablation in ABLATIONS:
        if not _has_field(ablation_exp, ablation.switch):
            continue
        default = _get_field(ablation_exp, ablation.switch)
        for setting in dict.fromkeys((default, ablation.alternative)):
            # the config's own setting is an ordinary study, shared with a contrast (and the
            # other ablations) where the scale and the run count agree
            own = setting == default
            leaf = ablation.switch.rsplit(".", 1)[-1]
            word = str(setting).lower() if isinstance(setting, bool) else str(setting)
            prefix = "" if own else f"{leaf}_{word}-"
            overrides = () if own else (f"{ablation.switch}={config_value(setting)}",)
            for name in contrasts.headline:
                studies.append(
                    Study(
                        _key(plan.ablation_scale, name, plan.ablation_runs, prefix),
                        "ablation",
                        name,
                        labels[name],
                        plan.ablation_scale,
                        variants[name],
                        plan.ablation_runs,
                        overrides,
                        extra={"switch": ablation.switch, "setting": setting},
                    )
                )
    return studies


def unique(studies: list[Study]) -> list[Study]:
    """The studies to run: one per folder (the first study of a key names it)."""
    first: dict[str, Study] = {}
    for study in studies:
        first.setdefault(study.key, study)
    return list(first.values())


def _has_field(exp: Any, dotted: str) -> bool:
    obj = exp
    for part in dotted.split("."):
        if not hasattr(obj, part):
            return False
        obj = getattr(obj, part)
    return True


def _get_field(exp: Any, dotted: str) -> Any:
    obj = exp
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


# --- provenance ----------------------------------------------------------------------------------


def git_commit() -> str:
    """The source checkout's commit (with "+dirty" when it has changes), or "unknown"."""
    root = Path(__file__).resolve().parents[2]
    if not (root / ".git").exists():
        return "unknown (not a git checkout)"
    try:
        head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "--short=12", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown (git failed)"
    return f"{head}+dirty" if dirty else head


def machine() -> str:
    system = f"{platform.system()} {platform.machine()}"
    return f"{socket.gethostname()} ({system}, {os.cpu_count()} CPUs)"


def session_info() -> dict[str, Any]:
    return {
        "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "commit": git_commit(),
        "machine": machine(),
        "load_average": [round(x, 2) for x in os.getloadavg()],
    }


def _finish_date(folder: Path) -> str:
    stamp = (folder / "summary.json").stat().st_mtime
    return time.strftime("%Y-%m-%dT%H:%M:%S%z", time.localtime(stamp))


# --- the folder ----------------------------------------------------------------------------------


@dataclass
class Reproduction:
    """An open reproduction folder: its plan and the provenance of its finished stages."""

    path: Path
    game: GameLearning
    scale: str
    seed: int
    overrides: list[str]
    session: dict[str, Any]

    @property
    def plan(self) -> Plan:
        return PLANS[self.scale]

    def experiment(self, scale: str, extra: tuple[str, ...] = ()) -> Any:
        return load_game_experiment(self.game, scale, [*self.overrides, *extra])

    def stages(self) -> dict[str, Any]:
        path = self.path / STAGES_FILE
        return read_json(path) if path.is_file() else {}

    def record_stage(self, name: str, folder: Path, scale: str) -> None:
        """Note who finished ``name`` (once: a resume keeps the first record)."""
        stages = self.stages()
        if name in stages:
            return
        stages[name] = {
            "scale": scale,
            "date": _finish_date(folder),
            "commit": self.session["commit"],
            "machine": self.session["machine"],
        }
        write_json(self.path / STAGES_FILE, stages)


def create(game: GameLearning, scale: str, seed: int, overrides: list[str], out: str | None):
    path = new_run_dir(out, COMMAND, game.name)
    session = session_info()
    plan = {
        "command": COMMAND,
        "format": FORMAT,
        "game": game.name,
        "scale": scale,
        "seed": seed,
        "overrides": overrides,
        "plan": asdict(PLANS[scale]),
        "sessions": [session],
    }
    write_json(path / PLAN_FILE, plan)
    return Reproduction(path, game, scale, seed, overrides, session)


def open_reproduction(path: str | Path, args: argparse.Namespace) -> Reproduction:
    """A reproduction folder to resume; a game, --scale, --seed or --set given must agree."""
    path = Path(path)
    file = path / PLAN_FILE
    if not file.is_file():
        raise RunFolderError(f"not a reproduce folder (no {PLAN_FILE}): {path}")
    data = read_json(file)
    if data.get("command") != COMMAND or data.get("format") != FORMAT:
        raise RunFolderError(f"{file}: not a reproduce plan of format {FORMAT}")
    checks = (
        ("game", args.game, data["game"]),
        ("--scale", args.scale, data["scale"]),
        ("--seed", args.seed, data["seed"]),
        ("--set", args.overrides or None, data["overrides"] or None),
    )
    for name, given, saved in checks:
        if given is not None and given != saved:
            raise RunFolderError(f"{path}: reproduce folder has {name} {saved!r}, not {given!r}")
    session = session_info()
    return Reproduction(
        path, get_game(data["game"]), data["scale"], int(data["seed"]), data["overrides"], session
    )


def note_session(rep: Reproduction) -> None:
    file = rep.path / PLAN_FILE
    data = read_json(file)
    data.setdefault("sessions", []).append(rep.session)
    write_json(file, data)


# --- running -------------------------------------------------------------------------------------


def run_tune_stage(rep: Reproduction, executor: Executor, progress: bool) -> dict[str, Any]:
    """The GA (resumed if the folder has one, skipped when finished); returns its summary."""
    from training.study.tune import run_tune

    run_dir = rep.path / "tune"
    exp = rep.experiment(rep.scale)
    started = (run_dir / "config.json").is_file()
    if started and RunFolder.open(run_dir, kind="tune").finished:
        summary = RunFolder.open(run_dir, kind="tune").summary()
    else:
        ga.check_config(exp.ga, rep.game.genes, f"{rep.scale} config")
        rep.game.check(exp)
        _say(progress, f"[reproduce] GA at scale {rep.scale} -> {run_dir}")
        run_dir.mkdir(parents=True, exist_ok=True)
        with RunLock(run_dir):
            summary = run_tune(
                rep.game.name, exp, rep.seed, run_dir, executor, progress=progress, resume=started
            )
    rep.record_stage("tune", run_dir, rep.scale)
    return summary


def study_experiment(rep: Reproduction, study: Study) -> Any:
    """The study's experiment: its scale's config, the plan's runs and chunking."""
    exp = rep.experiment(study.scale, study.overrides)
    data = to_dict(exp)
    repeat = data.setdefault("repeat", {})
    per_batch = int(repeat.get("runs_per_batch", 10))
    repeat["runs"] = study.runs
    repeat["runs_per_batch"] = max(1, min(per_batch, math.ceil(study.runs / PARALLEL_CHUNKS)))
    return from_mapping(rep.game.experiment, data, f"reproduce study {study.key}")


def study_dir(rep: Reproduction, study: Study) -> Path:
    return rep.path / "studies" / study.key


def run_study(rep: Reproduction, study: Study, executor: Executor, progress: bool) -> None:
    """One repeat study: created, resumed or skipped when finished."""
    from training.study.repeat import run_repeat

    path = study_dir(rep, study)
    exp = study_experiment(rep, study)
    if (path / "config.json").is_file():
        folder = RunFolder.open(path, kind="repeat")
        folder.check_resume(rep.game.name, rep.seed)
        folder.check_experiment(exp)
        if folder.genes != study.genes:
            raise RunFolderError(f"{path}: genes {folder.genes} differ from the plan's")
    else:
        rep.game.check(exp)
        info = environment_info(rep.seed)
        info["seed_tree"] = {"training of run r": "SeedSequence(root, spawn_key=(r,))"}
        info["reproduce"] = {"study": study.to_json(), **rep.session}
        folder = RunFolder.create(
            path, "repeat", rep.game.name, rep.seed, exp, genes=study.genes, environment=info
        )
    if not folder.finished:
        _say(progress, f"[reproduce] {study.role} {study.label}: {study.runs} runs -> {path}")
        with folder.lock():
            run_repeat(folder, executor, progress=progress)
    rep.record_stage(f"studies/{study.key}", path, study.scale)


def _say(progress: bool, text: str) -> None:
    if progress:
        print(text, flush=True)


def all_studies(rep: Reproduction, found: dict[str, float]) -> list[Study]:
    found_runs = rep.experiment(rep.scale).repeat.runs
    ablation_exp = rep.experiment(rep.plan.ablation_scale)
    return plan_studies(rep.game, rep.scale, found, found_runs, ablation_exp)


def finished(rep: Reproduction) -> bool:
    """Whether every folder of the plan and the document are complete."""
    if not (rep.path / RESULT_MD).is_file():
        return False
    tune = rep.path / "tune"
    if not (tune / "summary.json").is_file():
        return False
    found = RunFolder.open(tune, kind="tune").genes
    studies = unique(all_studies(rep, found))
    return all((study_dir(rep, s) / "summary.json").is_file() for s in studies)


def check_scales(game: GameLearning, rep_scale: str) -> None:
    """Every scale the plan uses must be shipped for the game (one line if not)."""
    from training.config import config_scales

    plan = PLANS[rep_scale]
    have = config_scales(game)
    for scale in dict.fromkeys((rep_scale, plan.sweep_scale, plan.ablation_scale)):
        if scale not in have:
            raise ConfigError(
                f"reproduce {game.name} --scale {rep_scale} needs configs/{game.name}/{scale}.toml "
                f"(shipped scales: {', '.join(have) or 'none'})"
            )


__all__ = [
    "ABLATIONS",
    "PLANS",
    "SCALES",
    "Plan",
    "Reproduction",
    "Study",
    "plan_studies",
    "unique",
]
