"""The naive baseline for Leaving a Room: the hierarchical FACL training a user would write first.

It is what ``altruism-mj bench`` compares our batched trainer against (issue 9). An honest first
version, not a strawman:

- the same scene, robots and physics (the package's ``build_model``: point-mass robots, real
  robot-robot and robot-wall contacts; one ``MjData``, reset in place, never re-created), the
  same control period (a command held for ``substeps`` physics steps);
- the same rules, written the way the spec states them: after **every physics step**
  (``mj_step``) two robots in the room whose centres are closer than ``crash_distance`` crash,
  and a robot past the door's exit line exits (its exit instant interpolated inside that
  step); both leave the game and are parked outside, with their velocity and commands off.
  Decision costs, exit ranks, crash and team rewards ``w R_ind + (1 - w) R_team`` and the 80 s
  limit are the package's;
- the same frozen "go" low-level policy (the package's cached LLP: training it is a one-off that
  the bench does not time), evaluated **densely** over all 6^2 = 36 rules for every going robot
  at every control step; "stop" is a zero velocity command;
- the same high-level learning (SPEC 1 and 2.3): one HLP shared by the five robots; every
  ``decision_period`` each robot still in the room reads its 5 signed distances, closes its
  open decision with a TD step (all robots deciding at one instant update from the same
  weights, summed, as the package does) and decides again; **dense** over all 6^5 = 7776 rules;
- one game at a time (the package plays ``games_per_run`` games side by side into the run's
  HLP; here they are played one after the other), plain Python for the per-step game logic
  (five robots: ten pairs to check, which plain Python does faster than numpy).

What it does not do is what the package does: sparse firing of the 2^n active rules, many games
per MuJoCo call, and stepping a control period in one call when no two robots can touch
within it.

Run it alone with ``python -m training.bench.naive.room --seconds 10``.
"""

from __future__ import annotations

import cmath
import math
import time

import mujoco
import numpy as np

from altruism_mj.games.room import AGENTS, CRASH_PARK, DOOR, EXIT_PARK, EXIT_Y, build_model
from training.bench.naive.common import DenseActorCritic, DenseFuzzy, PlanarScene, run_main
from training.games.room.learning import RoomExperiment, low_level_policies


class SharedHLP(DenseActorCritic):
    """The five robots' one high-level fuzzy actor-critic over all rules, and their decisions."""

    def __init__(self, n_rules, gamma, sigma, alpha, beta, limit, rng, n_robots=5):
        super().__init__(n_rules, gamma, sigma, alpha, beta, limit, rng)
        self.open = [None] * n_robots  # (phi, exploration) of each robot's decision in force
        self.collected = [0.0] * n_robots

    def _learn(self, closing):
        """TD steps for [(robot, V(s'))], all from the current weights, then applied in turn."""
        updates = []
        for i, v_next in closing:
            phi, exploration = self.open[i]
            delta = self.collected[i] + self.gamma * v_next - phi @ self.z
            updates.append((phi, delta, exploration))
        for phi, delta, exploration in updates:
            self.z += self.alpha * delta * phi
            self.w += self.beta * delta * exploration * phi

    def decide(self, phis):
        """New decisions for {robot: phi}; returns {robot: output taken}."""
        closing = [(i, phi @ self.z) for i, phi in phis.items() if self.open[i] is not None]
        if closing:
            self._learn(closing)
        taken = {}
        for i, phi in phis.items():
            u, taken[i] = self.act(phi)
            self.open[i], self.collected[i] = (phi, taken[i] - u), 0.0
        return taken

    def finish(self):
        """The episode ended: close every open decision towards V = 0."""
        closing = [(i, 0.0) for i in range(len(self.open)) if self.open[i] is not None]
        if closing:
            self._learn(closing)
        self.open = [None] * len(self.open)
        self.collected = [0.0] * len(self.open)


