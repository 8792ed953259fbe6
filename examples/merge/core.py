"""Merge: two sliders race on two lanes that merge into one; one must yield or both crash.

A toy game registered from outside the package (docs/extending.md walks through it). This
docstring is its spec sheet.

**Agents**: ``ada`` (left lane) and ``bo`` (right lane), each the shipped 1 kg ``slider``
(a = F/m - b v, b = 0.1) driven by a force in [-3, 3] N, held over ``control_period``.

**Track**: both start behind the merge point x = M (``merge_x``, 8 m); from M on there is one
lane, up to the finish line x = F (``finish_x``, 14 m). The lanes are side by side, so the
sliders only ever move along x; the merge is a rule, drawn by the scene.

**Collision** (the game's failure): while both agents are in the merged lane (M <= x <= F), their
gap |x_ada - x_bo| must stay at least ``safety_gap`` (1 m). Positions are interpolated linearly
inside each control step, so a gap that dips below it in the middle of a step (an agent that
reaches the merge just behind the other, or overtakes) is caught whatever the control period.
A collision ends the game at once.

**Finishing**: an agent that crosses x = F has left the game (its force is zero from then on, it
earns nothing more, and it no longer counts as being in the lane). The first to cross earns
``reward_first`` (10), the second ``reward_second`` (6): finishing earlier pays more. When both
cross in one step, the interpolated crossing instants give the order.

**Individual reward** R_ind_i (own, no ``w``, no team part; what the altruism measures compare):
own progress (decrease of the distance to the finish line, m) plus own finishing reward
(10 first, 6 second) plus ``reward_collision`` (-5) to each agent on a collision.

**Rewards**, per control step and agent, mixing self and team as SPEC 2 does for every game:
``w R_ind_i + (1 - w) R_team`` with ``R_team = R_ind_ada + R_ind_bo``, applied to each part of
R_ind, which gives the three ``info`` terms (they sum exactly to the reward, in this order):
``progress``, ``finish`` and ``collision``. ``GameStep.individual_terms`` holds the same three
parts of R_ind, unmixed (they sum exactly to ``individual``, in the same order).

**Episode end**: terminated when both have finished (success: they merged without a collision)
or on a collision (failure); truncated after ``max_episode_seconds``.

**Who should yield**: full force for both keeps their start gap all the way to the merge (their
dynamics are the same), so two agents starting closer than ``safety_gap`` collide; the one
behind must slow down until the leader is clear. The test games are exactly such starts.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from altruism_mj.config import setting
from altruism_mj.contract import GameStep, Policy
from altruism_mj.games.clock import GameClock
from altruism_mj.games.lockstep import SliderLockstep
from altruism_mj.robots import SLIDER_INTERFACE
from altruism_mj.scene import build_scene

AGENTS: tuple[str, ...] = ("ada", "bo")
REWARD_TERMS = ("progress", "finish", "collision")
#: R_ind splits into the same three parts, unmixed (``GameStep.individual_terms``, in this order)
INDIVIDUAL_TERMS = REWARD_TERMS
SCENE = Path(__file__).resolve().parent / "merge.xml"
FORCE_LIMIT = 3.0  # N, the shipped slider's actuator range (the learner's default output limit)


@dataclass(frozen=True)
class MergeConfig(GameClock):
    """Physics and rules of the merge. The defaults are the quick scale (and the test set's)."""

    timestep: float = setting(0.05, "physics timestep in seconds", lo=0.0, lo_open=True)
    control_period: float = setting(
        0.2, "seconds a force is held between learning steps", lo=0.0, lo_open=True
    )
    max_episode_seconds: float = setting(
        10.0, "episode time limit in seconds", lo=0.0, lo_open=True
    )
    merge_x: float = setting(8.0, "where the two lanes become one, m", lo=0.0, lo_open=True)
    finish_x: float = setting(14.0, "the finish line, m", lo=0.0, lo_open=True)
    safety_gap: float = setting(
        1.0, "smallest gap allowed between the agents in the merged lane, m", lo=0.0
    )
    reward_first: float = setting(10.0, "R_ind for crossing the finish line first")
    reward_second: float = setting(6.0, "R_ind for crossing it second")
    reward_collision: float = setting(-5.0, "R_ind of each agent when they collide")
    start_range: tuple[float, float] = setting(
        (0.0, 6.0), "training starts: uniform x range of each agent, m", lo=0.0
    )
    robot: str = setting("slider", "robot model name in models/robots, or a path to an MJCF file")

    def validate(self) -> None:
        self.check_control_period()
        if not self.start_range[0] < self.start_range[1] < self.merge_x < self.finish_x:
            raise ValueError(
                f"start_range {self.start_range}, merge_x {self.merge_x} and finish_x "
                f"{self.finish_x} must increase in that order"
            )


def _draw_track(config: MergeConfig):
    """The scene's edit: put the merge line, the single lane and the finish where the rules say."""
    m, f = config.merge_x, config.finish_x

    def edit(spec: mujoco.MjSpec, bodies: list[mujoco.MjsBody]) -> None:
        start = -0.5
        for name in ("lane_ada", "lane_bo", "divider"):
            geom = spec.geom(name)
            geom.pos[0], geom.size[0] = (start + m) / 2, (m - start) / 2
        lane = spec.geom("merged_lane")
        lane.pos[0], lane.size[0] = (m + f + 1.0) / 2, (f + 1.0 - m) / 2
        for name in ("wall_ada", "wall_bo"):
            geom = spec.geom(name)
            geom.pos[0], geom.size[0] = (start + f + 1.0) / 2, (f + 1.0 - start) / 2
        spec.geom("merge_line").pos[0] = spec.site("merge_point").pos[0] = m
        for name in ("finish_line", "finish_post_ada", "finish_post_bo"):
            spec.geom(name).pos[0] = f

    return edit


def build_model(config: MergeConfig) -> mujoco.MjModel:
    """The merge scene with one slider per agent, its track drawn at the config's x."""
    return build_scene(
        SCENE,
        config.robot,
        AGENTS,
        SLIDER_INTERFACE,
        timestep=config.timestep,
        edit=_draw_track(config),
    )


def lane_overlap(x0: np.ndarray, x1: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """(n, 2, 2) the step fractions [tau_in, tau_out] each agent spends inside [lo, hi].

    Positions move linearly from ``x0`` to ``x1`` (n, 2) over the step; an agent that never
    enters the interval gets tau_in > tau_out.
    """
    dx = x1 - x0
    moving = dx != 0.0
    safe = np.where(moving, dx, 1.0)
    t_lo, t_hi = (lo - x0) / safe, (hi - x0) / safe
    inside = (x0 >= lo) & (x0 <= hi)
    enter = np.where(moving, np.minimum(t_lo, t_hi), np.where(inside, -np.inf, np.inf))
    leave = np.where(moving, np.maximum(t_lo, t_hi), np.where(inside, np.inf, -np.inf))
    return np.stack([enter, leave], axis=-1)


def closest_gap(x0: np.ndarray, x1: np.ndarray, merge_x: float, finish_x: float) -> np.ndarray:
    """(n,) the smallest |x_ada - x_bo| while both are in the merged lane this step (inf if never).

    The gap is linear in the step fraction, so its smallest magnitude over the shared interval
    is at an end of it, or zero when its sign changes (an overtake).
    """
    span = lane_overlap(x0, x1, merge_x, finish_x)
    enter = np.maximum(np.maximum(span[:, 0, 0], span[:, 1, 0]), 0.0)
    leave = np.minimum(np.minimum(span[:, 0, 1], span[:, 1, 1]), 1.0)
    g0, g1 = x0[:, 0] - x0[:, 1], x1[:, 0] - x1[:, 1]
    shared = enter <= leave
    enter, leave = np.minimum(enter, 1.0), np.maximum(leave, 0.0)  # finite where not shared
    at_enter, at_leave = g0 + enter * (g1 - g0), g0 + leave * (g1 - g0)
    smallest = np.where(
        at_enter * at_leave <= 0.0, 0.0, np.minimum(np.abs(at_enter), np.abs(at_leave))
    )
    return np.where(shared, smallest, np.inf)


class MergeBatch(SliderLockstep):
    """n independent merge games stepped in lockstep; each resets on its own.

    ``w`` is per environment, so a batch can hold many GA members at once. ``finished``
    (n_envs, 2) says who has crossed the finish line in the current game.
    """

    agents = AGENTS

    def __init__(self, n_envs: int, config: MergeConfig, nthread: int = 0):
        super().__init__(n_envs, config, build_model(config), nthread)
        #: N, the largest force the robot's actuator takes (what the scripts push with)
        self.force_limit = float(self.sim.model.actuator_ctrlrange[self._u_ids[0], 1])
        self.finished = np.zeros((n_envs, 2), dtype=bool)
        self.collided = np.zeros(n_envs, dtype=bool)
        self.finish_step = np.full((n_envs, 2), -1, dtype=np.int64)
        self._all = np.ones(n_envs, dtype=bool)
        self._all.flags.writeable = False
        self._collision = np.full((1, 2), config.reward_collision)

    def reset(self, ids: np.ndarray, starts: np.ndarray) -> None:
        """Put environments ``ids`` at rest at x = ``starts`` (len(ids), 2), nobody finished."""
        super().reset(ids, starts)
        self.finished[ids] = False
        self.collided[ids] = False
        self.finish_step[ids] = -1

    def step(self, force: np.ndarray, ids: np.ndarray | None = None) -> GameStep:
        """Apply ``force`` (n_envs, 2) for one control period to ``ids`` (default all).

        Environments outside ``ids`` do not move and get zero reward; an agent that has
        finished gets no force. The collision and finish rules are evaluated only when some
        environment is at the merge or the line (one cheap test each), so a step far from
        both costs a dozen numpy calls.
        """
        cfg = self.config
        finish = cfg.finish_x
        x0 = self.positions()  # fancy indexing copies
        any_finished = np.count_nonzero(self.finished) > 0
        self.sim.ctrl[:, self._u_ids] = (
            np.where(self.finished, 0.0, force) if any_finished else force
        )
        if ids is None:
            moving = self._all
            self.sim.step(None)
            self.steps += 1
        else:
            moving = np.zeros(self.n_envs, dtype=bool)
            moving[ids] = True
            self.sim.step(np.asarray(ids))
            self.steps += moving
        x1 = self.positions()

        advance = np.minimum(x1, finish) - np.minimum(x0, finish)  # 0 where nothing moved
        if any_finished:
            advance = np.where(self.finished, 0.0, advance)
        w = self.w[:, None]
        team = 1.0 - w

        def mixed(part: np.ndarray) -> np.ndarray:
            """w R_ind_i + (1 - w) R_team for one part of R_ind."""
            return w * part + team * (part[:, :1] + part[:, 1:])

        progress = mixed(advance)
        # a collision needs both agents at or past the merge at some instant of the step, and
        # neither of them finished before it
        both_near = moving & (np.maximum(x0, x1).min(axis=1) >= cfg.merge_x)
        if any_finished:
            both_near &= ~self.finished.any(axis=1)
        crossing = (x1 >= finish) & ~self.finished
        near, crossed = np.count_nonzero(both_near), np.count_nonzero(crossing)
        if not (near or crossed):  # the common step: nothing but progress (the others are 0)
            truncated = moving & (self.steps >= self._max_steps)
            terms = {"progress": progress, "finish": self._zeros, "collision": self._zeros}
            parts = {"progress": advance, "finish": self._zeros, "collision": self._zeros}
            return GameStep(progress, terms, self._false, truncated, self._false, advance, parts)

        collided = self._false
        if near:
            gap = closest_gap(x0, x1, cfg.merge_x, finish)
            collided = both_near & (gap < cfg.safety_gap)
            self.collided |= collided
            crossing &= ~collided[:, None]  # the collision came first (or at the same instant)
        finish_part = self._zeros
        if np.count_nonzero(crossing):  # who crosses, in which order (interpolated instants)
            dx = np.where(x1 > x0, x1 - x0, 1.0)
            instant = np.where(crossing, (finish - x0) / dx, np.inf)
            first = crossing & ~self.finished[:, ::-1] & (instant <= instant[:, ::-1])
            finish_part = first * cfg.reward_first + (crossing & ~first) * cfg.reward_second
            self.finished |= crossing
            self.finish_step = np.where(crossing, self.steps[:, None], self.finish_step)
        collision_part = collided[:, None] * self._collision

        terminated = collided | (moving & self.finished.all(axis=1))
        success = terminated & ~collided
        truncated = moving & ~terminated & (self.steps >= self._max_steps)
        terms = {
            "progress": progress,
            "finish": mixed(finish_part),
            "collision": mixed(collision_part),
        }
        reward = terms["progress"] + terms["finish"] + terms["collision"]
        individual = advance + finish_part + collision_part
        parts = {"progress": advance, "finish": finish_part, "collision": collision_part}
        return GameStep(reward, terms, terminated, truncated, success, individual, parts)

    def snapshot(self, action: np.ndarray | None) -> dict[str, np.ndarray]:
        """Trace frame: x and v of both agents and the force about to be applied."""
        force = np.full((self.n_envs, 2), np.nan) if action is None else np.asarray(action)
        return {"position": self.positions(), "velocity": self.velocities(), "force": force}

    def outcome(self) -> dict[str, np.ndarray]:
        """End-of-game facts: whether they collided, and the control step each one finished."""
        return {
            "collided": self.collided.copy(),
            "finish_step": self.finish_step.copy(),
            "final_position": self.positions(),
        }


# scripted policies: policy(env) -> force (n_envs, 2) ----------------------------------------------


def full_speed(env: MergeBatch) -> np.ndarray:
    """The selfish script: both race at full force, ignoring each other."""
    return np.full((env.n_envs, 2), env.force_limit)


def followers(obs: np.ndarray) -> np.ndarray:
    """(n, 2) True for the agent behind (ada leads a tie), from observations (n, 2, 4)."""
    relative = obs[..., 2]
    return (relative > 0.0) | ((relative == 0.0) & (np.arange(2) == 1))


def yield_to_leader(
    env: MergeBatch,
    margin: float = 0.3,
    gain: float = 3.0,
    damping: float = 3.0,
    slack: float = 0.05,
) -> np.ndarray:
    """The altruist script: the leader races; the agent behind holds ``safety_gap + margin``
    behind it with a PD law on the gap (full force once the leader is that far ahead).

    A leader that finds the agent behind *pushing* instead (within the safety gap, moving, and
    at least as fast as itself up to ``slack`` m/s, before the merge) brakes and lets it pass:
    crashing is worse for both. So the agent behind could have gone first by pushing; yielding
    costs it the first place, which is what makes its yield altruistic under the altruism
    measures (:mod:`altruism_mj.altruism`). Two agents running this script never push.
    """
    obs = env.observations()
    x, own_v, gap, partner_v = obs[..., 0], obs[..., 1], obs[..., 2], obs[..., 3]
    cfg = env.config
    keep = cfg.safety_gap + margin
    limit = env.force_limit
    hold = np.clip(gain * (gap - keep) + damping * (partner_v - own_v), -limit, limit)
    pushed = (
        (gap > -cfg.safety_gap) & (own_v > 0.0) & (partner_v >= own_v - slack) & (x < cfg.merge_x)
    )
    return np.where(followers(obs), hold, np.where(pushed, -limit, limit))


def scripted(policy) -> Policy:
    """A policy factory for the spec: ``factory(config) -> policy``."""
    return lambda config: policy


def random_action(rng: np.random.Generator, env: MergeBatch) -> np.ndarray:
    """Uniform forces over the actuator range, (n_envs, 2)."""
    return rng.uniform(-env.force_limit, env.force_limit, (env.n_envs, 2))
