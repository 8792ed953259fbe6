"""Continuous Hallway (SPEC 2.1): two agents race down a 15 m hall; they are paid in full only
if they cross the finish line together.

Agents: ``sharon`` and ``diana``, each a 1 kg slider (a = F/m - b v, b = 0.1) driven by a force
in [-3, 3] N, held over ``control_period``.

Rewards, per control step and agent (``info`` terms; they sum exactly to the reward):
- ``progress``: w * (decrease of own distance to the finish line);
- ``proximity``: (1 - w) * 0.01 * exp(-(d_partner / 0.1)^2), d_partner measured after the step;
- ``finish_together``: +15 to both when the first agent crosses with the partner within 0.3 m;
- ``finish_alone``: +3 to each agent that crosses when the pair is not together.

Individual reward R_ind (each agent's own, no ``w`` and no team part; the altruism measures
compare it between the actual and the selfish games): the agent's own unweighted progress
(decrease of its distance to the line, capped at the line) plus its own terminal reward (+15
together, +3 alone, 0 for an agent that had not crossed when its partner crossed alone). Its
terms (``GameStep.individual_terms``, summing to it exactly in this order) are ``progress``
(unweighted), ``finish_together`` and ``finish_alone``. The shaping ``proximity`` term is not
part of R_ind: it is a team-shaping reward, weighted by (1 - w).
Summed over an episode, ``progress`` is the distance an agent covered towards the line, so a
leader that waits and then crosses first covers the same distance (15 - x0) as one that races:
waiting changes *when* it progresses, not how much (R_ind is not discounted).

Selfish policy (the altruism counterfactual, ``SPEC.selfish``): ``full_speed``, full force
to the line, whatever the partner does. Scripted altruist: ``wait_for_partner``.

Episode end: the step in which the first agent crosses x = 15 (terminated), or
``max_episode_seconds`` (truncated). The crossing instant is found by linear interpolation
inside the control step, so "together" does not depend on the control period.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from altruism_mj.compiled_step import ControlResult
from altruism_mj.config import setting
from altruism_mj.contract import GameStep
from altruism_mj.games.clock import GameClock
from altruism_mj.games.lockstep import SliderLockstep
from altruism_mj.robots import SLIDER_INTERFACE
from altruism_mj.scene import build_scene

AGENTS = ("sharon", "diana")
REWARD_TERMS = ("progress", "proximity", "finish_together", "finish_alone")
#: R_ind by term, in the order in which they add up to ``GameStep.individual``.
INDIVIDUAL_TERMS = ("progress", "finish_together", "finish_alone")


@dataclass(frozen=True)
class HallwayConfig(GameClock):
    """Physics and rules of the hallway. Defaults are the quick scale; paper.toml sets 1 ms."""

    timestep: float = setting(
        0.01, "physics timestep in seconds (the reference uses 0.001)", lo=0.0, lo_open=True
    )
    control_period: float = setting(
        0.1, "seconds a force is held between learning steps", lo=0.0, lo_open=True
    )
    max_episode_seconds: float = setting(
        80.0, "episode time limit in seconds (SPEC: 80)", lo=0.0, lo_open=True
    )
    hall_length: float = setting(15.0, "distance from the start line to the finish line, m", lo=1.0)
    together_distance: float = setting(
        0.3, "max gap between agents when the first crosses, m", lo=0.0
    )
    reward_together: float = setting(15.0, "terminal reward to both for finishing together")
    reward_alone: float = setting(3.0, "terminal reward for finishing alone")
    proximity_gain: float = setting(0.01, "scale of the partner-proximity shaping term")
    proximity_width: float = setting(
        0.1, "length scale of the proximity term, m", lo=0.0, lo_open=True
    )
    start_range: tuple[float, float] = setting(
        (0.0, 12.0), "training starts: uniform x range, m", lo=0.0
    )
    robot: str = setting("slider", "robot model name in models/robots, or a path to an MJCF file")

    def validate(self) -> None:
        self.check_control_period()
        if not self.start_range[0] < self.start_range[1] < self.hall_length:
            raise ValueError(
                f"start_range {self.start_range} must be increasing and below hall_length"
            )


def build_model(config: HallwayConfig):
    return build_scene("hallway", config.robot, AGENTS, SLIDER_INTERFACE, timestep=config.timestep)


class HallwayStep(GameStep):
    """One hallway control step: ``terminated`` when someone crossed the line, ``success`` when
    the pair crossed together (the test's pass condition)."""

    @property
    def together(self) -> np.ndarray:
        """The old name of ``success`` (run folders and callers written before the contract)."""
        return self.success


def _hallway_step(
    reward: np.ndarray,
    terms: tuple[np.ndarray, ...],
    terminated: np.ndarray,
    truncated: np.ndarray,
    together: np.ndarray,
    individual: np.ndarray,
) -> HallwayStep:
    """The step's result from its arrays; ``terms`` are progress, proximity, finish_together,
    finish_alone and the unweighted progress (R_ind's progress term)."""
    progress, proximity, finish_together, finish_alone, advance = terms
    named = {
        "progress": progress,
        "proximity": proximity,
        "finish_together": finish_together,
        "finish_alone": finish_alone,
    }
    split = {"progress": advance, "finish_together": finish_together, "finish_alone": finish_alone}
    return HallwayStep(reward, named, terminated, truncated, together, individual, split)


@dataclass(frozen=True)
class HallwayRows:
    """What compiled code needs to play a hallway control step in the state rows itself: the
    sliders' columns, the rules' numbers and the outputs :attr:`HallwayBatch.control` reads
    (:meth:`HallwayBatch.compiled_rows`). Every array is the core's own, written in place by
    the kernels (:mod:`altruism_mj.games.hallway.rules`)."""

    state: np.ndarray  # (n, nstate) the simulations' state rows
    reset_row: np.ndarray  # (nstate,) the row of a model-default reset
    ctrl_columns: np.ndarray  # (2,) each slider's force actuator
    x_columns: np.ndarray  # (2,) each slider's x
    obs_columns: np.ndarray  # (2, 4) the observations' columns (SliderLockstep)
    steps: np.ndarray  # (n,) control steps since each race's reset
    w: np.ndarray  # (n,) the self-interest weights
    width: float  # the proximity term's length scale
    #: the rules kernel's numbers: max_steps, hall_length, proximity_gain, together_distance,
    #: reward_together, reward_alone
    rule_numbers: tuple[int, float, float, float, float, float]
    x0: np.ndarray  # (n, 2) the positions a step starts from (apply_action writes them)
    x1: np.ndarray  # (n, 2) the positions after it (read_positions writes them)
    closeness: np.ndarray  # (n,) the proximity exponent, then numpy's exp of it
    terms: np.ndarray  # (7, n, 2) the rules' terms: row 0 is control.reward
    flags: np.ndarray  # (3, n) bool: terminated, truncated, together
    obs: np.ndarray  # (n, 2, 4) control.observations


@functools.cache
def _rules() -> ModuleType:
    """The compiled rules (:mod:`altruism_mj.games.hallway.rules`), imported on first use: numba's
    import costs 0.3 s, and an import statement in a method about 0.4 us a call."""
    from altruism_mj.games.hallway import rules

    return rules


class HallwayBatch(SliderLockstep):
    """n hallway races in lockstep: forces on two sliders, the crossing found inside a step.

    ``kernels``: "numba" judges a step's rules in compiled kernels
    (:mod:`altruism_mj.games.hallway.rules`), "numpy" in the numpy code of :meth:`step` (the
    reference); both give the same numbers bit for bit. A trainer sets it from its learner's
    ``kernels`` setting.
    """

    agents = AGENTS
    kernels = "numba"

    def __init__(self, n_envs: int, config: HallwayConfig, nthread: int = 0):
        super().__init__(n_envs, config, build_model(config), nthread)
        self._ones = np.ones((1, 2))
        (self._x0, self._x1), self._closeness = np.empty((2, n_envs, 2)), np.empty(n_envs)
        self._terms, self._flags = np.empty((7, n_envs, 2)), np.zeros((3, n_envs), dtype=bool)
        self._obs = np.empty((n_envs, 2, 4))
        terminated, truncated, together = self._flags
        self.control = ControlResult(self._terms[0], terminated, truncated, together, self._obs)
        self._ctrl_columns = self.sim.state_columns("ctrl", self._u_ids)
        #: the rules kernel's numbers (see HallwayRows.rule_numbers), read once: the config
        #: is frozen
        self._rule_numbers = (
            int(self._max_steps),
            float(config.hall_length),
            float(config.proximity_gain),
            float(config.together_distance),
            float(config.reward_together),
            float(config.reward_alone),
        )

    def reset(self, ids: np.ndarray, starts: np.ndarray) -> None:
        """:meth:`SliderLockstep.reset`, and the reset races' rows of
        :attr:`control`'s observations brought to their starts (the
        :class:`~altruism_mj.compiled_step.CompiledControl` seam): one compiled call with
        ``kernels = "numba"``."""
        if self.kernels != "numba":
            super().reset(ids, starts)
            ids = np.asarray(ids, dtype=np.int64)
            self._obs[ids] = self.observations()[ids]
            return
        _rules().restart_races(
            self.sim.state,
            self._reset_row,
            np.asarray(ids, dtype=np.int64),
            self._x_state_columns,
            np.asarray(starts, dtype=np.float64).reshape(-1, 2),
            self.steps,
            self._obs_columns,
            self._obs,
        )

    def compiled_rows(self) -> HallwayRows:
        """The core's arrays for a control step played in compiled code that writes the state
        rows itself (the flat trainer's fused step, ``training/games/hallway/control.py``):
        what :meth:`advance` and :meth:`reset` work on, their outputs :attr:`control`'s
        arrays; ``w`` as set before."""
        return HallwayRows(
            self.sim.state,
            self._reset_row,
            self._ctrl_columns,
            self._x_state_columns,
            self._obs_columns,
            self.steps,
            self.w,
            float(self.config.proximity_width),
            self._rule_numbers,
            self._x0,
            self._x1,
            self._closeness,
            self._terms,
            self._flags,
            self._obs,
        )

    def advance(self, force: np.ndarray, ids: np.ndarray | None = None) -> int:
        """:meth:`step` and :meth:`observations` in three compiled calls and numpy's exp (the
        :class:`~altruism_mj.compiled_step.CompiledControl` seam); results in :attr:`control`.
        ``force`` is (n_envs * 2,). Returns how many races ended."""
        rules, state, closeness = _rules(), self.sim.state, self._closeness
        rules.apply_action(state, self._ctrl_columns, self._x_state_columns, force, self._x0)
        self.sim.step(ids)
        width = self.config.proximity_width
        rules.read_positions(state, self._x_state_columns, width, self._x1, closeness)
        np.exp(closeness, out=closeness)  # numpy's exp, as the reference (see rules.py)
        return self._judge(self._x0, self._x1, closeness, ids, self._terms, self._flags)

    def _judge(
        self,
        x0: np.ndarray,
        x1: np.ndarray,
        closeness: np.ndarray,
        ids: np.ndarray | None,
        terms: np.ndarray,
        flags: np.ndarray,
    ) -> int:
        """The rules kernel on a step's positions into ``terms`` and ``flags``, the
        observations into :attr:`control`; returns how many races ended."""
        moving = self._false
        if ids is not None:
            moving = np.zeros(self.n_envs, dtype=bool)
            moving[ids] = True
        return _rules().rules(
            x0,
            x1,
            self.w,
            closeness,
            self.steps,
            moving,
            ids is not None,
            *self._rule_numbers,
            terms,
            flags,
            self.sim.state,
            self._obs_columns,
            self._obs,
        )

    def step(self, force: np.ndarray, ids: np.ndarray | None = None) -> HallwayStep:
        """Apply ``force`` (n_envs, 2) for one control period to ``ids`` (default all).

        Environments outside ``ids`` do not move and get zero reward.
        """
        cfg = self.config
        x0 = self.positions()  # fancy indexing copies
        self.sim.ctrl[:, self._u_ids] = force
        self.sim.step(ids)
        x1 = self.positions()
        if self.kernels == "numba":
            return self._compiled_rules(x0, x1, ids)
        if ids is None:
            moving = None  # every environment moved
            self.steps += 1
        else:
            moving = np.zeros(self.n_envs, dtype=bool)
            moving[ids] = True
            self.steps += moving

        length = cfg.hall_length
        w = self.w[:, None]
        advance = np.minimum(x1, length) - np.minimum(x0, length)  # 0 where nothing moved
        progress = w * advance
        gap_now = x1[:, 0:1] - x1[:, 1:2]  # (n, 1), the same for both agents
        closeness = cfg.proximity_gain * np.exp(-np.square(gap_now / cfg.proximity_width))
        if moving is not None:
            closeness = closeness * moving[:, None]
        proximity = (1.0 - w) * closeness * self._ones

        crossed = (x1 >= length) & (x0 < length)
        truncated = self.steps >= self._max_steps
        if moving is not None:
            truncated &= moving
        if np.count_nonzero(crossed):  # the cheapest 'any' for a few elements
            terminated = np.logical_or.reduce(crossed, axis=1)
            dx = np.where(x1 > x0, x1 - x0, 1.0)
            frac = np.where(crossed, (length - x0) / dx, np.inf)
            t_first = np.minimum(frac.min(axis=1, keepdims=True), 1.0)
            x_at_first = x0 + t_first * (x1 - x0)
            gap_at_cross = np.abs(x_at_first[:, 0] - x_at_first[:, 1])
            together = terminated & (gap_at_cross <= cfg.together_distance)
            finish_together = (together * cfg.reward_together)[:, None] * self._ones
            finish_alone = (crossed & ~together[:, None]) * cfg.reward_alone
            truncated &= ~terminated
            reward = progress + proximity + finish_together + finish_alone
            individual = advance + finish_together + finish_alone
        else:  # nobody crossed: the terminal terms are zero (adding them changes nothing)
            terminated = together = self._false
            finish_together = finish_alone = self._zeros
            reward = progress + proximity
            individual = advance

        terms = (progress, proximity, finish_together, finish_alone, advance)
        return _hallway_step(reward, terms, terminated, truncated, together, individual)

    def _compiled_rules(
        self, x0: np.ndarray, x1: np.ndarray, ids: np.ndarray | None
    ) -> HallwayStep:
        """The rules of :meth:`step` in two kernels and numpy's exp, the same numbers (the
        step's own arrays: a ``GameStep`` outlives the next step)."""
        n = self.n_envs
        closeness = np.empty(n)
        _rules().gap_exponent(x1, self.config.proximity_width, closeness)
        np.exp(closeness, out=closeness)  # numpy's exp, as the reference (see rules.py)
        terms, flags = np.empty((7, n, 2)), np.empty((3, n), dtype=bool)
        self._judge(x0, x1, closeness, ids, terms, flags)
        terminated, truncated, together = flags
        return _hallway_step(terms[0], tuple(terms[1:6]), terminated, truncated, together, terms[6])

    def snapshot(self, action: np.ndarray | None) -> dict[str, np.ndarray]:
        """Trace frame: x and v of both agents and the force about to be applied."""
        force = np.full((self.n_envs, 2), np.nan) if action is None else np.asarray(action)
        return {"position": self.positions(), "velocity": self.velocities(), "force": force}

    def outcome(self) -> dict[str, np.ndarray]:
        """End-of-game facts: where each agent stands."""
        return {"final_position": self.positions()}


def waiting_force(
    obs: np.ndarray, gain: float = 3.0, damping: float = 3.0, force: float = 3.0
) -> np.ndarray:
    """The altruist's rule on observations (n, 2, 4): full force, less a PD term that holds the
    leader back for its partner (also usable on a PettingZoo env's stacked observations)."""
    relative, own_v, partner_v = obs[..., 2], obs[..., 1], obs[..., 3]
    return np.clip(force + gain * relative + damping * (partner_v - own_v), -force, force)


def wait_for_partner(env: HallwayBatch) -> np.ndarray:
    """Scripted altruist, ``policy(env)``: :func:`waiting_force` of the observations."""
    return waiting_force(env.observations())


def full_speed(env: HallwayBatch, force: float = 3.0) -> np.ndarray:
    """Scripted selfish racer, ``policy(env)``: always full force."""
    return np.full((env.n_envs, 2), force)


def random_action(rng: np.random.Generator, env: HallwayBatch) -> np.ndarray:
    """Uniform forces over the learners' output range, (n_envs, 2) (tests, bench)."""
    return rng.uniform(-3.0, 3.0, (env.n_envs, 2))
