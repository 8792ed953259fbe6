"""The hallway's whole training control step in one compiled call after the physics.

Why: with the core's compiled seam (``HallwayBatch.advance``) and the learner's
(``FACL.learn_act``), a control step at the GA's batch of four races made some thirteen
Python-level calls (four kernels and numpy's exp among them), about a quarter of its time
beside MuJoCo's (docs/performance.md). Here a step is the physics, ``rules.read_positions``
and numpy's exp of the proximity exponent (``rules.py`` says why it stays numpy's), and one
kernel, :func:`after_physics`: the rules, the learners' TD step and next action
(``kernels.learn_act``), and those actions into the actuators for the next step, called
through its :func:`~altruism_mj.kernels.entry_point`. A restart is one kernel too
(:func:`restart_games`). The kernels call the same kernels as the two seams, in the same
order, so the numbers are theirs and the numpy reference's, bit for bit
(``tests/test_fused_step.py``).

:class:`HallwayControl` is the hallway's :class:`~training.learners.flat_trainer.FusedFlatControl`.
"""

from __future__ import annotations

import numpy as np

from altruism_mj.compiled_step import StepOutcome
from altruism_mj.games.hallway import HallwayBatch, HallwayConfig
from altruism_mj.games.hallway.core import HallwayRows
from altruism_mj.games.hallway.rules import apply_action, read_positions, restart_races, rules
from altruism_mj.kernels import entry_point, kernel
from training.learners import kernels as learner_kernels
from training.learners.facl import FACL
from training.learners.flat_trainer import FlatLoop, warm_flat_fused
from training.learners.fuzzy import FuzzyGrid

AGENTS = 2


@kernel
def after_physics(masked: bool, noise_row: int, race: tuple, learner: tuple, loop: tuple) -> int:
    """A control step after its physics and the proximity's exp: the rules
    (``rules.rules``, of the ``loop``'s moving races when ``masked``), then every learner's
    TD step and next action (``kernels.learn_act`` on the rules' observations and rewards,
    the noise row ``noise_row``), then those actions into the actuators and the positions the
    next step starts from (``rules.apply_action``). Returns how many races ended, or -1 where
    a TD error or an action is not finite (the actions are written all the same: the trainer
    raises before the physics)."""
    state, _, ctrl_columns, x_columns, obs_columns, steps, w, _ = race[:8]
    max_steps, length, gain, together, reward_together, reward_alone = race[8:14]
    x0, x1, closeness, terms, flags, obs = race[14:]
    lo, hi, scale, top, strides, corner, learners, n_rules, tables = learner[:9]
    gamma, alpha, beta, sigma, out_lo, out_hi, clip_exploration = learner[9:]
    noise, moving, learning, flat, strength, value, exploration, taken, delta = loop
    ended = rules(x0, x1, w, closeness, steps, moving, masked, max_steps, length, gain, together,
                  reward_together, reward_alone, terms, flags, state, obs_columns, obs)  # fmt: skip
    n = obs.shape[0]
    x = obs.reshape((n * AGENTS, obs.shape[2]))
    reward = terms[0].reshape(n * AGENTS)
    bad = learner_kernels.learn_act(
        x, lo, hi, scale, top, strides, corner, learners, n_rules, tables, flat, strength,
        value, exploration, reward, gamma, flags[0], AGENTS, learning, False, learning, masked,
        alpha, beta, sigma, noise[noise_row], out_lo, out_hi, clip_exploration, taken, delta,
    )  # fmt: skip
    apply_action(state, ctrl_columns, x_columns, taken, x0)
    return -1 if bad else ended