class Room(PlanarScene):
    """One room with five robots on one MjData."""

    def __init__(self, config):
        super().__init__(build_model(config), AGENTS, "room", config.substeps)
        self.cfg = config
        self.steps = 0
        self.in_room = [True] * 5
        self.exit_rank = [-1] * 5
        self.crash_step = [-1] * 5

    def reset(self, starts):
        d = self.data
        mujoco.mj_resetData(self.model, d)
        for i in range(5):
            d.qpos[self.qx[i]] = starts[i][0] - self.origin[i][0]
            d.qpos[self.qy[i]] = starts[i][1] - self.origin[i][1]
            d.qpos[self.qyaw[i]] = math.pi / 2  # facing the door's wall
            d.ctrl[self.u[i][2]] = math.pi / 2
        mujoco.mj_forward(self.model, d)
        self.steps = 0
        self.in_room = [True] * 5
        self.exit_rank = [-1] * 5
        self.crash_step = [-1] * 5

    def xy(self):
        q = self.data.qpos
        return [
            (q[self.qx[i]] + self.origin[i][0], q[self.qy[i]] + self.origin[i][1]) for i in range(5)
        ]

    def observe(self, i, xy):
        """Robot i's 5 signed distances: the 4 others nearest first, then the door."""
        absent = -self.cfg.absent_distance
        near, gone = [], []
        for j in range(5):
            if j == i:
                continue
            if not self.in_room[j]:
                gone.append(absent)
                continue
            dx, dy = xy[j][0] - xy[i][0], xy[j][1] - xy[i][1]
            dist = math.hypot(dx, dy)
            near.append((dist, dist if dy > 0.0 else -dist))
        near.sort(key=lambda pair: pair[0])  # stable: equal distances keep robot order
        door = math.hypot(xy[i][0] - DOOR[0], xy[i][1] - DOOR[1])
        return np.array([s for _, s in near] + gone + [door])

    def park(self, i, spot):
        d = self.data
        d.qpos[self.qx[i]] = spot[0] - self.origin[i][0]
        d.qpos[self.qy[i]] = spot[1] - self.origin[i][1]
        d.qvel[self.vx[i]] = d.qvel[self.vy[i]] = 0.0
        d.ctrl[self.u[i][0]] = d.ctrl[self.u[i][1]] = 0.0

    def step(self, headings, go, w):
        """One control step: headings and go flags of the five robots; returns the rewards,
        terminated and truncated."""
        cfg, d = self.cfg, self.data
        deciding = self.steps % cfg.decision_steps == 0
        rewards = [cfg.decision_cost if deciding and self.in_room[i] else 0.0 for i in range(5)]
        for i in range(5):
            vx, vy, turn = self.u[i]
            if self.in_room[i] and go[i]:
                h = headings[i]
                d.ctrl[vx] = cfg.speed * math.cos(h)
                d.ctrl[vy] = cfg.speed * math.sin(h)
                yaw = d.qpos[self.qyaw[i]]
                d.ctrl[turn] = yaw + cmath.phase(cmath.exp(1j * (h - yaw)))  # turn the short way
            else:
                d.ctrl[vx] = d.ctrl[vy] = 0.0
        exits = []  # (exit time, robot) in this control step
        limit2 = cfg.crash_distance**2
        xy0 = self.xy()
        for k in range(self.substeps):
            mujoco.mj_step(self.model, d)
            xy = self.xy()
            inside = [i for i in range(5) if self.in_room[i]]
            crashed = set()
            for a, i in enumerate(inside):
                for j in inside[a + 1 :]:
                    dx, dy = xy[i][0] - xy[j][0], xy[i][1] - xy[j][1]
                    if dx * dx + dy * dy < limit2:
                        crashed.update((i, j))
            for i in sorted(crashed):
                self.crash_step[i] = self.steps * self.substeps + k + 1
                self.in_room[i] = False
                self.park(i, CRASH_PARK[i])
            for i in inside:
                if self.in_room[i] and xy[i][1] >= EXIT_Y:
                    y0, y1 = xy0[i][1], xy[i][1]
                    frac = min(max((EXIT_Y - y0) / max(y1 - y0, 1e-12), 0.0), 1.0)
                    exits.append(((self.steps * self.substeps + k + frac) * cfg.timestep, i))
                    self.in_room[i] = False
                    self.park(i, EXIT_PARK[i])
            xy0 = xy
        ranked = sum(r >= 0 for r in self.exit_rank)
        for rank, (_, i) in enumerate(sorted(exits), start=ranked):  # ties: lower index first
            self.exit_rank[i] = rank
        self.steps += 1
        terminated = not any(self.in_room)
        truncated = not terminated and self.steps >= cfg.max_steps
        if terminated or truncated:
            exit_part = [cfg.exit_rewards[r] if r >= 0 else 0.0 for r in self.exit_rank]
            crash_part = [cfg.crash_reward if c >= 0 else 0.0 for c in self.crash_step]
            team = sum(e + c for e, c in zip(exit_part, crash_part, strict=True))
            for i in range(5):
                rewards[i] = (rewards[i] + w * exit_part[i] + w * crash_part[i]) + (1 - w) * team
        return rewards, terminated, truncated


