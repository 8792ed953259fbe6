"""The naive baseline for the hallway: the FACL training a user would write first.

It is what ``altruism-mj bench`` compares our batched trainer against (issue 9). It is an honest
first version, not a strawman:

- the same scene, physics and control period (the package's ``build_model``; one ``MjData``,
  stepped with ``mj_step(model, data, nstep=substeps)``, reset in place, never re-created);
- the same rules (rewards, crossing by interpolation, time limit) and the same learning maths
  (SPEC 1: TD error, critic and actor updates, Gaussian exploration, clipping);
- numpy everywhere, but **dense** fuzzy inference: every agent computes the firing strength of
  all K^n rules (7^4 = 2401 for the hallway) with an outer product of its memberships, and the
  output, value and updates are dot products and ``+=`` over all of them;
- one environment at a time, one training at a time, plain Python for the per-step game logic.

What it does not do is what the package does: sparse firing of the 2^n active rules, many
environments per MuJoCo call, and batched numpy over trainings.

Run it alone with ``python -m training.bench.naive.hallway --seconds 10``.
"""

from __future__ import annotations

import math
import time

import mujoco
import numpy as np

from altruism_mj.games.hallway import build_model
from training.bench.naive.common import DenseActorCritic, DenseFuzzy, run_main
from training.games.hallway.learning import HallwayExperiment


class DenseFACL(DenseActorCritic):
    """One agent's fuzzy actor-critic over all rules, learning every control step."""

    def learn(self, phi, u, taken, reward, phi_next, terminal):
        v_next = 0.0 if terminal else phi_next @ self.z
        self.td(phi, taken - u, reward, v_next)


class Hallway:
    """One hallway game on one MjData."""

    def __init__(self, config):
        self.cfg = config
        self.model = build_model(config)
        self.data = mujoco.MjData(self.model)
        self.substeps = config.substeps
        joints = [f"{a}/slide_x" for a in ("sharon", "diana")]
        ids = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joints]
        self.qadr = [int(self.model.jnt_qposadr[i]) for i in ids]
        self.vadr = [int(self.model.jnt_dofadr[i]) for i in ids]
        acts = [f"{a}/force_x" for a in ("sharon", "diana")]
        self.uadr = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in acts]
        self.steps = 0

    def reset(self, starts):
        mujoco.mj_resetData(self.model, self.data)
        for adr, x in zip(self.qadr, starts, strict=True):
            self.data.qpos[adr] = x
        mujoco.mj_forward(self.model, self.data)
        self.steps = 0

    def observe(self):
        x = [self.data.qpos[a] for a in self.qadr]
        v = [self.data.qvel[a] for a in self.vadr]
        return [np.array([x[i], v[i], x[1 - i] - x[i], v[1 - i]]) for i in range(2)]

    def step(self, forces, w):
        cfg = self.cfg
        x0 = [self.data.qpos[a] for a in self.qadr]
        for adr, f in zip(self.uadr, forces, strict=True):
            self.data.ctrl[adr] = f
        mujoco.mj_step(self.model, self.data, nstep=self.substeps)
        self.steps += 1
        x1 = [self.data.qpos[a] for a in self.qadr]
        length = cfg.hall_length
        gap = x1[0] - x1[1]
        closeness = cfg.proximity_gain * math.exp(-((gap / cfg.proximity_width) ** 2))
        rewards = [
            w * (min(x1[i], length) - min(x0[i], length)) + (1 - w) * closeness for i in range(2)
        ]
        crossed = [x1[i] >= length > x0[i] for i in range(2)]
        terminated = any(crossed)
        if terminated:
            fracs = [(length - x0[i]) / (x1[i] - x0[i]) for i in range(2) if crossed[i]]
            t = min(min(fracs), 1.0)
            at = [x0[i] + t * (x1[i] - x0[i]) for i in range(2)]
            together = abs(at[0] - at[1]) <= cfg.together_distance
            for i in range(2):
                if together:
                    rewards[i] += cfg.reward_together
                elif crossed[i]:
                    rewards[i] += cfg.reward_alone
        truncated = not terminated and self.steps >= cfg.max_steps
        return rewards, terminated, truncated


def train_naive(exp: HallwayExperiment, seconds: float, seed: int = 0) -> dict:
    """Train one run for about ``seconds`` of wall time; physics steps and seconds taken."""
    rng = np.random.default_rng(seed)
    env = Hallway(exp.game)
    lrn, hyp = exp.learner, exp.hyper
    fuzzy = DenseFuzzy(lrn.ranges(), lrn.mfs)
    agents = [
        DenseFACL(fuzzy.n_rules, g, hyp.sigma, lrn.alpha, lrn.beta, lrn.force_limit, rng)
        for g in (hyp.gamma_sharon, hyp.gamma_diana)
    ]
    lo, hi = exp.game.start_range
    steps = episodes = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        env.reset(rng.uniform(lo, hi, size=2))
        phis = [fuzzy.firing(o) for o in env.observe()]
        done = False
        while not done:
            actions = [agent.act(phi) for agent, phi in zip(agents, phis, strict=True)]
            rewards, terminated, truncated = env.step([a[1] for a in actions], hyp.w)
            steps += env.substeps
            phis_next = [fuzzy.firing(o) for o in env.observe()]
            for i, agent in enumerate(agents):
                u, taken = actions[i]
                agent.learn(phis[i], u, taken, rewards[i], phis_next[i], terminated)
            phis = phis_next
            done = terminated or truncated
        episodes += 1
    wall = time.perf_counter() - start
    return {"physics_steps": steps, "seconds": wall, "episodes": episodes}


if __name__ == "__main__":
    run_main(__doc__.splitlines()[0], HallwayExperiment, "configs/hallway/quick.toml", train_naive)