@kernel
def restart_games(
    games: np.ndarray,
    noise_row: int,
    starts: np.ndarray,
    episode: np.ndarray,
    race: tuple,
    learner: tuple,
    loop: tuple,
) -> None:
    """Races ``games`` start their next episodes (``episode``) at ``starts`` (runs,
    episodes, 2), as ``HallwayBatch.reset`` does (``rules.restart_races``); their learners
    fire the first states and choose their actions with the noise row ``noise_row``
    (``kernels.restart``); every race's actions go into the actuators, with the positions
    the next step starts from (``rules.apply_action``)."""
    state, reset_row, ctrl_columns, x_columns, obs_columns, steps = race[:6]
    x0, obs = race[14], race[19]
    lo, hi, scale, top, strides, corner, _, n_rules, tables = learner[:9]
    sigma, out_lo, out_hi, clip_exploration = learner[12:]
    noise, _, _, flat, strength, value, exploration, taken, _ = loop
    k = games.shape[0]
    firsts = np.empty((k, AGENTS))
    rows = np.empty(k * AGENTS, dtype=np.int64)
    for j in range(k):
        g = games[j]
        for a in range(AGENTS):
            firsts[j, a] = starts[g, episode[g], a]
            rows[AGENTS * j + a] = AGENTS * g + a
    restart_races(state, reset_row, games, x_columns, firsts, steps, obs_columns, obs)
    n = obs.shape[0]
    learner_kernels.restart(
        obs.reshape((n * AGENTS, obs.shape[2])), lo, hi, scale, top, strides, corner, rows,
        n_rules, tables, sigma, noise[noise_row], out_lo, out_hi, clip_exploration, flat,
        strength, value, exploration, taken,
    )  # fmt: skip
    apply_action(state, ctrl_columns, x_columns, taken, x0)


def compile_all() -> None:
    """Compile (or load from the disk cache) the kernels, by one restart and one fused step of
    a one-race batch (:func:`~training.learners.flat_trainer.warm_flat_fused`)."""
    config = HallwayConfig()
    grid = FuzzyGrid([(0.0, config.hall_length), (-1.0, 8.0), (-5.0, 5.0), (-1.0, 8.0)], 3)
    warm_flat_fused(HallwayControl.of, HallwayBatch(1, config), grid, AGENTS)


class HallwayControl:
    """The hallway's fused control step (see the module docstring) on one batch: ``env``'s
    arrays (:meth:`HallwayBatch.compiled_rows`, after the trainer set its ``w``), ``facl``'s
    compiled tables and the trainer's ``loop``."""

    @classmethod
    def of(cls, env: HallwayBatch, facl: FACL, loop: FlatLoop) -> HallwayControl:
        return cls(env, env.compiled_rows(), facl, loop)

    def __init__(self, env: HallwayBatch, rows: HallwayRows, facl: FACL, loop: FlatLoop):
        self.env, self.loop = env, loop
        self.outcome: StepOutcome = env.control
        self._rows = rows
        self._sim = env.sim
        self._substeps = env.sim.substeps
        self._step_all = env.sim.stepper(None)  # every race: one call a step, checked once
        self._race = (
            rows.state, rows.reset_row, rows.ctrl_columns, rows.x_columns, rows.obs_columns,
            rows.steps, rows.w, rows.width, *rows.rule_numbers, rows.x0, rows.x1,
            rows.closeness, rows.terms, rows.flags, rows.obs,
        )  # fmt: skip
        self._learner = facl.kernel_arguments()
        self._loop = (
            loop.noise, loop.active, loop.learning, loop.flat, loop.strength, loop.value,
            loop.exploration, loop.taken, loop.delta,
        )  # fmt: skip
        # the tuples above are the same arrays every step: skip numba's typing of them
        self._after_physics = entry_point(
            after_physics, False, 0, self._race, self._learner, self._loop
        )

    def step(self, noise_row: int, ids: np.ndarray | None) -> int:
        """One control step of races ``ids`` (None: all), the actions of the last step or
        restart already in the actuators; returns how many races ended, or -1 where a TD
        error or an action is not finite."""
        rows = self._rows
        if ids is None:
            self._step_all(self._substeps)
        else:
            self._sim.step(ids)
        read_positions(rows.state, rows.x_columns, rows.width, rows.x1, rows.closeness)
        np.exp(rows.closeness, out=rows.closeness)  # numpy's exp, as the reference
        ended: int = self._after_physics(
            ids is not None, noise_row, self._race, self._learner, self._loop
        )
        return ended

    def restart(self, games: np.ndarray, noise_row: int) -> None:
        """Races ``games`` start their next episodes, their first actions drawn with the noise
        row ``noise_row`` and put into the actuators with every race's."""
        loop = self.loop
        restart_games(
            games, noise_row, loop.starts, loop.episode, self._race, self._learner, self._loop
        )
