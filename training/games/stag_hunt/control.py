"""The stag hunt's whole training control step in two compiled calls around the physics.

Why: with every part compiled (the HLPs' decisions, the LLPs' headings, the commands, the
rules), a control step of the trainer's generic loop still made some fifty Python-level calls
(docs/performance.md): each part's own call with the glue around it, reading the same
positions and flags several times. Here the parts are one kernel before the physics
(:func:`before_physics`: the positions, who decides, the HLPs' decisions and their choices, the
LLPs' headings, the commands' inputs) and one after it (:func:`after_physics`: the positions,
the rules, and at a game's end the reward into the HLPs and their terminal TD steps). Between
them numpy takes the commands' trigonometry (``planar_commands`` says why) and MuJoCo the
physics. The kernels call the same kernels the parts call, in the same order, so the numbers
are those of the parts and of the numpy reference, bit for bit
(``tests/test_fused_hierarchical.py``).

:class:`StagHuntControl` is the stag hunt's
:class:`~training.learners.hierarchical_trainer.FusedControl`.
"""

from __future__ import annotations

import numpy as np

from altruism_mj.games.stag_hunt import StagHuntBatch, StagHuntConfig
from altruism_mj.games.stag_hunt.core import StagHuntRows
from altruism_mj.games.stag_hunt.rules import NO_IDS, reset_rows, rules_after_physics
from altruism_mj.kernels import kernel
from altruism_mj.planar_commands import command_inputs, positions, trigonometry, write_commands
from training.learners.episodes import deciding_slots
from training.learners.fuzzy import FuzzyGrid
from training.learners.hierarchical import HighLevelPolicy, LowLevelPolicies
from training.learners.hierarchical_trainer import ControlLoop, warm_fused
from training.learners.kernels import decide, finish, headings

#: commitment NONE (:mod:`altruism_mj.games.stag_hunt.core`) and the LLP rows of the choices
#: (:mod:`training.games.stag_hunt.learning`: STAG_LLP, BERRIES_LLP)
_NONE, _STAG_LLP, _BERRIES_LLP = 0, 0, 1


@kernel
def before_physics(
    noise: np.ndarray,
    decision_steps: int,
    live: np.ndarray,
    state: np.ndarray,
    xy_columns: np.ndarray,
    origin: np.ndarray,
    yaw_columns: np.ndarray,
    speed: float,
    committed: np.ndarray,
    steps: np.ndarray,
    x0: np.ndarray,
    moving: np.ndarray,
    deciding: np.ndarray,
    obs: np.ndarray,
    choice: np.ndarray,
    heading: np.ndarray,
    rotation: np.ndarray,
    speeds: np.ndarray,
    hlp: tuple,
    llp: tuple,
) -> int:
    """A control step up to its trigonometry: read the positions before the physics (``x0``,
    every game's), mark who decides (the uncommitted agents of the ``live`` games at a
    decision), let them decide (``kernels.decide`` with the HLPs' arguments ``hlp`` and the
    step's ``noise``, every agent's inputs the x and y of all three), turn every agent's HLP
    output into its LLP (positive: the berries), steer by the LLPs (``kernels.headings``,
    ``llp`` its arguments after the positions and before ``which``'s) and form the commands'
    inputs (``planar_commands.command_inputs``). Returns ``decide``'s count (0 where nobody
    decides; < 0 its report of non-finite values)."""
    n = committed.shape[0]
    positions(state, xy_columns, origin, NO_IDS, True, x0)
    for e in range(n):
        for a in range(3):
            moving[e, a] = committed[e, a] == _NONE
    k = 0
    if deciding_slots(steps, decision_steps, live, moving, deciding):
        for e in range(n):
            for a in range(3):
                for j in range(3):
                    obs[3 * e + a, 2 * j] = x0[e, j, 0]
                    obs[3 * e + a, 2 * j + 1] = x0[e, j, 1]
        k = decide(obs, deciding, noise, *hlp)
        if k < 0:
            return k
        output = hlp[-3]
        for e in range(n):
            for a in range(3):
                choice[e, a] = _BERRIES_LLP if output[3 * e + a] > 0.0 else _STAG_LLP
    lo, hi, scale, top, strides, corner, actor, centre, limit = llp
    headings(x0, lo, hi, scale, top, strides, corner, choice, actor, centre, limit, heading)
    command_inputs(state, yaw_columns, heading, moving, speed, rotation, speeds)
    return k


@kernel
def after_physics(
    ids: np.ndarray,
    masked: bool,
    rules: tuple,
    ending: np.ndarray,
    finish_args: tuple,
) -> int:
    """A control step after its physics: :func:`rules_after_physics` with ``rules`` its
    arguments but the ids; then, where games ended, their agents' terminal rewards added to
    the HLPs' collected rewards and their terminal TD steps (``kernels.finish``, ``ending``
    scratch (n * 3,)). Returns how many games ended, or ``finish``'s report (< 0)."""
    state, xy_columns, origin, stepping, x0, x1, goals, committed, arrival_step = rules[:9]
    steps, w, max_steps, capture2, stag_value, min_hunters, lone, berries = rules[9:17]
    arrived, values, flags = rules[17:]
    ended = rules_after_physics(
        state, xy_columns, origin, ids, masked, stepping, x0, x1, goals, committed,
        arrival_step, steps, w, max_steps, capture2, stag_value, min_hunters, lone, berries,
        arrived, values, flags,
    )  # fmt: skip
    if ended:
        collected = finish_args[12]
        n = flags.shape[1]
        for e in range(n):
            for a in range(3):
                collected[3 * e + a] += values[0, e, a]  # the HLPs' collect, every slot
                ending[3 * e + a] = flags[0, e] or flags[1, e]
        k = finish(ending, *finish_args)
        if k < 0:
            return k
    return ended


