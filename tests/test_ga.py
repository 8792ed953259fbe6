"""The GA's operators and loop (SPEC 3), on synthetic fitness: no training involved."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from altruism_mj.errors import ConfigError
from training.config import GAConfig
from training.study import ga

GENES = {"a": (0.0, 1.0), "b": (-2.0, 2.0), "c": (10.0, 20.0), "d": (0.0, 0.5)}
OPTIMUM = {"a": 0.3, "b": 0.7, "c": 14.0, "d": 0.1}


def _cfg(**kw: object) -> GAConfig:
    base: dict[str, object] = {"population": 10, "iterations": 3, "genes": GENES}
    base.update(kw)
    return GAConfig(**base)  # type: ignore[arg-type]


def _binomial_ok(count: int, n: int, p: float, sigmas: float = 5.0) -> bool:
    return abs(count - n * p) <= sigmas * math.sqrt(n * p * (1 - p)) + 1


def _smooth(genes: dict[str, float]) -> float:
    """A bump with its peak (1.0) at OPTIMUM, scaled per gene range."""
    d = sum(((genes[g] - OPTIMUM[g]) / (hi - lo)) ** 2 for g, (lo, hi) in GENES.items())
    return math.exp(-d / 0.05)


def _synthetic(iteration: int, genes: list[dict[str, float]], seeds: list) -> list[float]:
    return [_smooth(g) for g in genes]


def _noisy(iteration: int, genes: list[dict[str, float]], seeds: list) -> list[float]:
    """Fitness plus noise drawn from each member's training seed, like a real training."""
    return [
        _smooth(g) + 0.1 * np.random.default_rng(s).random()
        for g, s in zip(genes, seeds, strict=True)
    ]


# --- operators --------------------------------------------------------------------------------


def test_crossover_children_stay_in_the_parents_span() -> None:
    rng = np.random.default_rng(1)
    blended = {1: 0, 2: 0}
    for _ in range(3000):
        p1, p2 = rng.uniform(-5, 5, size=4), rng.uniform(-5, 5, size=4)
        c1, c2 = ga.crossover(p1, p2, 1.0, rng)
        lo, hi = np.minimum(p1, p2), np.maximum(p1, p2)
        for c in (c1, c2):
            assert np.all(c >= lo - 1e-12) and np.all(c <= hi + 1e-12)
        np.testing.assert_allclose(c1 + c2, p1 + p2, atol=1e-12)  # blending conserves the pair
        changed = int(np.sum((c1 != p1) | (c2 != p2)))
        assert changed in (1, 2)
        blended[changed] += 1
    assert _binomial_ok(blended[2], 3000, 0.5)  # k = 1 or 2, uniformly


def test_crossover_rate_and_copies() -> None:
    rng = np.random.default_rng(2)
    p1, p2 = np.zeros(3), np.ones(3)
    n, rate = 4000, 0.75
    blends = sum(not np.array_equal(ga.crossover(p1, p2, rate, rng)[0], p1) for _ in range(n))
    assert _binomial_ok(blends, n, rate)
    for _ in range(200):  # rate 0: always copies, never the same object
        c1, c2 = ga.crossover(p1, p2, 0.0, rng)
        assert np.array_equal(c1, p1) and np.array_equal(c2, p2) and c1 is not p1
    c1, _ = ga.crossover(np.zeros(1), np.ones(1), 1.0, rng)  # one gene: k is capped at 1
    assert 0.0 <= c1[0] <= 1.0


def test_mutation_frequency_matches_the_rate() -> None:
    rng = np.random.default_rng(3)
    lo, hi = np.array([0.0, 10.0, -1.0]), np.array([1.0, 20.0, 1.0])
    child = np.array([0.5, 15.0, 0.0])
    n, rate = 20000, 0.3
    mutated, per_gene = 0, np.zeros(3, dtype=int)
    for _ in range(n):
        out = ga.mutate(child, lo, hi, rate, rng)
        changed = np.flatnonzero(out != child)
        assert len(changed) <= 1
        if len(changed):
            mutated += 1
            per_gene[changed[0]] += 1
            assert lo[changed[0]] <= out[changed[0]] <= hi[changed[0]]
    assert _binomial_ok(mutated, n, rate)
    for count in per_gene:  # the gene is chosen uniformly
        assert _binomial_ok(int(count), mutated, 1 / 3)
    assert not np.any(ga.mutate(child, lo, hi, 0.0, rng) != child)


