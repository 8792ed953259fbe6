"""What the naive baselines share: the planar robots' addresses, dense fuzzy firing, and the
``python -m`` entry point.

Dense on purpose: every one of the K^n rules is evaluated each step, as a first implementation
would; the package's :class:`training.learners.fuzzy.FuzzyGrid` fires only the 2^n that can.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np

from training.config import load_experiment


class PlanarScene:
    """One ``MjData`` of a scene of planar slide-and-yaw robots, with each robot's addresses
    looked up by name once, as a first implementation would: the stag hunt's and the room's
    naive games share it."""

    def __init__(self, model: mujoco.MjModel, agents: tuple[str, ...], game: str, substeps: int):
        self.model = m = model
        self.data = mujoco.MjData(m)
        self.substeps = substeps

        def joint(a: str, name: str) -> int:
            return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{a}/{name}")

        def actuator(a: str, name: str) -> int:
            return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{a}/{name}")

        if joint(agents[0], "slide_x") < 0:
            raise ValueError(f"naive {game}: the robot is not a planar slide robot")
        self.qx = [int(m.jnt_qposadr[joint(a, "slide_x")]) for a in agents]
        self.qy = [int(m.jnt_qposadr[joint(a, "slide_y")]) for a in agents]
        self.qyaw = [int(m.jnt_qposadr[joint(a, "yaw")]) for a in agents]
        self.vx = [int(m.jnt_dofadr[joint(a, "slide_x")]) for a in agents]
        self.vy = [int(m.jnt_dofadr[joint(a, "slide_y")]) for a in agents]
        self.u = [(actuator(a, "vel_x"), actuator(a, "vel_y"), actuator(a, "turn")) for a in agents]
        mujoco.mj_kinematics(m, self.data)
        bases = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{a}/base") for a in agents]
        self.origin = [self.data.xpos[b, :2].copy() for b in bases]


class DenseFuzzy:
    """Triangular partitions over each input; firing of every rule as one dense vector."""

    def __init__(self, ranges, mfs):
        self.lo = np.array([r[0] for r in ranges], dtype=float)
        self.hi = np.array([r[1] for r in ranges], dtype=float)
        self.centres = [np.linspace(lo, hi, mfs) for lo, hi in ranges]
        self.widths = [c[1] - c[0] for c in self.centres]
        self.n_rules = mfs ** len(ranges)

    def firing(self, x):
        x = np.clip(x, self.lo, self.hi)
        phi = np.ones(1)
        for xi, c, width in zip(x, self.centres, self.widths, strict=True):
            mu = np.maximum(0.0, 1.0 - np.abs(xi - c) / width)
            phi = np.outer(phi, mu).ravel()  # rule index in C order, as the package's grid
        return phi / phi.sum()


class DenseActorCritic:
    """One fuzzy actor-critic over all rules: actor ``w`` and critic ``z``, dense vectors."""

    def __init__(self, n_rules, gamma, sigma, alpha, beta, limit, rng):
        self.w = np.zeros(n_rules)
        self.z = np.zeros(n_rules)
        self.gamma, self.sigma, self.alpha, self.beta = gamma, sigma, alpha, beta
        self.limit = limit
        self.rng = rng

    def act(self, phi):
        """(u, u'): the greedy output and the explored one, both clipped to the limits."""
        u = float(np.clip(phi @ self.w, -self.limit, self.limit))
        taken = float(np.clip(u + self.sigma * self.rng.standard_normal(), -self.limit, self.limit))
        return u, taken

    def td(self, phi, exploration, reward, v_next):
        """One TD step: critic towards r + gamma V(s'), actor along the exploration."""
        delta = reward + self.gamma * v_next - phi @ self.z
        self.z += self.alpha * delta * phi
        self.w += self.beta * delta * exploration * phi


def run_main(
    description: str,
    experiment: type,
    default_config: str,
    train_naive: Callable[[Any, float, int], dict],
) -> None:
    """``python -m training.bench.naive.<game> [--config] [--seconds] [--seed]``: one JSON line."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--config", default=default_config)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    exp: Any = load_experiment(experiment, args.config)
    result = train_naive(exp, args.seconds, args.seed)
    result["steps_per_s"] = result["physics_steps"] / result["seconds"]
    print(json.dumps(result))
