"""The genetic algorithm that tunes a game's hyperparameters (SPEC 3), pure and deterministic.

Nothing here trains anything: :func:`run_ga` takes the evaluation step as a callable
(``evaluate(iteration, genes, seeds) -> fitness list``), so the tuner plugs in batched training
through an executor and the tests plug in a synthetic fitness.

Randomness. A run has one root seed (an int). Every draw that builds the population of
iteration ``i`` (the random initial members for ``i = 0``; selection, crossover and mutation
for ``i > 0``) comes from ``default_rng(SeedSequence(root, spawn_key=(i, 0)))``, and member
``m`` of iteration ``i`` is trained with ``SeedSequence(root, spawn_key=(i, 1, m))``. Nothing
depends on the previous iteration's generator state, so a run resumed at an iteration boundary
from a checkpoint (population + fitness) draws exactly the future of an uninterrupted run.

Elitism and noisy fitness. Fitness is the fraction of test games passed after *one* stochastic
training, so a member's first score is a noisy sample. The best ``elites`` members are carried
into the next iteration unchanged *and re-trained there with a fresh seed*; their fitness is the
mean of all their evaluations (the count is stored as ``evals``). Keeping the first score
instead would let one lucky training sit at the top for the rest of the run and win every
tournament it enters; re-training regresses a lucky elite towards its true mean while a truly
good one keeps its place with an ever better estimate. The cost is ``elites`` extra trainings
per iteration, which makes the work uniform: every iteration trains exactly ``population``
members. The seeds come from the tree above, so the GA stays deterministic for a root seed.

"Best so far" is the member with the highest fitness estimate among all members evaluated so
far; ties go to more evaluations, then to the earlier-born member. A retired member's estimate
never changes again, so only the best retired member needs to be kept.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from altruism_mj.errors import ConfigError
from training.config import GAConfig

Genes = dict[str, float]
Evaluate = Callable[[int, list[Genes], list[np.random.SeedSequence]], Sequence[float]]

_POPULATION_STREAM = 0
_TRAINING_STREAM = 1


def population_rng(root: int, iteration: int) -> np.random.Generator:
    """The generator of every draw that builds the population of ``iteration``."""
    return np.random.default_rng(
        np.random.SeedSequence(root, spawn_key=(iteration, _POPULATION_STREAM))
    )


def training_seeds(root: int, iteration: int, count: int) -> list[np.random.SeedSequence]:
    """One training seed per member slot of ``iteration``; elites get a fresh one each time."""
    return [
        np.random.SeedSequence(root, spawn_key=(iteration, _TRAINING_STREAM, m))
        for m in range(count)
    ]


@dataclass(frozen=True)
class Member:
    """One set of hyperparameters and every score it has got (one per training)."""

    born: int  # iteration in which it was created
    slot: int  # its index in that iteration's population
    genes: Genes
    scores: tuple[float, ...] = ()

    @property
    def id(self) -> str:
        return f"{self.born}.{self.slot}"

    @property
    def evals(self) -> int:
        return len(self.scores)

    @property
    def fitness(self) -> float:
        """Mean of the scores so far (NaN before the first evaluation)."""
        return math.fsum(self.scores) / len(self.scores) if self.scores else math.nan

    def scored(self, score: float) -> Member:
        return Member(self.born, self.slot, self.genes, (*self.scores, float(score)))

    def to_json(self) -> dict[str, Any]:
        return {
            "born": self.born,
            "slot": self.slot,
            "genes": self.genes,
            "scores": list(self.scores),
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> Member:
        genes = {str(k): float(v) for k, v in data["genes"].items()}
        return cls(
            int(data["born"]), int(data["slot"]), genes, tuple(float(s) for s in data["scores"])
        )


def rank_key(member: Member) -> tuple[float, int, int, int]:
    """Sort key, best first: higher fitness, then more evaluations, then earlier born."""
    fitness = member.fitness
    return (
        -fitness if not math.isnan(fitness) else math.inf,
        -member.evals,
        member.born,
        member.slot,
    )


def best_of(members: Sequence[Member | None]) -> Member | None:
    present = [m for m in members if m is not None and m.evals]
    return min(present, key=rank_key) if present else None


@dataclass(frozen=True)
class GAState:
    """Everything needed to continue: the next iteration to evaluate and its population.

    While ``iteration < config.iterations`` every member of ``population`` is trained once at
    ``iteration`` (new members for the first time, elites again). When the run is finished,
    ``iteration == config.iterations`` and ``population`` is the last evaluated one.
    """

    iteration: int
    population: tuple[Member, ...]
    retired_best: Member | None = None
    extra: dict[str, Any] = field(default_factory=dict)  # the caller's bookkeeping (e.g. time)

    def best(self) -> Member | None:
        """Best so far, counting the current population only once it has been evaluated."""
        evaluated = [m for m in self.population if m.evals]
        return best_of([self.retired_best, *evaluated])

    def to_json(self) -> dict[str, Any]:
        return {
            "iteration": self.iteration,
            "population": [m.to_json() for m in self.population],
            "retired_best": None if self.retired_best is None else self.retired_best.to_json(),
            "extra": self.extra,
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> GAState:
        retired = data.get("retired_best")
        return cls(
            iteration=int(data["iteration"]),
            population=tuple(Member.from_json(m) for m in data["population"]),
            retired_best=None if retired is None else Member.from_json(retired),
            extra=dict(data.get("extra", {})),
        )


# --- validation -------------------------------------------------------------------------------


def check_config(cfg: GAConfig, gene_names: Sequence[str], source: str = "ga") -> None:
    """Reject settings the GA cannot run with, naming the key (ConfigError)."""
    if set(cfg.genes) != set(gene_names):
        raise ConfigError(
            f"{source}: 'ga.genes' must give a range for exactly the genes {', '.join(gene_names)} "
            f"(got {', '.join(cfg.genes) or 'none'})"
        )
    for name, (lo, hi) in cfg.genes.items():
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise ConfigError(
                f"{source}: 'ga.genes.{name}' = [{lo}, {hi}] must be finite with lo <= hi"
            )
    if cfg.elites >= cfg.population:
        raise ConfigError(
            f"{source}: 'ga.elites' = {cfg.elites} must be below 'ga.population' = {cfg.population}"
        )
    for i, member in enumerate(cfg.seed_members):
        unknown = sorted(set(member) - set(gene_names))
        if unknown:
            raise ConfigError(f"{source}: 'ga.seed_members[{i}]' has unknown gene '{unknown[0]}'")
    seeded = len(cfg.seed_members) + (2 if cfg.seed_extremes else 0)
    if seeded > cfg.population:
        raise ConfigError(
            f"{source}: {seeded} seeded members (seed_members plus 2 extremes) exceed "
            f"'ga.population' = {cfg.population}"
        )


def _bounds(cfg: GAConfig) -> tuple[list[str], np.ndarray, np.ndarray]:
    names = list(cfg.genes)
    lo = np.array([cfg.genes[g][0] for g in names], dtype=np.float64)
    hi = np.array([cfg.genes[g][1] for g in names], dtype=np.float64)
    return names, lo, hi


def _as_genes(names: Sequence[str], values: np.ndarray) -> Genes:
    return {g: float(v) for g, v in zip(names, values, strict=True)}


# --- operators --------------------------------------------------------------------------------


def initial_population(cfg: GAConfig, rng: np.random.Generator) -> list[Genes]:
    """Explicit ``seed_members``, then the two extremes, then uniform random members.

    Seed members are clipped into the ranges; their missing genes are drawn uniformly (in gene
    order). With ``seed_extremes`` two members are added: every gene at its lower bound, and
    every gene at its upper bound. Together they span the whole box per gene, so blend crossover
    (which never leaves the span the population already covers) can reach every value.
    """
    names, lo, hi = _bounds(cfg)
    members: list[Genes] = []
    for seed in cfg.seed_members:
        values = np.array(
            [
                float(np.clip(seed[g], lo[j], hi[j]))
                if g in seed
                else float(rng.uniform(lo[j], hi[j]))
                for j, g in enumerate(names)
            ]
        )
        members.append(_as_genes(names, values))
    if cfg.seed_extremes:
        members.append(_as_genes(names, lo))
        members.append(_as_genes(names, hi))
    rest = cfg.population - len(members)
    if rest > 0:
        members.extend(
            _as_genes(names, row) for row in rng.uniform(lo, hi, size=(rest, len(names)))
        )
    return members[: cfg.population]


def select_parents(fitness: np.ndarray, rng: np.random.Generator) -> tuple[int, int]:
    """Two binary tournaments among 4 distinct members drawn uniformly; ties go to the first."""
    a, b, c, d = (int(i) for i in rng.choice(len(fitness), size=4, replace=False))
    return (a if fitness[a] >= fitness[b] else b), (c if fitness[c] >= fitness[d] else d)


def crossover(
    p1: np.ndarray, p2: np.ndarray, rate: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Blend crossover of up to two genes (SPEC 3.3).

    With probability ``rate`` (u <= rate) the number of blended genes k is drawn uniformly from
    {1, 2} (capped by the gene count) and k distinct genes are drawn without replacement; each
    gets its own b ~ U(0, 1). Otherwise the children are copies of the parents.
    """
    c1, c2 = p1.copy(), p2.copy()
    if rng.random() > rate:
        return c1, c2
    k = min(int(rng.integers(1, 3)), len(p1))
    for j in rng.choice(len(p1), size=k, replace=False):
        b = rng.random()
        c1[j] = (1.0 - b) * p1[j] + b * p2[j]
        c2[j] = b * p1[j] + (1.0 - b) * p2[j]
    return c1, c2