def sample_starts(cfg, rng):
    """Five starts in the room, far enough from the door, the walls and each other."""
    lo, hi = cfg.start_margin, 10.0 - cfg.start_margin
    starts = []
    while len(starts) < 5:
        x, y = rng.uniform(lo, hi, size=2)
        if math.hypot(x - DOOR[0], y - DOOR[1]) < cfg.start_door_distance:
            continue
        if any(math.hypot(x - a, y - b) < cfg.start_gap for a, b in starts):
            continue
        starts.append((x, y))
    return starts


def train_naive(exp: RoomExperiment, seconds: float, seed: int = 0) -> dict:
    """Train one run's HLP for about ``seconds`` of wall time; physics steps and seconds."""
    rng = np.random.default_rng(seed)
    cfg, lrn, hyp = exp.game, exp.learner, exp.hyper
    room = Room(cfg)
    llps = low_level_policies(exp)  # frozen, as in the package (cached; not timed)
    go_actor, go_centre = llps.actor[0], float(llps.centre[0])
    llp_fuzzy = DenseFuzzy([(0.0, 10.0)] * 2, lrn.llp.mfs)
    r = lrn.distance_range
    hlp_fuzzy = DenseFuzzy([(-r, r)] * 4 + [(0.0, lrn.door_range)], lrn.mfs)
    hlp = SharedHLP(
        hlp_fuzzy.n_rules, hyp.gamma, hyp.sigma, lrn.alpha, lrn.beta, lrn.output_limit, rng
    )
    steps = episodes = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        room.reset(sample_starts(cfg, rng))
        go = [False] * 5
        done = False
        while not done:
            xy = room.xy()
            if room.steps % cfg.decision_steps == 0:
                phis = {
                    i: hlp_fuzzy.firing(room.observe(i, xy)) for i in range(5) if room.in_room[i]
                }
                for i, output in hlp.decide(phis).items():
                    go[i] = output <= 0.0  # SPEC: a positive output stops the robot
            headings = [0.0] * 5
            for i in range(5):
                if room.in_room[i] and go[i]:
                    u = float(np.clip(llp_fuzzy.firing(np.array(xy[i])) @ go_actor, -np.pi, np.pi))
                    headings[i] = go_centre + u
            rewards, terminated, truncated = room.step(headings, go, hyp.w)
            for i in range(5):
                hlp.collected[i] += rewards[i]
            steps += room.substeps
            done = terminated or truncated
        hlp.finish()
        episodes += 1
    wall = time.perf_counter() - start
    return {"physics_steps": steps, "seconds": wall, "episodes": episodes}


if __name__ == "__main__":
    run_main(__doc__.splitlines()[0], RoomExperiment, "configs/room/quick.toml", train_naive)
