"""The altruism measures (issue 14): in every test game, who gave up what, and who gained.

For every test game and every agent i the game is replayed with agent i's action replaced by
the game's *selfish* policy (``GameSpec.selfish``: the one that serves the agent's own reward
R_ind alone), everybody else unchanged. With R_ind the individual reward of the game's spec
sheet (``GameStep.individual``, summed over the game):

- ``cost_i = R_ind_i(selfish_i) - R_ind_i(actual)``: what agent i gave up by not being selfish;
- ``benefit_i = sum_{j != i} (R_ind_j(actual) - R_ind_j(selfish_i))``: what the others gained;
- agent i acted **altruistically** when ``cost_i > 0`` and ``benefit_i > 0`` (both above
  ``tol``, 1e-6, so that the float noise of summed physics terms is not read as a gift).

Cost and benefit are also split by R_ind term (``GameSpec.individual_terms``); a game whose
costs are negative shows mutual benefit rather than altruism, and that is a result.

All ``(1 + n_agents) x runs x n_tests`` games (the actual ones and every agent's
counterfactual, for R trained runs at once) are played in one batched :func:`~altruism_mj.play.
play` call. Environment ``e`` is copy ``e // (runs * n_tests)`` (0: actual, 1 + i: agent i
selfish) of run ``(e // n_tests) % runs`` on test game ``e % n_tests`` (:func:`layout`); a
policy factory ``make_policy(n_envs)`` builds the policy actually used for such a batch (a
learned policy tiles its runs' weights with :func:`run_of_env`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from altruism_mj.contract import GameSpec, Policy, mix
from altruism_mj.play import play

#: cost and benefit must exceed this to count (R_ind units)
TOLERANCE = 1e-6
#: the one term of a game whose core does not split R_ind
TOTAL = "total"

PolicyMaker = Callable[[int], Policy]  # make_policy(n_envs) -> Policy for a batch of n_envs


def layout(n_envs: int, runs: int, n_tests: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(copy, run, test) of each environment of a measuring batch (see the module docstring)."""
    e = np.arange(n_envs)
    return e // (runs * n_tests), (e // n_tests) % runs, e % n_tests


def run_of_env(n_envs: int, runs: int, n_tests: int) -> np.ndarray:
    """(n_envs,) the run each environment belongs to: index a (runs, ...) weight table with it."""
    return layout(n_envs, runs, n_tests)[1]


def _nan_to_none(value: Any) -> Any:
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def _floats(values: np.ndarray) -> list:
    return [_nan_to_none(float(v)) for v in np.asarray(values, dtype=np.float64).ravel()]