def compile_all() -> None:
    """Compile (or load from the disk cache) the kernels, by one fused step and one restart
    of a one-game batch (:func:`~training.learners.hierarchical_trainer.warm_fused`)."""
    config = StagHuntConfig()
    field = [(0.0, config.field_size)]
    warm_fused(StagHuntControl.of, StagHuntBatch(1, config), FuzzyGrid(field * 6, 4),
               np.arange(3), FuzzyGrid(field * 2, 3), 2)  # fmt: skip


class StagHuntControl:
    """The stag hunt's fused control step (see the module docstring) on one batch: ``env``
    with the driver's state rows (:meth:`StagHuntBatch.compiled_rows`), ``hlp`` and ``llps``
    compiled, built after the trainer set the batch's ``w``."""

    @classmethod
    def of(
        cls, env: StagHuntBatch, hlp: HighLevelPolicy, llps: LowLevelPolicies, loop: ControlLoop
    ) -> StagHuntControl | None:
        """The fused step of ``env``, or None where its driver has no state rows (the
        trainer then plays the parts)."""
        rows = env.compiled_rows()
        return None if rows is None else cls(env, rows, hlp, llps, loop)

    def __init__(
        self,
        env: StagHuntBatch,
        rows: StagHuntRows,
        hlp: HighLevelPolicy,
        llps: LowLevelPolicies,
        loop: ControlLoop,
    ):
        assert env.last_step is not None  # compiled_rows() made it
        self.env, self.hlp, self.loop = env, hlp, loop
        self.outcome = env.last_step
        n = env.n_envs
        self._x0, self._x1 = np.empty((n, 3, 2)), np.empty((n, 3, 2))
        self._moving = np.empty((n, 3), dtype=bool)
        self._deciding = np.zeros(n * 3, dtype=bool)
        self._ending = np.zeros(n * 3, dtype=bool)
        self._obs = np.empty((n * 3, 6))
        # the choice of every agent from the HLPs' outputs, zeros before any decision: the stag
        self._choice = np.where(hlp.output.reshape(n, 3) > 0.0, _BERRIES_LLP, _STAG_LLP)
        self._heading, self._speeds = np.empty((n, 3)), np.empty((n, 3))
        self._rotation = np.empty((n, 3), dtype=np.complex128)
        self._turn, self._cos, self._sin = (np.empty((n, 3)) for _ in range(3))
        self._rows = rows
        # the HLPs' kernel arguments: their tables stay the same arrays through a training
        self._decide, self._finish = hlp.kernel_arguments()
        self._llp = (*llps.grid.kernel_args, np.ascontiguousarray(llps.actor), llps.centre, np.pi)
        self._rules = (
            rows.state, rows.xy_columns, rows.origin, rows.stepping, self._x0, self._x1,
            rows.goals, rows.committed, rows.arrival_step, rows.steps, rows.w,
            *rows.rule_numbers, rows.arrived, rows.values, rows.flags,
        )  # fmt: skip

    def step(self, noise_row: int, ids: np.ndarray, n_live: int) -> int:
        """One control step of the ``ids`` (``n_live`` of them) games; returns how many ended
        (their outcome in :attr:`outcome`, their HLPs' terminal steps taken)."""
        rows, loop = self._rows, self.loop
        rotation, heading, turn = self._rotation, self._heading, self._turn
        k = before_physics(
            loop.noise[noise_row], loop.decision_steps, loop.live, rows.state, rows.xy_columns,
            rows.origin, rows.yaw_columns, rows.speed, rows.committed, rows.steps, self._x0,
            self._moving, self._deciding, self._obs, self._choice, heading, rotation,
            self._speeds, self._decide, self._llp,
        )  # fmt: skip
        if k > 0:  # decided(k)'s bookkeeping, without its call
            self.hlp.decisions += 1
        elif k < 0:
            self.hlp.decided(k)
        trigonometry(heading, rotation, turn, self._cos, self._sin)
        write_commands(rows.state, rows.ctrl_columns, rows.yaw_columns, self._speeds, self._cos,
                       self._sin, turn)  # fmt: skip
        masked = n_live != self.env.n_envs
        self.env.sim.step(ids if masked else None)
        ended: int = after_physics(ids if masked else NO_IDS, masked, self._rules, self._ending,
                                   self._finish)  # fmt: skip
        if ended < 0:
            self.hlp.finished(ended)
        return ended

    def restart(self, n_restart: int) -> None:
        """Reset the ``loop.restart`` games (its first ``n_restart``) to their next starts."""
        rows, loop = self._rows, self.loop
        games, runs, episodes = loop.restart
        reset_rows(rows.state, rows.reset_row, rows.xy_columns, rows.origin, games[:n_restart],
                   loop.starts, runs[:n_restart], episodes[:n_restart], rows.steps,
                   rows.committed, rows.arrival_step)  # fmt: skip