def mutate(
    child: np.ndarray, lo: np.ndarray, hi: np.ndarray, rate: float, rng: np.random.Generator
) -> np.ndarray:
    """With probability ``rate``, replace one uniformly chosen gene by a uniform value in range."""
    out = child.copy()
    if rng.random() < rate:
        j = int(rng.integers(len(out)))
        out[j] = rng.uniform(lo[j], hi[j])
    return out


def next_population(
    evaluated: Sequence[Member], cfg: GAConfig, rng: np.random.Generator, iteration: int
) -> list[Member]:
    """Elites (best first, with their scores) in the first slots, then children until full.

    Children come in pairs (select, crossover, mutate each); an odd last child is dropped.
    """
    names, lo, hi = _bounds(cfg)
    elites = sorted(evaluated, key=rank_key)[: cfg.elites]
    fitness = np.array([m.fitness for m in evaluated])
    genes = np.array([[m.genes[g] for g in names] for m in evaluated])
    children: list[np.ndarray] = []
    needed = cfg.population - len(elites)
    while len(children) < needed:
        i, j = select_parents(fitness, rng)
        c1, c2 = crossover(genes[i], genes[j], cfg.crossover_rate, rng)
        children.append(mutate(c1, lo, hi, cfg.mutation_rate, rng))
        children.append(mutate(c2, lo, hi, cfg.mutation_rate, rng))
    born = [
        Member(iteration, len(elites) + k, _as_genes(names, c))
        for k, c in enumerate(children[:needed])
    ]
    return [*elites, *born]