def _mean(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Mean of ``values`` over the last two axes where ``mask``; NaN where nothing is masked."""
    count = mask.sum(axis=(-2, -1))
    total = np.where(mask, values, 0.0).sum(axis=(-2, -1))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)


@dataclass
class Altruism:
    """R_ind of the actual and counterfactual games, per run, test game and agent.

    ``counterfactual[r, t, i, j]`` is agent j's R_ind in test game t of run r when agent i
    played the selfish policy; ``*_terms`` split both by R_ind term. Everything derived (cost,
    benefit, altruists, aggregates) is computed from these, so the record is complete.
    """

    game: str
    agents: tuple[str, ...]
    terms: tuple[str, ...]
    selfish: str
    passed: np.ndarray  # (R, T) the actual game passed the test
    selfish_passed: np.ndarray  # (R, T, A) the game with agent i selfish passed
    actual: np.ndarray  # (R, T, A)
    counterfactual: np.ndarray  # (R, T, A, A)
    actual_terms: dict[str, np.ndarray] = field(default_factory=dict)  # each (R, T, A)
    counterfactual_terms: dict[str, np.ndarray] = field(default_factory=dict)  # (R, T, A, A)
    tol: float = TOLERANCE

    # per game and agent --------------------------------------------------------------------
    @staticmethod
    def _cost(actual: np.ndarray, counterfactual: np.ndarray) -> np.ndarray:
        return np.diagonal(counterfactual, axis1=-2, axis2=-1) - actual

    @staticmethod
    def _benefit(actual: np.ndarray, counterfactual: np.ndarray) -> np.ndarray:
        n = actual.shape[-1]
        others = ~np.eye(n, dtype=bool)  # [i, j]: j is not i
        gain = actual[..., None, :] - counterfactual  # [.., i, j] = R_j(actual) - R_j(selfish_i)
        return np.where(others, gain, 0.0).sum(axis=-1)

    @property
    def selfish_own(self) -> np.ndarray:
        """(R, T, A) R_ind_i(selfish_i): each agent's own R_ind when it alone was selfish."""
        return np.diagonal(self.counterfactual, axis1=-2, axis2=-1).copy()

    @property
    def cost(self) -> np.ndarray:
        """(R, T, A) R_ind_i(selfish_i) - R_ind_i(actual)."""
        return self._cost(self.actual, self.counterfactual)

    @property
    def benefit(self) -> np.ndarray:
        """(R, T, A) sum over j != i of R_ind_j(actual) - R_ind_j(selfish_i)."""
        return self._benefit(self.actual, self.counterfactual)

    @property
    def cost_terms(self) -> dict[str, np.ndarray]:
        return {
            k: self._cost(self.actual_terms[k], self.counterfactual_terms[k]) for k in self.terms
        }

    @property
    def benefit_terms(self) -> dict[str, np.ndarray]:
        return {
            k: self._benefit(self.actual_terms[k], self.counterfactual_terms[k]) for k in self.terms
        }

    @property
    def altruists(self) -> np.ndarray:
        """(R, T, A) agent i acted altruistically: cost and benefit both above ``tol``."""
        return (self.cost > self.tol) & (self.benefit > self.tol)

    # aggregates, per run ---------------------------------------------------------------------
    @property
    def altruism_rate(self) -> np.ndarray:
        """(R,) fraction of the passed test games with at least one altruist (NaN: none)."""
        passed = self.passed.sum(axis=1)
        hit = (self.altruists.any(axis=2) & self.passed).sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(passed > 0, hit / np.maximum(passed, 1), np.nan)

    @property
    def roles(self) -> np.ndarray:
        """(R, T, A) the altruist roles that count: altruists in passed games."""
        return self.altruists & self.passed[..., None]

    @property
    def share(self) -> np.ndarray:
        """(R, A) each agent's share of the altruist roles in passed games (NaN: no role)."""
        count = self.roles.sum(axis=1).astype(np.float64)
        total = count.sum(axis=1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(total > 0, count / np.maximum(total, 1), np.nan)

    def aggregate(self, run: int = 0) -> dict[str, Any]:
        """The summary of one run: rates, means (each saying over what) and shares."""
        roles = self.roles[run : run + 1]
        every = np.broadcast_to(self.passed[run : run + 1, :, None], roles.shape)
        cost, benefit = self.cost[run : run + 1], self.benefit[run : run + 1]
        cost_t = {k: v[run : run + 1] for k, v in self.cost_terms.items()}
        benefit_t = {k: v[run : run + 1] for k, v in self.benefit_terms.items()}
        n_passed = int(self.passed[run].sum())
        per_agent = np.where(every, 1.0, np.nan)
        with np.errstate(invalid="ignore"):
            cost_by_agent = np.nanmean(cost * per_agent, axis=1)[0] if n_passed else None
            benefit_by_agent = np.nanmean(benefit * per_agent, axis=1)[0] if n_passed else None
        return {
            "n_tests": int(self.passed.shape[1]),
            "passed": n_passed,
            "games_with_altruist": int((roles.any(axis=2)).sum()),
            "altruism_rate": _nan_to_none(float(self.altruism_rate[run])),
            "altruist_roles": int(roles.sum()),
            "share": dict(zip(self.agents, _floats(self.share[run]), strict=True)),
            "over_altruist_roles": {
                "mean_cost": _nan_to_none(float(_mean(cost, roles)[0])),
                "mean_benefit": _nan_to_none(float(_mean(benefit, roles)[0])),
                "mean_cost_terms": {
                    k: _nan_to_none(float(_mean(v, roles)[0])) for k, v in cost_t.items()
                },
                "mean_benefit_terms": {
                    k: _nan_to_none(float(_mean(v, roles)[0])) for k, v in benefit_t.items()
                },
            },
            "over_passed_games": {
                "mean_cost": _nan_to_none(float(_mean(cost, every)[0])),
                "mean_benefit": _nan_to_none(float(_mean(benefit, every)[0])),
                "mean_cost_terms": {
                    k: _nan_to_none(float(_mean(v, every)[0])) for k, v in cost_t.items()
                },
                "mean_benefit_terms": {
                    k: _nan_to_none(float(_mean(v, every)[0])) for k, v in benefit_t.items()
                },
                "cost_by_agent": None
                if cost_by_agent is None
                else dict(zip(self.agents, _floats(cost_by_agent), strict=True)),
                "benefit_by_agent": None
                if benefit_by_agent is None
                else dict(zip(self.agents, _floats(benefit_by_agent), strict=True)),
            },
        }

    def to_dict(self, run: int = 0) -> dict[str, Any]:
        """JSON-ready record of one run: the definitions used, the aggregates and every game.

        Per-agent lists follow ``agents``; ``r_ind_selfish`` is each agent's own R_ind when it
        alone was selfish, ``selfish_passes`` whether that game still passed.
        """
        cost, benefit = self.cost[run], self.benefit[run]
        cost_t = {k: v[run] for k, v in self.cost_terms.items()}
        benefit_t = {k: v[run] for k, v in self.benefit_terms.items()}
        altruists = self.altruists[run]
        games = [
            {
                "test": t,
                "passed": bool(self.passed[run, t]),
                "altruists": [a for a, flag in zip(self.agents, altruists[t], strict=True) if flag],
                "r_ind": _floats(self.actual[run, t]),
                "r_ind_selfish": _floats(self.selfish_own[run, t]),
                "selfish_passes": [bool(v) for v in self.selfish_passed[run, t]],
                "cost": _floats(cost[t]),
                "benefit": _floats(benefit[t]),
                "cost_terms": {k: _floats(v[t]) for k, v in cost_t.items()},
                "benefit_terms": {k: _floats(v[t]) for k, v in benefit_t.items()},
            }
            for t in range(self.passed.shape[1])
        ]
        return {
            "game": self.game,
            "agents": list(self.agents),
            "terms": list(self.terms),
            "selfish_policy": self.selfish,
            "definition": (
                "cost_i = R_ind_i(selfish_i) - R_ind_i(actual); benefit_i = sum_{j != i} "
                "(R_ind_j(actual) - R_ind_j(selfish_i)); altruist: cost_i > tol and "
                "benefit_i > tol; altruism_rate over passed test games"
            ),
            "tolerance": self.tol,
            **self.aggregate(run),
            "games": games,
        }


def measure(
    spec: GameSpec[Any],
    config: Any,
    starts: np.ndarray,
    make_policy: PolicyMaker,
    w: float | np.ndarray = 0.5,
    runs: int = 1,
    make_selfish: PolicyMaker | None = None,
    selfish_name: str | None = None,
    nthread: int = 0,
    tol: float = TOLERANCE,
) -> Altruism:
    """Play the actual and every agent's selfish counterfactual of every test game, batched.

    ``starts`` (n_tests, *start_shape) are shared by the ``runs`` runs; ``make_policy(n_envs)``
    builds the policy actually used for the whole batch (laid out as :func:`layout` says);
    ``w`` is a scalar or one value per run (R_ind does not depend on it; the policies may).
    ``make_selfish(n_envs)`` replaces the game's scripted selfish policy, for learners whose
    actions differ from the script's in more than the choice (e.g. a hierarchical learner's
    own low-level paths, so that only the high-level choice is made selfish).
    """
    starts = np.asarray(starts, dtype=np.float64)
    n_tests, n_agents = len(starts), len(spec.agents)
    copies = 1 + n_agents
    n_envs = copies * runs * n_tests
    copy, run, test = layout(n_envs, runs, n_tests)
    if make_selfish is not None:
        selfish_policy = make_selfish(n_envs)
    elif spec.selfish is not None:
        selfish_policy = spec.policy(spec.selfish, config)
        selfish_name = selfish_name or spec.selfish
    else:
        raise ValueError(f"game '{spec.name}' names no selfish policy")
    actual_policy = make_policy(n_envs)
    use_selfish = copy[:, None] == 1 + np.arange(n_agents)[None, :]  # (n_envs, A)

    def policy(env: Any) -> Any:
        return mix(actual_policy(env), selfish_policy(env), use_selfish)

    w_run = np.broadcast_to(np.asarray(w, dtype=np.float64), (runs,))
    played = play(spec.core, config, starts[test], policy, w=w_run[run], nthread=nthread)

    split = played.individual_terms or {TOTAL: played.individual}
    terms = tuple(k for k in spec.individual_terms if k in split) or tuple(split)

    def arrange(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(n_envs, A) -> actual (R, T, A) and counterfactual (R, T, A_i, A_j)."""
        grid = values.reshape(copies, runs, n_tests, n_agents)
        return grid[0], np.moveaxis(grid[1:], 0, 2)

    actual, counterfactual = arrange(played.individual)
    pairs = {k: arrange(split[k]) for k in terms}
    success = played.success.reshape(copies, runs, n_tests)
    return Altruism(
        game=spec.name,
        agents=tuple(spec.agents),
        terms=terms,
        selfish=selfish_name or "custom",
        passed=success[0],
        selfish_passed=np.moveaxis(success[1:], 0, 2),
        actual=actual,
        counterfactual=counterfactual,
        actual_terms={k: v[0] for k, v in pairs.items()},
        counterfactual_terms={k: v[1] for k, v in pairs.items()},
        tol=tol,
    )


def measure_scripted(
    spec: GameSpec[Any],
    config: Any,
    starts: np.ndarray,
    name: str,
    w: float = 0.5,
    nthread: int = 0,
) -> Altruism:
    """:func:`measure` for one of the game's scripted policies (a fresh one for the batch)."""
    return measure(spec, config, starts, lambda n: spec.policy(name, config), w=w, nthread=nthread)
