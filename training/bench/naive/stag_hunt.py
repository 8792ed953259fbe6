"""The naive baseline for the stag hunt: the hierarchical FACL training a user would write first.

It is what ``altruism-mj bench`` compares our batched trainer against (issue 9). An honest first
version, not a strawman:

- the same scene, robots, driver and physics (the package's ``build_model``; one ``MjData``,
  stepped with ``mj_step(model, data, nstep=substeps)``, reset in place);
- the same rules: commitment on the closest approach to a goal within a control step,
  terminal rewards ``w R_ind + (1 - w) R_team``, the 30 s limit;
- the same frozen low-level policies (the package's cached LLPs: training them is a one-off
  that the bench does not time), evaluated **densely** over all 81 rules;
- the same high-level learning (SPEC 1 and 2.2): every ``decision_period`` each uncommitted
  agent closes its open decision with a TD step and decides again; **dense** over all 4^6 = 4096
  rules of its own HLP;
- one game at a time (the package plays ``games_per_run`` games side by side into the same
  HLPs; here they are played one after the other), plain Python for the per-step game logic.

Run it alone with ``python -m training.bench.naive.stag_hunt --seconds 10``.
"""

from __future__ import annotations

import cmath
import math
import time

import mujoco
import numpy as np

from altruism_mj.games.stag_hunt import AGENTS, build_model
from training.bench.naive.common import DenseActorCritic, DenseFuzzy, PlanarScene, run_main
from training.games.stag_hunt.learning import StagHuntExperiment, low_level_policies

NONE, STAG, BERRIES = 0, 1, 2


class DenseHLP(DenseActorCritic):
    """One agent's high-level fuzzy actor-critic over all rules, with its open decision."""

    def __init__(self, n_rules, gamma, sigma, alpha, beta, limit, rng):
        super().__init__(n_rules, gamma, sigma, alpha, beta, limit, rng)
        self.open = None  # (phi, exploration) of the decision in force
        self.collected = 0.0

    def decide(self, phi):
        """Close the open decision towards V(phi), then take a new one; returns the output."""
        if self.open is not None:
            self.td(*self.open, self.collected, phi @ self.z)
        u, taken = self.act(phi)
        self.open, self.collected = (phi, taken - u), 0.0
        return taken

    def finish(self, reward):
        if self.open is not None:
            self.td(*self.open, self.collected + reward, 0.0)
        self.open, self.collected = None, 0.0


class StagHunt(PlanarScene):
    """One stag hunt on one MjData."""

    def __init__(self, config):
        super().__init__(build_model(config), AGENTS, "stag hunt", config.substeps)
        self.cfg = config
        self.goals = [np.array(config.stag), np.array(config.berries)]
        self.steps = 0
        self.committed = [NONE] * 3

    def reset(self, starts):
        mujoco.mj_resetData(self.model, self.data)
        for i in range(3):
            self.data.qpos[self.qx[i]] = starts[i][0] - self.origin[i][0]
            self.data.qpos[self.qy[i]] = starts[i][1] - self.origin[i][1]
        mujoco.mj_forward(self.model, self.data)
        self.steps = 0
        self.committed = [NONE] * 3

    def xy(self):
        q = self.data.qpos
        return [np.array([q[self.qx[i]], q[self.qy[i]]]) + self.origin[i] for i in range(3)]

    def step(self, headings):
        cfg, d = self.cfg, self.data
        x0 = self.xy()
        for i, h in enumerate(headings):
            vx, vy, turn = self.u[i]
            speed = cfg.speed if self.committed[i] == NONE else 0.0
            d.ctrl[vx] = speed * math.cos(h)
            d.ctrl[vy] = speed * math.sin(h)
            if speed > 0:
                yaw = d.qpos[self.qyaw[i]]
                d.ctrl[turn] = yaw + cmath.phase(cmath.exp(1j * (h - yaw)))
        mujoco.mj_step(self.model, d, nstep=self.substeps)
        self.steps += 1
        x1 = self.xy()
        for i in range(3):
            if self.committed[i] != NONE:
                continue
            seg = x1[i] - x0[i]
            best = None
            for code, goal in ((STAG, self.goals[0]), (BERRIES, self.goals[1])):
                rel = goal - x0[i]
                along = min(max(rel @ seg / max(seg @ seg, 1e-12), 0.0), 1.0)
                gap = rel - along * seg
                if gap @ gap <= cfg.capture_radius**2 and (best is None or along < best[0]):
                    best = (along, code)
            if best is not None:
                self.committed[i] = best[1]
        everyone = NONE not in self.committed
        truncated = not everyone and self.steps >= cfg.max_steps
        return everyone, truncated

    def terminal_rewards(self, w):
        cfg = self.cfg
        hunters = self.committed.count(STAG)
        individual = []
        for c in self.committed:
            if c == STAG:
                individual.append(
                    cfg.stag_value / hunters
                    if hunters >= cfg.min_hunters
                    else cfg.lone_hunter_value
                )
            else:
                individual.append(cfg.berries_value if c == BERRIES else 0.0)
        team = sum(individual)
        return [w * r + (1 - w) * team for r in individual]


def train_naive(exp: StagHuntExperiment, seconds: float, seed: int = 0) -> dict:
    """Train one run's HLPs for about ``seconds`` of wall time; physics steps and seconds."""
    rng = np.random.default_rng(seed)
    cfg, lrn, hyp = exp.game, exp.learner, exp.hyper
    game = StagHunt(cfg)
    llps = low_level_policies(exp)  # frozen, as in the package (cached; not timed)
    llp_fuzzy = DenseFuzzy([(0.0, cfg.field_size)] * 2, exp.learner.llp.mfs)
    hlp_fuzzy = DenseFuzzy([(0.0, cfg.field_size)] * 6, lrn.mfs)
    gammas = (hyp.gamma_nora, hyp.gamma_jean, hyp.gamma_ivan)
    hlps = [
        DenseHLP(hlp_fuzzy.n_rules, g, hyp.sigma, lrn.alpha, lrn.beta, lrn.output_limit, rng)
        for g in gammas
    ]
    steps = episodes = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        starts = rng.uniform(0.0, cfg.field_size, size=(3, 2))
        for i in range(3):  # resample starts too close to a goal
            while min(np.linalg.norm(starts[i] - g) for g in game.goals) < cfg.start_clearance:
                starts[i] = rng.uniform(0.0, cfg.field_size, size=2)
        game.reset(starts)
        choice = [0, 0, 0]
        done = False
        while not done:
            xy = game.xy()
            if game.steps % cfg.decision_steps == 0 and NONE in game.committed:
                phi = hlp_fuzzy.firing(np.concatenate(xy))  # every HLP sees the same 6 inputs
                for i in range(3):
                    if game.committed[i] == NONE:
                        choice[i] = 1 if hlps[i].decide(phi) > 0 else 0  # 1: berries
            headings = []
            for i in range(3):
                phi = llp_fuzzy.firing(xy[i])
                u = float(np.clip(phi @ llps.actor[choice[i]], -np.pi, np.pi))
                headings.append(llps.centre[choice[i]] + u)
            terminated, truncated = game.step(headings)
            steps += game.substeps
            done = terminated or truncated
        for hlp, reward in zip(hlps, game.terminal_rewards(hyp.w), strict=True):
            hlp.finish(reward)
        episodes += 1
    wall = time.perf_counter() - start
    return {"physics_steps": steps, "seconds": wall, "episodes": episodes}


if __name__ == "__main__":
    run_main(
        __doc__.splitlines()[0], StagHuntExperiment, "configs/stag_hunt/quick.toml", train_naive
    )