# --- the loop ---------------------------------------------------------------------------------


def initial_state(cfg: GAConfig, root: int) -> GAState:
    genes = initial_population(cfg, population_rng(root, 0))
    return GAState(0, tuple(Member(0, m, g) for m, g in enumerate(genes)))


def iteration_record(
    evaluated: Sequence[Member], scores: Sequence[float], best: Member
) -> dict[str, Any]:
    """The history line of one iteration: every member, mean/max fitness and the best so far."""
    fitness = [m.fitness for m in evaluated]
    return {
        "members": [
            {
                "id": m.id,
                "genes": m.genes,
                "score": float(s),
                "fitness": m.fitness,
                "evals": m.evals,
            }
            for m, s in zip(evaluated, scores, strict=True)
        ],
        "mean_fitness": math.fsum(fitness) / len(fitness),
        "max_fitness": max(fitness),
        "best": {"id": best.id, "genes": best.genes, "fitness": best.fitness, "evals": best.evals},
    }


def step(
    state: GAState, cfg: GAConfig, root: int, evaluate: Evaluate
) -> tuple[GAState, dict[str, Any]]:
    """Evaluate ``state.population`` and breed the next one; returns (new state, history record)."""
    i = state.iteration
    if i >= cfg.iterations:
        raise ValueError(f"the GA is finished ({cfg.iterations} iterations)")
    population = list(state.population)
    scores = [
        float(s)
        for s in evaluate(
            i, [dict(m.genes) for m in population], training_seeds(root, i, len(population))
        )
    ]
    if len(scores) != len(population):
        raise ValueError(f"evaluate returned {len(scores)} scores for {len(population)} members")
    evaluated = [m.scored(s) for m, s in zip(population, scores, strict=True)]
    best = best_of([state.retired_best, *evaluated])
    assert best is not None
    record = {"iteration": i, **iteration_record(evaluated, scores, best)}
    if i + 1 == cfg.iterations:
        return GAState(i + 1, tuple(evaluated), state.retired_best, dict(state.extra)), record
    following = next_population(evaluated, cfg, population_rng(root, i + 1), i + 1)
    kept = {m.id for m in following}
    retired = best_of([state.retired_best, *(m for m in evaluated if m.id not in kept)])
    return GAState(i + 1, tuple(following), retired, dict(state.extra)), record


def run_ga(
    cfg: GAConfig,
    root: int,
    evaluate: Evaluate,
    state: GAState | None = None,
    on_iteration: Callable[[GAState, dict[str, Any]], GAState | None] | None = None,
) -> GAState:
    """Run (or continue from ``state``) until ``cfg.iterations`` iterations are done.

    ``on_iteration(new_state, record)`` is called after each iteration (to write history and a
    checkpoint); it may return a replacement state (e.g. with updated ``extra``).
    """
    state = initial_state(cfg, root) if state is None else state
    while state.iteration < cfg.iterations:
        state, record = step(state, cfg, root, evaluate)
        if on_iteration is not None:
            state = on_iteration(state, record) or state
    return state


__all__ = [
    "GAState",
    "Genes",
    "Member",
    "check_config",
    "crossover",
    "initial_population",
    "initial_state",
    "mutate",
    "next_population",
    "population_rng",
    "rank_key",
    "run_ga",
    "select_parents",
    "step",
    "training_seeds",
]