def test_tournament_picks_the_fitter_member() -> None:
    fitness = np.array([0.5, 0.1, 0.9, 0.3, 0.7, 0.2, 0.8, 0.4, 0.6, 0.0])
    parents = []
    for seed in range(2000):
        a, b, c, d = np.random.default_rng(seed).choice(10, size=4, replace=False)
        p = ga.select_parents(fitness, np.random.default_rng(seed))
        assert p == (a if fitness[a] >= fitness[b] else b, c if fitness[c] >= fitness[d] else d)
        parents.extend(p)
    assert 9 not in parents  # the worst member can never win a tournament
    best_drawn = sum(2 in ga.select_parents(fitness, np.random.default_rng(s)) for s in range(2000))
    assert _binomial_ok(best_drawn, 2000, 0.4)  # the best is a parent whenever drawn (4 of 10)
    ties = np.zeros(10)
    for seed in range(50):  # ties go to the first of the pair
        a, _, c, _ = np.random.default_rng(seed).choice(10, size=4, replace=False)
        assert ga.select_parents(ties, np.random.default_rng(seed)) == (a, c)


def test_initial_population_seeds_members_then_extremes() -> None:
    seeds = ({"a": 5.0, "c": 0.0}, {"a": 0.2, "b": 0.3, "c": 12.0, "d": 0.25})
    cfg = _cfg(seed_members=seeds, seed_extremes=True)
    pop = ga.initial_population(cfg, np.random.default_rng(0))
    assert len(pop) == cfg.population
    assert pop[0]["a"] == 1.0 and pop[0]["c"] == 10.0  # clipped into range
    assert -2.0 <= pop[0]["b"] <= 2.0 and 0.0 <= pop[0]["d"] <= 0.5  # missing genes: random
    assert pop[1] == seeds[1]
    assert pop[2] == {g: lo for g, (lo, _) in GENES.items()}
    assert pop[3] == {g: hi for g, (_, hi) in GENES.items()}
    for member in pop[4:]:
        assert list(member) == list(GENES)
        assert all(lo <= member[g] <= hi for g, (lo, hi) in GENES.items())
    assert len({json.dumps(m) for m in pop}) == len(pop)


def test_config_checks_name_the_key() -> None:
    names = list(GENES)
    with pytest.raises(ConfigError, match=r"ga\.genes"):
        ga.check_config(_cfg(genes={"a": (0.0, 1.0)}), names)
    with pytest.raises(ConfigError, match=r"ga\.genes\.a"):
        ga.check_config(_cfg(genes={**GENES, "a": (1.0, 0.0)}), names)
    with pytest.raises(ConfigError, match=r"ga\.elites"):
        ga.check_config(_cfg(elites=10), names)
    with pytest.raises(ConfigError, match=r"seed_members\[0\].*'zz'"):
        ga.check_config(_cfg(seed_members=({"zz": 1.0},)), names)
    with pytest.raises(ConfigError, match="exceed"):
        ga.check_config(_cfg(population=4, seed_members=({}, {}, {}), seed_extremes=True), names)
    ga.check_config(_cfg(seed_extremes=True, elites=2), names)


