"""The learning side of every game: one :class:`GameLearning` per game, one registry.

The GA, the repeatability study and the CLI only talk to :class:`GameLearning`. Each game's
learning package (``training/games/<game>/``: ``learning.py`` and ``figures.py``) declares one,
``LEARNING``, registered through the entry-point group ``altruism_mj.learning`` (the built-ins in
this project's ``pyproject.toml``, exactly as an outside package would) or :func:`register`.
Its benchmark side is the :class:`~altruism_mj.contract.GameSpec` named ``spec`` (by default
the same name).

The measures every summary carries are here too, so that train, evaluate, the tune's best and
every repeat run compute them the same way: :func:`measure_altruism` (issue 14: the learned
policy against every agent's selfish counterfactual, :func:`altruism_mj.altruism.measure`) and
:func:`floor` (the test games an untrained learner passes).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Generic, Protocol, TypedDict, TypeVar, Unpack

import numpy as np

from altruism_mj.altruism import Altruism, measure, run_of_env
from altruism_mj.contract import GameSpec, Policy
from altruism_mj.errors import ConfigError
from altruism_mj.plugins import Registry
from training.config import GAConfig, RepeatConfig, TrainConfig
from training.learners.trained import Rollout, TrainedBatch, fitness

if TYPE_CHECKING:
    from mujoco import MjModel

GROUP = "altruism_mj.learning"


# the types of a game's learning side ---------------------------------------------------------
# A GameLearning is generic over its experiment type E and its test rollout type R, so that mypy
# checks every part of a game against the others: the trainer and the evaluator take the
# game's own experiment, the replay and the figures take what its evaluator returns.
class Experiment(Protocol):
    """What the GA, the repeat study and the CLI read of every game's experiment, a frozen
    dataclass with these sections (the game's own ``game``, ``learner`` and ``hyper``)."""

    @property
    def game(self) -> Any: ...

    @property
    def learner(self) -> Any: ...

    @property
    def hyper(self) -> Any: ...

    @property
    def train(self) -> TrainConfig: ...

    @property
    def ga(self) -> GAConfig: ...

    @property
    def repeat(self) -> RepeatConfig: ...

    @property
    def test_version(self) -> int: ...


E = TypeVar("E", bound=Experiment)
R = TypeVar("R", bound=Rollout)
E_contra = TypeVar("E_contra", bound=Experiment, contravariant=True)
R_co = TypeVar("R_co", bound=Rollout, covariant=True)
R_contra = TypeVar("R_contra", bound=Rollout, contravariant=True)


class Train(Protocol[E_contra]):
    """``train(exp, genes, seeds, progress=None)``: one batched training of ``len(genes)`` runs,
    each from its own seed; ``progress`` is called with the episodes finished since its last
    call."""

    def __call__(
        self,
        exp: E_contra,
        genes: Sequence[dict[str, float]],
        seeds: Sequence[np.random.SeedSequence],
        progress: Callable[[int], None] | None = None,
    ) -> TrainedBatch: ...


class Evaluate(Protocol[E_contra, R_co]):
    """``evaluate(exp, actor, record=False)``: the greedy test games of every run in ``actor``
    (runs, ...), with per-step traces when ``record``; ``passed`` is (runs, n_tests)."""

    def __call__(self, exp: E_contra, actor: np.ndarray, record: bool = False) -> R_co: ...


class Replay(Protocol[E_contra, R_contra]):
    """``replay(exp, rollout, test)``: the model, frame times and per-frame qpos of one recorded
    test game (run 0), for ``render``."""

    def __call__(
        self, exp: E_contra, rollout: R_contra, test: int
    ) -> tuple[MjModel, np.ndarray, np.ndarray]: ...


class Figures(Protocol[E_contra, R_contra]):
    """``report(exp, rollout, test, out_dir)``: write one recorded test game's figures, return
    their file names."""

    def __call__(self, exp: E_contra, rollout: R_contra, test: int, out_dir: Path) -> list[str]: ...


class LearningModule(Protocol[E, R_co]):
    """What :meth:`GameLearning.from_module` requires of a game's learning module (a module
    satisfies a Protocol by its attributes, so mypy checks the module itself). The optional
    parts (``AGENTS``, ``replay``, ``greedy_policy``, ``selfish_policy``, ``learning_step``) are
    read when present."""

    @property
    def EXPERIMENT(self) -> type[E]: ...

    @property
    def GENES(self) -> Sequence[str]: ...

    @property
    def train(self) -> Train[E]: ...

    @property
    def evaluate(self) -> Evaluate[E, R_co]: ...


class FiguresModule(Protocol[E_contra, R_contra]):
    """What :meth:`GameLearning.from_module` reads of a game's figures module."""

    @property
    def plot_test_game(self) -> Figures[E_contra, R_contra]: ...


@dataclass(frozen=True)
class GameLearning(Generic[E, R]):
    """How one game is trained and tested; ``E`` is its experiment type, ``R`` its rollout."""

    name: str
    experiment: type[E]  # frozen dataclass with game/learner/hyper/train/ga/repeat sections
    agents: tuple[str, ...]
    genes: tuple[str, ...]
    train: Train[E]  # (exp, genes, seeds, progress=None) -> TrainedBatch
    evaluate: Evaluate[E, R]  # (exp, actor, record=False) -> rollout with .passed
    report: Figures[E, R] | None = None  # (exp, rollout, test, out_dir) -> files
    replay: Replay[E, R] | None = None  # (exp, rollout, test) -> (model, times, qpos)
    build_model: Callable[[Any], MjModel] | None = None  # (exp.game) -> MjModel, to check early
    outcome: str = "passed"  # what a good training episode is, for the training-curve label
    configs: Path | None = None  # folder of <scale>.toml; None: the shipped configs/<name>/
    #: ``greedy(exp, actor (n_envs, ...)) -> policy(env)``: the noise-free learned policy, one
    #: run's weights per environment; without it the summaries carry no altruism measures
    greedy: Callable[[E, np.ndarray], Policy] | None = None
    #: ``selfish(exp, n_envs) -> policy(env)``: the selfish counterpart of ``greedy`` (a
    #: hierarchical learner keeps its learned low-level steering and turns only its choice
    #: selfish); None: the game's scripted selfish policy (``GameSpec.selfish``)
    selfish: Callable[[E, int], Policy] | None = None
    #: ``selfish_steering(exp) -> str``: in words, the low-level steering that ``selfish`` keeps
    #: for ``exp`` (it can depend on the config); None: "the learned low-level steering"
    selfish_steering: Callable[[E], str] | None = None
    spec: str | None = None  # the benchmark GameSpec's name; None: ``name``
    #: ``certified(exp) -> bool``: whether the test set was certified for this experiment (the
    #: room: for its learned go LLP); None: the game cannot tell
    certified: Callable[[E], bool] | None = None
    #: module of a naive baseline for ``bench`` (``train_naive(exp, seconds, seed)``); None:
    #: ``training.bench.naive.<name>`` when that module exists
    naive: str | None = None
    #: ``learning_step(exp) -> seconds`` between two learning steps (the hallway's control
    #: period, an HLP's decision period); with ``exp.learner.gamma_step`` it converts gammas
    learning_step: Callable[[E], float] | None = None
    #: traces the video captions read that only the learning side can compute, by name:
    #: ``trace(exp, played) -> (T, agents)`` (the stag hunt: the goal each hunter steers to)
    video_traces: Mapping[str, Callable[[E, Any], np.ndarray]] | None = None

    @classmethod
    def from_module(
        cls,
        name: str,
        learning: LearningModule[E, R],
        figures: FiguresModule[E, R] | None = None,
        **fields: Unpack[LearningFields[E, R]],
    ) -> GameLearning[E, R]:
        """The entry of a learning module that follows the convention, so a game's package
        declares only what is its own: ``EXPERIMENT``, ``AGENTS``, ``GENES``, ``train``,
        ``evaluate`` and ``replay``, optionally ``greedy_policy`` and ``selfish_policy``, and the
        figures module's ``plot_test_game``; ``fields`` add or override the rest (typed as the
        fields are, so mypy checks them as well)."""
        found: dict[str, Any] = {
            "experiment": learning.EXPERIMENT,
            "genes": tuple(learning.GENES),
            "train": learning.train,
            "evaluate": learning.evaluate,
            "replay": getattr(learning, "replay", None),
            "greedy": getattr(learning, "greedy_policy", None),
            "selfish": getattr(learning, "selfish_policy", None),
            "selfish_steering": getattr(learning, "selfish_steering", None),
            "learning_step": getattr(learning, "learning_step", None),
            "video_traces": getattr(learning, "VIDEO_TRACES", None),
            "report": None if figures is None else figures.plot_test_game,
        }
        if "agents" not in fields:  # read the benchmark's registry only when needed
            found["agents"] = tuple(getattr(learning, "AGENTS", ())) or _spec_agents(fields, name)
        return cls(name=name, **{**found, **fields})

    def discounts(self, exp: E, genes: dict[str, float]) -> dict[str, Any] | None:
        """Each gamma gene as stated, per learning step and as a horizon in seconds."""
        if self.learning_step is None:
            return None
        from training.learners.discount import describe

        gamma_step = getattr(exp.learner, "gamma_step", None)
        return describe(genes, gamma_step, self.learning_step(exp))

    def selfish_name(self, exp: E) -> str:
        """The selfish counterfactual's policy in words, as the altruism block and the
        comparison videos name it: the scripted policy's name, and the steering it keeps when
        the counterfactual is the learner's own (``selfish``)."""
        spec = self.game_spec()
        name = "selfish" if spec is None or spec.selfish is None else spec.selfish
        if self.selfish is None:
            return name
        steering = (
            "the learned low-level steering"
            if self.selfish_steering is None
            else self.selfish_steering(exp)
        )
        return f"{name} (with {steering})"

    def check(self, exp: E) -> None:
        """Build the game's model once, so a bad robot or scene fails before any work starts."""
        build = self.build_model
        if build is None:
            spec = self.game_spec()
            build = None if spec is None else spec.build_model
        if build is not None:
            build(exp.game)

    def game_spec(self) -> GameSpec[Any] | None:
        """The benchmark side of this game, or None when no GameSpec is registered for it."""
        from altruism_mj.games import game_spec

        try:
            return game_spec(self.spec or self.name)
        except ConfigError:
            return None


class LearningFields(TypedDict, Generic[E, R], total=False):
    """The fields of :class:`GameLearning` but its name, as :meth:`GameLearning.from_module`'s
    keywords (tests/test_flat_trainer.py checks that the two lists agree)."""

    experiment: type[E]
    agents: tuple[str, ...]
    genes: tuple[str, ...]
    train: Train[E]
    evaluate: Evaluate[E, R]
    report: Figures[E, R] | None
    replay: Replay[E, R] | None
    build_model: Callable[[Any], MjModel] | None
    outcome: str
    configs: Path | None
    greedy: Callable[[E, np.ndarray], Policy] | None
    selfish: Callable[[E, int], Policy] | None
    selfish_steering: Callable[[E], str] | None
    spec: str | None
    certified: Callable[[E], bool] | None
    naive: str | None
    learning_step: Callable[[E], float] | None
    video_traces: Mapping[str, Callable[[E, Any], np.ndarray]] | None


def _spec_agents(fields: LearningFields[Any, Any], name: str) -> tuple[str, ...]:
    """The agents of the benchmark side, for a learning module that does not name them."""
    from altruism_mj.games import game_spec

    return tuple(game_spec(fields.get("spec") or name).agents)


LEARNING: Registry[GameLearning[Any, Any]] = Registry(GROUP, GameLearning)
_REGISTRY = LEARNING.entries  # the registered entries by name (tests remove what they add)
G = TypeVar("G", bound=GameLearning[Any, Any])


def register(game: G) -> G:
    """Add (or replace) a game's learning side; returns it (with its types)."""
    LEARNING.register(game)
    return game


def get_game(name: str) -> GameLearning[Any, Any]:
    return LEARNING.get(name)


def game_names() -> list[str]:
    return LEARNING.names()


# the measures every summary carries -----------------------------------------------------------
def measure_altruism(
    game: GameLearning, exp: Any, actor: np.ndarray, w: float | Sequence[float] | None = None
) -> Altruism | None:
    """The altruism measures of every run in ``actor`` (runs, ...) on the experiment's test set.

    One batched play of (1 + n_agents) x runs x n_tests games: the greedy learned policy, and
    for every agent i the same games with agent i's policy replaced by the selfish counterpart
    (``game.selfish``, else the game's scripted selfish policy). ``w`` per run (default
    ``exp.hyper.w``) only sets the rewards, never R_ind or a greedy action. None when the game
    declares no greedy policy or no benchmark spec (:func:`altruism_unavailable` says why).
    """
    spec = game.game_spec()
    if game.greedy is None or spec is None or (game.selfish is None and spec.selfish is None):
        return None
    starts = spec.test_starts(exp.test_version)
    actor = np.asarray(actor)
    runs, n_tests = actor.shape[0], len(starts)
    greedy = game.greedy

    def make_policy(n_envs: int) -> Policy:
        return greedy(exp, actor[run_of_env(n_envs, runs, n_tests)])

    make_selfish: Callable[[int], Policy] | None = None
    if game.selfish is not None:
        learned_selfish = game.selfish

        def make_selfish(n_envs: int) -> Policy:
            return learned_selfish(exp, n_envs)

    w_runs = getattr(exp.hyper, "w", 0.5) if w is None else np.asarray(w, dtype=np.float64)
    return measure(
        spec,
        exp.game,
        starts,
        make_policy,
        w=w_runs,
        runs=runs,
        make_selfish=make_selfish,
        selfish_name=game.selfish_name(exp),
        nthread=exp.train.threads,
    )


def altruism_unavailable(game: GameLearning) -> dict[str, str]:
    """The ``altruism`` block of a game that cannot be measured, saying why."""
    spec = game.game_spec()
    if spec is None:
        why = f"no benchmark GameSpec named '{game.spec or game.name}' is registered"
    elif game.greedy is None:
        why = f"game '{game.name}' declares no greedy policy (GameLearning.greedy)"
    else:
        why = f"game '{game.name}' names no selfish policy (GameSpec.selfish)"
    return {"unavailable": why}


def altruism_block(altruism: Altruism, run: int) -> dict[str, Any]:
    """The ``altruism`` block of a summary: run ``run`` in full (every test game), and with
    several runs each run's aggregates (``per_run``)."""
    block = {"run": run, **altruism.to_dict(run)}
    runs = altruism.passed.shape[0]
    if runs > 1:
        block["per_run"] = [altruism.aggregate(r) for r in range(runs)]
    return block


def floor(game: GameLearning, exp: Any, actor_like: np.ndarray) -> dict[str, Any]:
    """The test games an untrained learner passes: ``game.evaluate`` of an all-zero actor
    shaped like one run of ``actor_like`` (weights start at 0, SPEC 1), and whether the test
    set was certified for this experiment where the game can tell (None: it cannot)."""
    zero = np.zeros_like(np.asarray(actor_like, dtype=np.float64)[:1])
    passed = np.asarray(game.evaluate(exp, zero).passed)[0]
    certified = None if game.certified is None else bool(game.certified(exp))
    return {
        "test_version": int(exp.test_version),
        "n_tests": int(passed.size),
        "passed": int(passed.sum()),
        "fraction": float(passed.mean()),
        "certified": certified,
        "definition": "test games passed by an untrained learner (all actor weights 0)",
    }


def summary_measures(
    game: GameLearning, exp: Any, actor: np.ndarray, run: int, w: float | None = None
) -> dict[str, Any]:
    """The summary's ``floor`` and ``altruism`` blocks for the runs in ``actor`` (run ``run`` in
    full), and the wall time of each (``seconds``), so that the cost of the measures is seen."""
    clock = time.perf_counter()
    measured = measure_altruism(game, exp, actor, w=None if w is None else [w] * len(actor))
    altruism_seconds = time.perf_counter() - clock
    clock = time.perf_counter()
    floor_record = floor(game, exp, actor)
    floor_seconds = time.perf_counter() - clock
    block = altruism_unavailable(game) if measured is None else altruism_block(measured, run)
    return {
        "altruism": block,
        "floor": floor_record,
        "seconds": {"altruism": round(altruism_seconds, 3), "floor": round(floor_seconds, 3)},
    }


@dataclass
class RunResult:
    """One trained-and-tested run: what the GA and the repeat study record."""

    genes: dict[str, float]
    fitness: float
    passed: list[bool]
    batch_seconds: float  # wall time of the whole batch this run was trained in, with its tests
    env_steps: int  # physics steps of this run's training
    actor: np.ndarray | None = None  # the trained actor weights, when asked for
    altruism: dict[str, Any] | None = None  # this run's altruism block, when asked for
    altruism_seconds: float = 0.0  # wall time of the batch's altruism measures


def train_and_test(
    game_name: str,
    exp: Any,
    genes: Sequence[dict[str, float]],
    seeds: Sequence[np.random.SeedSequence],
    keep_weights: bool = False,
    measure_runs: bool = False,
) -> list[RunResult]:
    """Train the runs as one batch, then run the test games; the unit of work of executors.

    With ``measure_runs`` each result also carries its run's altruism block (one batched play
    for the whole batch, :func:`measure_altruism`); the GA leaves it off.
    """
    game = get_game(game_name)
    start = time.perf_counter()
    trained = game.train(exp, genes, seeds)
    rollout = game.evaluate(exp, trained.actor)
    seconds = time.perf_counter() - start
    scores = fitness(rollout)
    per_run_steps = getattr(trained, "env_steps_per_run", None)
    if per_run_steps is None:  # a trainer that only counts the batch: share it evenly
        per_run_steps = [trained.env_steps // max(len(genes), 1)] * len(genes)
    blocks: list[dict[str, Any] | None] = [None] * len(genes)
    measure_seconds = 0.0
    if measure_runs:
        clock = time.perf_counter()
        w = [g["w"] for g in genes] if all("w" in g for g in genes) else None
        altruism = measure_altruism(game, exp, trained.actor, w=w)
        unavailable = altruism_unavailable(game) if altruism is None else None
        blocks = [
            unavailable if altruism is None else altruism.to_dict(i) for i in range(len(genes))
        ]
        measure_seconds = time.perf_counter() - clock
    return [
        RunResult(
            genes=dict(g),
            fitness=float(scores[i]),
            passed=[bool(p) for p in rollout.passed[i]],
            batch_seconds=seconds,
            env_steps=int(per_run_steps[i]),
            actor=trained.actor[i] if keep_weights else None,
            altruism=blocks[i],
            altruism_seconds=measure_seconds,
        )
        for i, g in enumerate(genes)
    ]
