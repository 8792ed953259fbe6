"""Hierarchical FACL (SPEC 1): frozen low-level heading policies chosen by high-level FACLs.

Three reusable pieces, all batched (no Python loops over environments, agents or rules):

- :class:`SlotFACL`: FACL whose transitions arrive in *slots* (one per environment and agent)
  mapped onto learners. Several slots may share one learner (the room's single HLP, or several
  games per run); their updates are summed with ``np.add.at``, all computed from the weights
  before the call. With one slot per learner this is exactly :class:`training.learners.facl.FACL`.
- Low-level policies (:func:`train_llp`, :class:`LowLevelPolicies`): input (x, y), output a
  heading. Each is a FACL trained on the game's own robots to reach one goal, with the shaping
  reward ``d(t) - d(t+1)`` per control step and ``arrival_reward`` on arrival, gamma 0.9, alpha
  0.1, beta 0.05 (SPEC). The heading is measured from the bearing of the goal seen from the
  field centre and limited to +-pi around it, so the only place the heading must jump (a policy
  that is smooth in x and y cannot wind round its goal) is behind the goal as seen from the
  field; with the goal on the field's edge that is outside the field. Trained LLPs are cached
  in ``cache`` under a hash of everything that affects them, and reused.
- :func:`game_llps`: a game's LLPs memoised per (game config, LLP settings); the game says only
  what differs (:class:`LLPTask`: goals, mover, starts, and the config fields that key them).
- :class:`HighLevelPolicy`: per-slot decision bookkeeping for an HLP. ``decide`` is called
  every decision period for the slots that decide; the reward a slot collects until its next
  decision (or the end of its episode) is summed, and the TD step is discounted once per
  decision: ``delta = sum(r) + gamma V(s_next) - V(s)``, with V(s_next) = 0 at the episode end.

The mover protocol the LLP trainer needs from a game batch: ``n_envs``, ``reset(ids, starts)``,
``agent_xy() -> (n_envs, n_agents, 2)`` and ``move(heading, moving, ids)``.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from types import ModuleType
from typing import Any, Protocol

import mujoco
import numpy as np

from altruism_mj.config import setting, to_dict
from altruism_mj.models import model_path
from training.learners.facl import FACL, check_finite
from training.learners.fuzzy import FuzzyGrid

LLP_FORMAT = 1  # bump when the LLP training procedure changes, to invalidate the cache


class SlotFACL:
    """FACL over ``n_learners`` learners, fed by slots that each name their learner."""

    def __init__(
        self,
        grid: FuzzyGrid,
        n_learners: int,
        *,
        gamma: np.ndarray,
        sigma: np.ndarray,
        alpha: float,
        beta: float,
        output_limits: tuple[float, float],
        clip_exploration: bool = True,
        kernels: str = "numpy",
    ):
        self.core = FACL(
            grid,
            n_learners,
            gamma=gamma,
            sigma=sigma,
            alpha=alpha,
            beta=beta,
            output_limits=output_limits,
            clip_exploration=clip_exploration,
            kernels=kernels,
        )
        self.grid = grid
        self.n_rules = grid.n_rules
        #: the compiled kernels run (training.learners.kernels); each method below names its
        #: numpy reference, which runs otherwise
        self.compiled = kernels == "numba"

    @property
    def actor(self) -> np.ndarray:
        return self.core.actor

    @property
    def critic(self) -> np.ndarray:
        return self.core.critic

    def fire(self, x: np.ndarray, learner: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Flat indices into the weight tables and strengths, (n_slots, 2^n) each."""
        if self.compiled:
            learner = np.asarray(learner, dtype=np.int64)
            index = np.empty((len(learner), self.grid.n_fired), dtype=np.int64)
            strength = np.empty((len(learner), self.grid.n_fired))
            args = self.grid.kernel_args
            x = np.asarray(x, dtype=np.float64)
            self.core._kernels.fire(x, *args, learner, self.n_rules, index, strength)
            return index, strength
        index, strength = self.grid.fire(x)
        return index + (np.asarray(learner) * self.n_rules)[:, None], strength

    # One numpy call per step where possible (these run every control step): np.add.reduce
    # and FACL.clip are the same arithmetic as .sum and np.clip without their Python wrappers.
    def output(self, flat: np.ndarray, strength: np.ndarray) -> np.ndarray:
        """Greedy output of each slot, clipped to the output limits."""
        if self.compiled:
            return self._read(self.core.actor, flat, strength, clip=True)
        u = np.add.reduce(self.core.actor.ravel().take(flat) * strength, axis=1)
        return self.core.clip(u)

    def value(self, flat: np.ndarray, strength: np.ndarray) -> np.ndarray:
        """V(s) of each slot."""
        if self.compiled:
            return self._read(self.core.critic, flat, strength, clip=False)
        return np.add.reduce(self.core.critic.ravel().take(flat) * strength, axis=1)

    def _read(
        self, table: np.ndarray, flat: np.ndarray, strength: np.ndarray, clip: bool
    ) -> np.ndarray:
        """The kernel of :meth:`output` (``clip``) and :meth:`value`."""
        out = np.empty(len(flat))
        lo, hi = self.core.output_limits
        kernels = self.core._kernels
        kernels.read(table.reshape(-1), flat, strength, float(lo), float(hi), clip, out)
        return out

    def explore(self, u: np.ndarray, learner: np.ndarray, noise: np.ndarray) -> np.ndarray:
        """u' = u + sigma N(0, 1), clipped, with each slot's learner's sigma."""
        return self.core.clip(u + self.core.sigma[learner] * noise)

    def exploration(
        self, u: np.ndarray, taken: np.ndarray, learner: np.ndarray, noise: np.ndarray
    ) -> np.ndarray:
        """:meth:`FACL.exploration` with each slot's learner's sigma."""
        if self.core.clip_exploration:
            return taken - u
        return self.core.sigma[learner] * noise

    def explore_both(
        self, u: np.ndarray, learner: np.ndarray, noise: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`explore` and :meth:`exploration` in one: u' and the exploration term."""
        if not self.compiled:
            taken = self.explore(u, learner, noise)
            return taken, self.exploration(u, taken, learner, noise)
        taken, explored = np.empty(len(u)), np.empty(len(u))
        lo, hi = self.core.output_limits
        core = self.core
        learner = np.asarray(learner, dtype=np.int64)
        clip = core.clip_exploration
        core._kernels.explore(
            u, core.sigma, learner, noise, float(lo), float(hi), clip, taken, explored
        )
        return taken, explored

    def update(
        self,
        flat: np.ndarray,
        strength: np.ndarray,
        reward: np.ndarray,
        value_next: np.ndarray,
        exploration: np.ndarray,
        learner: np.ndarray,
    ) -> np.ndarray:
        """One TD step per slot (value_next already 0 where terminal); returns delta."""
        if self.compiled:
            core, delta = self.core, np.empty(len(flat))
            core._kernels.slot_update(
                core.actor.reshape(-1),
                core.critic.reshape(-1),
                flat,
                strength,
                np.asarray(reward, dtype=np.float64),
                core.gamma,
                np.asarray(learner, dtype=np.int64),
                np.asarray(value_next, dtype=np.float64),
                np.asarray(exploration, dtype=np.float64),
                core.alpha,
                core.beta,
                delta,
            )
            return delta
        delta = reward + self.core.gamma[learner] * value_next - self.value(flat, strength)
        np.add.at(self.core.critic.ravel(), flat, (self.core.alpha * delta)[:, None] * strength)
        step = self.core.beta * delta * exploration
        np.add.at(self.core.actor.ravel(), flat, step[:, None] * strength)
        return delta


# low-level policies ---------------------------------------------------------------------------
@dataclass(frozen=True)
class LLPConfig:
    """How the low-level heading policies are trained (SPEC 1 and 2.2; the rest is assumed)."""

    mfs: int = setting(9, "membership functions per input (x, y): 9 x 9 = 81 rules", lo=2)
    gamma: float = setting(0.9, "discount per control step (SPEC: 0.9)", lo=0.0, hi=1.0)
    alpha: float = setting(0.1, "critic learning rate (SPEC: 0.1)", lo=0.0)
    beta: float = setting(0.05, "actor learning rate (SPEC: 0.05)", lo=0.0)
    sigma: float = setting(0.5, "exploration noise on the heading, rad", lo=0.0)
    episodes: int = setting(
        600, "training games per LLP (every agent of a game is one learning episode)", lo=1
    )
    games: int = setting(32, "games played side by side, all updating the one LLP", lo=1)
    arrival_reward: float = setting(10.0, "terminal reward on arrival (SPEC: 10)")
    seed: int = setting(12345, "seed of the LLP trainings (LLPs are shared by every run)", lo=0)
    cache: str = setting(
        "~/.cache/altruism-mj/llp",
        "folder of trained LLPs, keyed by a hash of what affects them; '' disables the cache",
    )


class Mover(Protocol):
    n_envs: int

    def reset(self, ids: np.ndarray, starts: np.ndarray) -> None: ...
    def agent_xy(self) -> np.ndarray: ...
    def move(
        self, heading: np.ndarray, moving: np.ndarray, ids: np.ndarray | None = None
    ) -> None: ...


@dataclass
class LowLevelPolicies:
    """Frozen heading policies over one (x, y) grid: actor rows (n_llp, n_rules) and frames."""

    grid: FuzzyGrid
    actor: np.ndarray  # (n_llp, n_rules)
    centre: np.ndarray  # (n_llp,) heading of output 0, rad
    names: tuple[str, ...]
    #: "numba": :meth:`heading` is one compiled kernel; "numpy": the reference below
    kernels: str = "numpy"

    def heading(self, which: np.ndarray, xy: np.ndarray) -> np.ndarray:
        """Greedy heading of LLP ``which`` (...,) at positions ``xy`` (..., 2), rad."""
        if self.kernels == "numba":  # every control step: a few calls, the kernel writing out
            rows = np.ascontiguousarray(which, dtype=np.int64)
            out = np.empty(rows.shape)
            _learner_kernels().headings(
                np.ascontiguousarray(xy, dtype=np.float64),
                *self.grid.kernel_args,
                rows,
                np.ascontiguousarray(self.actor),
                self.centre,
                np.pi,
                out,
            )
            return out
        shape = np.shape(which)
        index, strength = self.grid.fire(xy.reshape(-1, 2))
        rows = np.asarray(which).reshape(-1)
        u = np.add.reduce(self.actor[rows[:, None], index] * strength, axis=1)
        np.maximum(u, -np.pi, out=u)  # np.clip(u, -pi, pi) without its Python wrapper
        np.minimum(u, np.pi, out=u)
        u += self.centre[rows]
        return u.reshape(shape)


@functools.cache
def _learner_kernels() -> ModuleType:
    """:mod:`training.learners.kernels`, imported on first use (numba's import is 0.3 s)."""
    from training.learners import kernels

    return kernels


def segment_reaches(x0: np.ndarray, x1: np.ndarray, goal: np.ndarray, radius: float) -> np.ndarray:
    """Whether the straight segments x0 -> x1 (..., 2) pass within ``radius`` of ``goal``."""
    seg, rel = x1 - x0, goal - x0
    length2 = np.maximum((seg * seg).sum(-1), 1e-12)
    along = np.clip((rel * seg).sum(-1) / length2, 0.0, 1.0)
    gap = rel - along[..., None] * seg
    return (gap * gap).sum(-1) <= radius * radius


def llp_key(settings: LLPConfig, goal: Sequence[float], context: Mapping[str, Any]) -> str:
    """Cache key: a hash of the LLP settings (but the cache folder), goal, game context and
    MuJoCo version. The version is in it because an LLP's training amplifies last-bit
    differences (the contact room's go LLP differs in 12 of 36 weights, by up to 0.10, between
    two machines: docs/room_contact.md), and MuJoCo promises no bit-identity across versions."""
    data = {k: v for k, v in asdict(settings).items() if k != "cache"}
    payload = {
        "format": LLP_FORMAT,
        "llp": data,
        "goal": [float(g) for g in goal],
        "mujoco": mujoco.__version__,
        **context,
    }
    text = json.dumps(payload, sort_keys=True, default=list)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def train_llp(
    settings: LLPConfig,
    make_mover: Callable[[int], Mover],
    sample_starts: Callable[[np.random.Generator, int], np.ndarray],
    goal: Sequence[float],
    ranges: Sequence[tuple[float, float]],
    radius: float,
    max_steps: int,
    seed: np.random.SeedSequence,
) -> tuple[np.ndarray, float]:
    """Train one LLP to reach ``goal``; returns its actor row (n_rules,) and heading centre.

    ``games`` games run side by side and every agent in them drives with the one LLP (shared
    learner). An agent's episode ends on arrival (terminal) or at ``max_steps`` (truncated: the
    last step bootstraps); a game restarts when all its agents are done.
    """
    target = np.asarray(goal, dtype=np.float64)
    grid = FuzzyGrid(ranges, settings.mfs)
    centre_xy = np.array([(lo + hi) / 2 for lo, hi in ranges])
    centre = float(np.arctan2(*(target - centre_xy)[::-1]))
    mover = make_mover(settings.games)
    n = settings.games
    rng = np.random.default_rng(seed)
    first = sample_starts(rng, n)
    k = first.shape[1]
    learner = np.zeros(n * k, dtype=np.int64)
    facl = SlotFACL(
        grid,
        1,
        gamma=np.array([settings.gamma]),
        sigma=np.array([settings.sigma]),
        alpha=settings.alpha,
        beta=settings.beta,
        output_limits=(-np.pi, np.pi),
    )
    ids = np.arange(n)
    mover.reset(ids, first)
    started = n
    live = np.ones(n, dtype=bool)  # games still playing an episode
    moving = np.ones((n, k), dtype=bool)
    steps = np.zeros(n, dtype=np.int64)
    xy = mover.agent_xy()
    while live.any():
        flat, strength = facl.fire(xy.reshape(-1, 2), learner)
        u = facl.output(flat, strength)
        taken = facl.explore(u, learner, rng.standard_normal(n * k))
        heading = (centre + taken).reshape(n, k)
        active = np.flatnonzero(live)
        mover.move(heading, moving, active)
        xy_next = mover.agent_xy()
        steps[active] += 1
        arrived = segment_reaches(xy, xy_next, target, radius) & moving
        d0 = np.linalg.norm(xy - target, axis=-1)
        d1 = np.linalg.norm(xy_next - target, axis=-1)
        reward = d0 - d1 + settings.arrival_reward * arrived
        flat_next, strength_next = facl.fire(xy_next.reshape(-1, 2), learner)
        value_next = np.where(arrived.ravel(), 0.0, facl.value(flat_next, strength_next))
        learning = moving.ravel()
        facl.update(
            flat[learning],
            strength[learning],
            reward.ravel()[learning],
            value_next[learning],
            (taken - u)[learning],
            learner[learning],
        )
        moving &= ~arrived
        over = live & (~moving.any(axis=1) | (steps >= max_steps))
        if over.any():
            done = np.flatnonzero(over)
            again = done[: max(0, settings.episodes - started)]
            live[done[len(again) :]] = False
            moving[done[len(again) :]] = False
            if len(again):
                mover.reset(again, sample_starts(rng, len(again)))
                moving[again] = True
                steps[again] = 0
                started += len(again)
            xy_next = mover.agent_xy()
        xy = xy_next
    return facl.actor[0].copy(), centre


def load_or_train_llps(
    settings: LLPConfig,
    names: Sequence[str],
    goals: np.ndarray,
    make_mover: Callable[[int], Mover],
    sample_starts: Callable[[np.random.Generator, int], np.ndarray],
    ranges: Sequence[tuple[float, float]],
    radius: float,
    max_steps: int,
    context: Mapping[str, Any],
) -> LowLevelPolicies:
    """The LLPs for ``goals`` (n_llp, 2): from the cache when there, else trained and cached.

    ``context`` must hold everything about the game that changes the LLPs (physics, robot,
    speed, field); it goes into the cache key with the LLP settings and the goal.
    """
    grid = FuzzyGrid(ranges, settings.mfs)
    folder = Path(os.path.expanduser(settings.cache)) if settings.cache else None
    rows, centres = [], []
    seeds = np.random.SeedSequence(settings.seed).spawn(len(names))
    for name, goal, seed in zip(names, goals, seeds, strict=True):  # one per LLP, not per env
        key = llp_key(settings, goal, {**context, "name": name, "ranges": list(ranges)})
        path = folder / f"{key}.npz" if folder else None
        if path is not None and path.is_file():
            with np.load(path) as saved:
                rows.append(saved["actor"])
                centres.append(float(saved["centre"]))
            continue
        actor, centre = train_llp(
            settings, make_mover, sample_starts, goal, ranges, radius, max_steps, seed
        )
        rows.append(actor)
        centres.append(centre)
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.npz")
            np.savez(tmp, actor=actor, centre=centre, key=json.dumps({"name": name, **context}))
            tmp.replace(path)
    return LowLevelPolicies(grid, np.stack(rows), np.array(centres), tuple(names))


class LLPGame(Protocol):
    """What the LLP memo reads of a game config (hashable: it keys the memo)."""

    @property
    def robot(self) -> str: ...

    @property
    def max_steps(self) -> int: ...


@dataclass(frozen=True)
class LLPTask:
    """What one game says about its LLPs; training, caching and memoising them is shared."""

    names: tuple[str, ...]
    goals: np.ndarray  # (n_llp, 2), in the order of names
    radius: float  # arrival radius, m
    ranges: Sequence[tuple[float, float]]  # the (x, y) input ranges
    make_mover: Callable[[int], Mover]
    sample_starts: Callable[[np.random.Generator, int], np.ndarray]
    context: Mapping[str, Any]  # see llp_context


def llp_context(game: LLPGame, fields: Sequence[str], /, **extra: Any) -> dict[str, Any]:
    """What about ``game`` changes its LLPs, for the cache key: the config ``fields`` named, the
    robot (by file content, so an edited model retrains) and ``extra``."""
    robot = model_path("robots", game.robot)
    context = {k: v for k, v in to_dict(game).items() if k in fields}
    context["robot"] = hashlib.sha256(robot.read_bytes()).hexdigest()[:16]
    return {**context, **extra}


_LLP_MEMO: dict[tuple[LLPGame, LLPConfig], LowLevelPolicies] = {}


def game_llps(game: LLPGame, settings: LLPConfig, task: Callable[[], LLPTask]) -> LowLevelPolicies:
    """The LLPs of ``game``: memoised per (game config, LLP settings), else from the disk cache,
    else trained; ``task`` is only built on a memo miss."""
    key = (game, settings)
    if key not in _LLP_MEMO:
        t = task()
        _LLP_MEMO[key] = load_or_train_llps(
            settings,
            t.names,
            t.goals,
            t.make_mover,
            t.sample_starts,
            t.ranges,
            t.radius,
            game.max_steps,
            t.context,
        )
    return _LLP_MEMO[key]


def llp_success(
    llps: LowLevelPolicies,
    which: int,
    mover: Mover,
    starts: np.ndarray,
    goal: np.ndarray,
    radius: float,
    max_steps: int,
) -> np.ndarray:
    """Drive greedily from ``starts`` (n_envs, n_agents, 2); (n_envs, n_agents) reached goal."""
    n, k = starts.shape[:2]
    mover.reset(np.arange(n), starts)
    moving = np.ones((n, k), dtype=bool)
    reached = np.zeros((n, k), dtype=bool)
    xy = mover.agent_xy()
    which_all = np.full((n, k), which)
    for _ in range(max_steps):
        mover.move(llps.heading(which_all, xy), moving)
        xy_next = mover.agent_xy()
        arrived = segment_reaches(xy, xy_next, goal, radius) & moving
        reached |= arrived
        moving &= ~arrived
        xy = xy_next
        if not moving.any():
            break
    return reached


# high-level policy ----------------------------------------------------------------------------
class HighLevelPolicy:
    """Decision bookkeeping of an HLP: pending transitions, summed rewards, TD per decision."""

    def __init__(self, facl: SlotFACL, learner: np.ndarray, order: np.ndarray | None = None):
        self.facl = facl
        self.learner = np.asarray(learner, dtype=np.int64)
        #: None: the TD steps of one call are all computed from the weights before it and
        #: summed (synchronous). Otherwise each slot's rank: slots of rank k update after those
        #: of rank k - 1, from the weights those left (sequential; slots of one rank that share
        #: a learner are still summed).
        self.order = None if order is None else np.asarray(order, dtype=np.int64)
        n_slots, n_fired = len(self.learner), facl.grid.n_fired
        self.flat = np.zeros((n_slots, n_fired), dtype=np.int64)
        self.strength = np.zeros((n_slots, n_fired))
        self.exploration = np.zeros(n_slots)
        self.pending = np.zeros(n_slots, dtype=bool)
        self.collected = np.zeros(n_slots)
        self.output = np.zeros(n_slots)  # the output last taken by each slot
        self.decisions = 0  # decision rounds so far, to name where a training diverged
        self._kept: tuple[Any, ...] | None = None  # see _kernel_tables
        self.describe: Callable[[np.ndarray], str] = lambda slots: (
            f"learner(s) {sorted({int(x) for x in self.learner[slots]})}"
        )

    def _check(self, values: np.ndarray, slots: np.ndarray, what: str) -> None:
        check_finite(values, self.decisions, lambda bad: self.describe(slots[bad]), what)

    def collect(self, reward: np.ndarray) -> None:
        """Add this control step's reward (n_slots,) to each slot's current interval."""
        self.collected += reward

    def decide(self, obs: np.ndarray, deciding: np.ndarray, noise: np.ndarray | None) -> np.ndarray:
        """New decisions for the slots in ``deciding``; returns every slot's output taken.

        First closes each deciding slot's previous decision with a TD step towards the value of
        ``obs`` (its new state). ``noise`` (n_slots,) standard normal, or None to act greedily
        without learning.
        """
        if noise is not None and self.facl.compiled:
            return self._decide_compiled(obs, deciding, noise)
        slots = np.flatnonzero(deciding)
        if not len(slots):
            return self.output
        learner = self.learner[slots]
        flat, strength = self.facl.fire(obs[slots], learner)
        if noise is not None:
            closing = self.pending[slots]
            if np.count_nonzero(closing):
                self._td(slots[closing], flat[closing], strength[closing])
        u = self.facl.output(flat, strength)
        if noise is None:
            taken, explored = u, np.zeros(len(slots))
        else:
            taken, explored = self.facl.explore_both(u, learner, noise[slots])
        self._check(taken, slots, "HLP output")
        self.decisions += 1
        self.flat[slots], self.strength[slots] = flat, strength
        self.exploration[slots] = explored
        self.pending[slots] = noise is not None
        self.collected[slots] = 0.0
        self.output[slots] = taken
        return self.output

    def _decide_compiled(self, obs: np.ndarray, deciding: np.ndarray, noise: np.ndarray):
        """:meth:`decide` while learning, in one kernel (``kernels.decide``): the same numbers,
        and the same errors, raised here from what the kernel reports."""
        core = self.facl.core
        kept = self._kept  # the kernels' arguments (see _kernel_tables), checked inline
        if kept is None or kept[0] is not core.actor or kept[1] is not core.critic:
            kept = self._kernel_tables()
        k = core._kernels.decide(
            obs if obs.dtype == np.float64 else obs.astype(np.float64), deciding, noise, *kept[2]
        )
        self.decided(k)
        return self.output

    def decided(self, k: int) -> None:
        """The bookkeeping after the compiled ``decide`` (``kernels.decide``) returned ``k``,
        here or inside a fused control step: one more decision round where slots decided, or
        the error the numpy path raises where the kernel reported non-finite values."""
        if k < 0:  # a non-finite TD error, or output (see the kernel)
            failed_values, failed_slots = self._failure_report()
            n_slots = len(self.learner)
            outputs = k < -1 - n_slots
            bad = -1 - k - (n_slots if outputs else 0)
            what = "HLP output" if outputs else "TD error"
            self._check(failed_values[:bad], failed_slots[:bad], what)
        if k:
            self.decisions += 1

    def _failure_report(self) -> tuple[np.ndarray, np.ndarray]:
        """Where the compiled decide and finish report non-finite values: (values, slots)."""
        if self._kept is None:
            self._kernel_tables()
        assert self._kept is not None
        return self._kept[4]

    def finished(self, k: int) -> None:
        """The error the numpy path raises where the compiled ``finish`` (``kernels.finish``)
        returned ``k`` < 0, here or inside a fused control step."""
        if k < 0:  # a non-finite TD error (see the kernel)
            failed_values, failed_slots = self._failure_report()
            self._check(failed_values[: -1 - k], failed_slots[: -1 - k], "TD error")

    def finish(self, ending: np.ndarray) -> None:
        """Terminal TD step (V(s') = 0) for the slots in ``ending`` that have a decision open."""
        if self.facl.compiled:
            self._finish_compiled(ending)
            return
        slots = np.flatnonzero(ending & self.pending)
        if len(slots):
            self._td(slots, None, None)
        self.pending[ending] = False
        self.collected[ending] = 0.0

    def kernel_arguments(self) -> tuple[tuple[Any, ...], tuple[Any, ...]]:
        """The arguments of the compiled ``decide`` after its first three (the inputs, the
        deciding mask, the noise) and of ``finish`` after its first (the ending mask), for a
        fused control step that calls them inside its own kernel: the same arrays while the
        learner's tables are."""
        kept = self._kept
        core = self.facl.core
        if kept is None or kept[0] is not core.actor or kept[1] is not core.critic:
            kept = self._kernel_tables()
        return kept[2], kept[3]

    def _kernel_tables(self) -> tuple[Any, ...]:
        """The compiled decide's and finish's arguments besides their inputs, kept in ``_kept``
        while the learner's tables are the same arrays (the callers check, so that a decision
        round is a few calls): (actor, critic, decide's, finish's, the error report). Every
        array among them is written in place; the learner's numbers (alpha, beta, the output
        limits) are read here, once: a FACL sets them at its construction only."""
        facl, core, n_slots = self.facl, self.facl.core, len(self.learner)
        failed = (np.empty(n_slots), np.empty(n_slots, dtype=np.int64))  # values, slots
        actor, critic = core.actor.reshape(-1), core.critic.reshape(-1)
        lo, hi = core.output_limits
        ranked = self.order is not None
        rank = self.order if self.order is not None else self.learner
        bookkeeping = (self.flat, self.strength, self.exploration, self.pending, self.collected)
        decide = (
            *facl.grid.kernel_args, self.learner, facl.n_rules, actor, critic, core.gamma,
            core.sigma, core.alpha, core.beta, float(lo), float(hi), core.clip_exploration,
            rank, ranked, *bookkeeping, self.output, *failed,
        )  # fmt: skip
        finish = (
            self.learner, rank, ranked, actor, critic, core.gamma, core.alpha, core.beta,
            *bookkeeping, *failed,
        )  # fmt: skip
        self._kept = (core.actor, core.critic, decide, finish, failed)
        return self._kept

    def _finish_compiled(self, ending: np.ndarray) -> None:
        """:meth:`finish` in one kernel (``kernels.finish``): the same numbers and errors."""
        core = self.facl.core
        kept = self._kept  # as in _decide_compiled
        if kept is None or kept[0] is not core.actor or kept[1] is not core.critic:
            kept = self._kernel_tables()
        self.finished(core._kernels.finish(np.asarray(ending, dtype=np.bool_), *kept[3]))

    def _td(
        self, slots: np.ndarray, flat_next: np.ndarray | None, strength_next: np.ndarray | None
    ) -> None:
        """Close the open decisions of ``slots``: one TD step each towards V(s_next) (the fired
        rules of the new states), or towards 0 at an episode's end (``flat_next`` None)."""
        groups: list[np.ndarray] = [np.arange(len(slots))]
        if self.order is not None:  # sequential: rank by rank (a few ranks: the agents)
            rank = self.order[slots]
            groups = [np.flatnonzero(rank == k) for k in np.unique(rank)]
        for group in groups:
            c = slots[group]
            if flat_next is None or strength_next is None:
                value_next = np.zeros(len(c))
            else:
                value_next = self.facl.value(flat_next[group], strength_next[group])
            delta = self.facl.update(
                self.flat[c],
                self.strength[c],
                self.collected[c],
                value_next,
                self.exploration[c],
                self.learner[c],
            )
            self._check(delta, c, "TD error")