def test_next_population_elites_first_and_odd_fill() -> None:
    cfg = _cfg(population=5, elites=2)
    state = ga.initial_state(cfg, 4)
    evaluated = [
        m.scored(s) for m, s in zip(state.population, [0.1, 0.9, 0.5, 0.9, 0.2], strict=True)
    ]
    nxt = ga.next_population(evaluated, cfg, np.random.default_rng(0), 1)
    assert len(nxt) == 5
    assert [m.id for m in nxt[:2]] == ["0.1", "0.3"]  # fitness ties: earlier slot first
    assert [m.evals for m in nxt] == [1, 1, 0, 0, 0]
    assert [m.id for m in nxt[2:]] == ["1.2", "1.3", "1.4"]


# --- the loop ---------------------------------------------------------------------------------


def _run(cfg: GAConfig, root: int, evaluate: ga.Evaluate = _synthetic) -> tuple[ga.GAState, list]:
    records: list = []
    state = ga.run_ga(cfg, root, evaluate, on_iteration=lambda s, r: records.append(r))
    return state, records


def test_ga_converges_near_the_optimum() -> None:
    cfg = _cfg(population=24, iterations=40, elites=2, mutation_rate=0.2, seed_extremes=True)
    state, records = _run(cfg, 7)
    best = state.best()
    assert best is not None and best.fitness > 0.97
    for g, (lo, hi) in GENES.items():
        assert abs(best.genes[g] - OPTIMUM[g]) < 0.05 * (hi - lo)
    assert records[-1]["mean_fitness"] > records[0]["mean_fitness"]
    best_so_far = [r["best"]["fitness"] for r in records]
    assert best_so_far == sorted(best_so_far)  # without noise, the best never gets worse


def test_same_seed_same_population_sequence() -> None:
    cfg = _cfg(population=8, iterations=5, elites=1, mutation_rate=0.3)
    first = _run(cfg, 11, _noisy)[1]
    assert json.dumps(first) == json.dumps(_run(cfg, 11, _noisy)[1])
    assert json.dumps(first) != json.dumps(_run(cfg, 12, _noisy)[1])


def test_elites_are_retrained_and_averaged() -> None:
    cfg = _cfg(population=6, iterations=4, elites=2)
    _, records = _run(cfg, 3, _noisy)
    seen: dict[str, list[float]] = {}
    for record in records:
        for m in record["members"]:
            seen.setdefault(m["id"], []).append(m["score"])
            assert m["evals"] == len(seen[m["id"]])
            assert m["fitness"] == pytest.approx(np.mean(seen[m["id"]]))
    for before, after in itertools.pairwise(records):
        ranked = sorted(before["members"], key=lambda m: (-m["fitness"], -m["evals"]))
        assert [m["id"] for m in after["members"][:2]] == [m["id"] for m in ranked[:2]]
        previous = {m["id"]: m["score"] for m in before["members"]}
        for elite in after["members"][:2]:  # a fresh training seed gives a fresh score
            assert elite["score"] != previous[elite["id"]]
    assert max(m["evals"] for m in records[-1]["members"]) >= 2


def test_training_seeds_are_distinct_per_iteration_and_member() -> None:
    keys = {tuple(s.generate_state(2)) for i in range(3) for s in ga.training_seeds(5, i, 4)} | {
        tuple(np.random.SeedSequence(5, spawn_key=(i, 0)).generate_state(2)) for i in range(3)
    }
    assert len(keys) == 15


def test_resume_from_a_serialized_state_reproduces_the_future() -> None:
    cfg = _cfg(population=8, iterations=5, elites=1, mutation_rate=0.3)
    _, full = _run(cfg, 21, _noisy)
    states: list[ga.GAState] = []
    ga.run_ga(cfg, 21, _noisy, on_iteration=lambda s, r: states.append(s))
    saved = json.loads(json.dumps(states[1].to_json()))  # after iteration 1, through JSON
    rest: list = []
    final = ga.run_ga(
        cfg, 21, _noisy, state=ga.GAState.from_json(saved), on_iteration=lambda s, r: rest.append(r)
    )
    assert json.dumps(rest) == json.dumps(full[2:])
    assert final.iteration == cfg.iterations
    with pytest.raises(ValueError, match="finished"):
        ga.step(final, cfg, 21, _noisy)
