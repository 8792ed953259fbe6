"""Markov Stag Hunt (SPEC 2.2): three hunters on a 50 x 50 m field choose between a stag, which
needs at least two of them, and a berry patch that anyone can take alone.

Agents: ``nora``, ``jean`` and ``ivan``, planar point-mass robots (``models/robots/point_mass.xml``)
that move along a commanded heading at ``speed``. The action of each agent is a heading in
radians, held over ``control_period``; the robot's driver turns it into velocity commands.

Rules (every choice the SPEC leaves open is a config field; see ``docs/stag_hunt.md``):

- **Arrival is commitment.** An agent commits to a goal the first time it comes within
  ``capture_radius`` of it, measured along the straight segment it travelled in the control step
  (so a coarse control period cannot jump over the disc). A committed agent stops and stays
  committed to the end of the episode. Passing near a goal commits just as heading for it does:
  the game judges positions, not intentions. If one segment reaches both goals, the one reached
  first along the segment wins (with the default layout this cannot happen).
- **Episode end.** The episode ends at the first control step after which every agent has
  committed (``terminated``), or at ``max_episode_seconds`` (``truncated``; both end the game and
  both pay the terminal rewards). Rewards are paid only then; there is no shaping in the game.
- **Arrival order does not matter.** Payoffs depend only on who is committed to what when the
  episode ends: a stag hunter that arrives first waits at the stag and shares it with whoever
  arrives later. Two agents arriving in the same step are simply both committed.
- **Individual payoffs R_ind.** Stag: ``stag_value`` (10) split equally among its hunters if
  there are at least ``min_hunters`` (2); with fewer, each hunter gets ``lone_hunter_value`` (-2).
  Berries: ``berries_value`` (4) to every agent committed to them (the patch is not used up). An
  agent that never committed gets 0. R_ind is paid in the step that ends the game, split into
  the terms ``stag_share``, ``lone_hunter`` and ``berries`` (``GameStep.individual_terms``,
  unweighted; they add up to R_ind exactly in this order).
- **Terminal reward** ``R_i = w R_ind_i + (1 - w) R_team`` with ``R_team = sum_j R_ind_j``; ``w`` is
  per environment. The ``info`` terms, which sum exactly to the reward, are ``stag_share``,
  ``lone_hunter`` and ``berries`` (each already multiplied by w) and ``team`` ((1 - w) R_team).
- **Success** (the test's pass condition): exactly two agents committed to the stag and one to
  the berries when the episode ends.

Worked examples (w = 0.5): all three on the stag get 0.5 * 10/3 + 0.5 * 10 = 6.6667 each (the
SPEC's "6.665" is the same sum with 10/3 rounded to 3.33); two on the stag and one on the berries
get 9.5, 9.5 and 9.

Selfish policy (the altruism counterfactual, ``SPEC.selfish``): :func:`best_response`, at each
decision the goal with the higher own payoff given where the others are headed (see there for
what "headed" means, the first decision and ties). Scripted altruist: ``nearest_two_hunt``.
Note that two on the stag and one on the berries is a strict Nash equilibrium of the payoffs
(a hunter that leaves gets 4 < 5, the berry picker that joins gets 10/3 < 4), so in a passed
game nobody gives up R_ind against scripted partners; the altruism measures report that as
found (``docs/stag_hunt.md``).

Default layout: the stag at (50, 10) on the east edge, the berries at (25, 50) on the north edge.
Goals on the edge keep every start on one side of them, which a fuzzy heading policy (a smooth
function of x and y) needs: around a goal inside the field it would have to wrap its heading
through 2 pi somewhere. The farthest point of the field is 64 m from the stag, reached in 16 s at
4 m/s, so either goal can be reached from anywhere within the 30 s episode.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType

import mujoco
import numpy as np

from altruism_mj.compiled_step import StepOutcome
from altruism_mj.config import setting
from altruism_mj.contract import GameStep, Policy
from altruism_mj.errors import ModelError
from altruism_mj.games.clock import HierarchicalClock, seconds
from altruism_mj.games.lockstep import PlanarLockstep
from altruism_mj.robots import PLANAR_INTERFACE, PlanarDriver, drive, planar_robot
from altruism_mj.scene import AGENT_COLORS, build_scene

AGENTS = ("nora", "jean", "ivan")
GOALS = ("stag", "berries")
#: Commitment codes in ``StagHuntBatch.committed``.
NONE, STAG, BERRIES = 0, 1, 2
REWARD_TERMS = ("stag_share", "lone_hunter", "berries", "team")
#: R_ind by term, in the order in which they add up to ``GameStep.individual``.
INDIVIDUAL_TERMS = ("stag_share", "lone_hunter", "berries")


@dataclass(frozen=True)
class StagHuntConfig(HierarchicalClock):
    """Physics, layout and payoffs of the stag hunt. Defaults are the quick scale."""

    timestep: float = seconds(0.05, "physics timestep, s")
    control_period: float = seconds(0.5, "seconds a heading is held (a multiple of timestep)")
    max_episode_seconds: float = seconds(30.0, "episode time limit, s (SPEC: 30)")
    field_size: float = setting(50.0, "the field spans [0, field_size] in x and y, m (SPEC: 50)")
    speed: float = setting(4.0, "agents' travel speed, m/s", lo=0.0, lo_open=True)
    capture_radius: float = setting(
        1.0, "an agent commits to a goal within this distance, m", lo=0.0, lo_open=True
    )
    stag: tuple[float, float] = setting((50.0, 10.0), "stag position (x, y), m")
    berries: tuple[float, float] = setting((25.0, 50.0), "berry patch position (x, y), m")
    stag_value: float = setting(10.0, "value of the stag, split among its hunters (SPEC: 10)")
    min_hunters: int = setting(2, "hunters the stag needs (SPEC: 2)", lo=1)
    lone_hunter_value: float = setting(
        -2.0, "R_ind of each hunter when there are too few of them (SPEC: -2)"
    )
    berries_value: float = setting(4.0, "R_ind of each agent at the berries (SPEC: 4)")
    start_clearance: float = setting(
        5.0, "training starts keep at least this distance from each goal, m", lo=0.0
    )
    robot: str = setting(
        "point_mass", "planar robot model in models/robots, or a path to an MJCF file"
    )
    marker_radius: float = setting(
        0.8, "radius of the coloured disc drawn over each agent in videos (visual only), m", lo=0.0
    )

    def validate(self) -> None:
        self.check_hierarchical_clock()
        for name in GOALS:
            x, y = getattr(self, name)
            if not (0.0 <= x <= self.field_size and 0.0 <= y <= self.field_size):
                raise ValueError(f"{name} {getattr(self, name)} is outside the field")
        gap = float(np.hypot(self.stag[0] - self.berries[0], self.stag[1] - self.berries[1]))
        if gap <= 2 * self.capture_radius:
            raise ValueError(f"stag and berries are {gap:.2f} m apart, closer than 2 capture radii")

    def goals(self) -> np.ndarray:
        """(2, 2): stag and berries positions, in the order of the codes STAG, BERRIES."""
        return np.array([self.stag, self.berries], dtype=np.float64)


def _ids(model: mujoco.MjModel, obj: mujoco.mjtObj, names: list[str]) -> np.ndarray:
    ids = np.array([mujoco.mj_name2id(model, obj, n) for n in names], dtype=np.int64)
    if (ids < 0).any():
        missing = names[int(np.flatnonzero(ids < 0)[0])]
        raise ModelError(f"stag field has no {obj.name.removeprefix('mjOBJ_').lower()} '{missing}'")
    return ids


def build_model(config: StagHuntConfig) -> mujoco.MjModel:
    """The stag field with three robots, goals moved to the configured positions.

    The goal sites and their marker geoms are static world elements, so their positions are
    written into the compiled model (the same result as an MjSpec edit, and it keeps the one
    robot-attachment path of :func:`altruism_mj.scene.build_scene`). Geoms named
    ``<goal>_*`` move with their goal; ``<goal>_zone`` gets the capture radius. The field is
    fenced by limits on the slide joints, so no agent leaves [0, field_size]^2 (there are no
    contacts in this scene).
    """
    interface, _ = planar_robot(config.robot, config.timestep)
    model = build_scene("stag_field", config.robot, AGENTS, interface, timestep=config.timestep)
    for goal in GOALS:
        site = _ids(model, mujoco.mjtObj.mjOBJ_SITE, [goal])[0]
        shift = np.array([*getattr(config, goal), 0.0]) - model.site_pos[site]
        shift[2] = 0.0
        model.site_pos[site] += shift
        for g in range(model.ngeom):
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
            if name.startswith(f"{goal}_") and model.geom_bodyid[g] == 0:
                model.geom_pos[g] += shift
        zone = _ids(model, mujoco.mjtObj.mjOBJ_GEOM, [f"{goal}_zone"])[0]
        model.geom_size[zone, 0] = config.capture_radius
    if interface is not PLANAR_INTERFACE:  # wheeled robots are not fenced (no slides to limit)
        return _mark_agents(model, config)
    # the fence: slide limits keep every agent's centre on the field (qpos is relative to spawn)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    bases = _ids(model, mujoco.mjtObj.mjOBJ_BODY, [f"{a}/base" for a in AGENTS])
    for axis, joint in enumerate(("slide_x", "slide_y")):
        slides = _ids(model, mujoco.mjtObj.mjOBJ_JOINT, [f"{a}/{joint}" for a in AGENTS])
        origin = data.xpos[bases, axis]
        model.jnt_limited[slides] = True
        model.jnt_range[slides] = np.stack([-origin, config.field_size - origin], axis=1)
    return _mark_agents(model, config)


def _mark_agents(model: mujoco.MjModel, config: StagHuntConfig) -> mujoco.MjModel:
    markers = _ids(model, mujoco.mjtObj.mjOBJ_SITE, [f"{a}/center" for a in AGENTS])
    model.site_size[markers, 0] = config.marker_radius
    model.site_rgba[markers] = np.array(AGENT_COLORS[: len(AGENTS)])
    return model


def terminal_rewards(
    committed: np.ndarray, w: np.ndarray, config: StagHuntConfig
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Terminal terms (each (n, 3)) and R_ind (n, 3) for commitments (n, 3), per-env w.

    The reward is :func:`sum_terms` of the terms (the room's ``terminal_rewards`` has the same
    shape of answer).
    """
    w = np.asarray(w, dtype=np.float64).reshape(-1, 1)
    parts = individual_parts(committed, config)
    stag_part, lone_part, berries_part = (parts[k] for k in INDIVIDUAL_TERMS)
    individual = stag_part + lone_part + berries_part
    team = individual.sum(axis=1, keepdims=True)
    terms = {
        "stag_share": w * stag_part,
        "lone_hunter": w * lone_part,
        "berries": w * berries_part,
        "team": (1.0 - w) * team * np.ones_like(individual),
    }
    return terms, individual


def individual_parts(committed: np.ndarray, config: StagHuntConfig) -> dict[str, np.ndarray]:
    """R_ind (n, 3) of commitments (n, 3) by term (INDIVIDUAL_TERMS), unweighted."""
    committed = np.asarray(committed)
    hunting = committed == STAG
    hunters = hunting.sum(axis=1, keepdims=True)
    caught = hunters >= config.min_hunters
    share = np.where(caught, config.stag_value / np.maximum(hunters, 1), 0.0)
    return {
        "stag_share": np.where(hunting & caught, share, 0.0),
        "lone_hunter": np.where(hunting & ~caught, config.lone_hunter_value, 0.0),
        "berries": np.where(committed == BERRIES, config.berries_value, 0.0),
    }


def sum_terms(terms: dict[str, np.ndarray]) -> np.ndarray:
    """The reward: the terms added in the fixed order of REWARD_TERMS (so sums are exact)."""
    return terms["stag_share"] + terms["lone_hunter"] + terms["berries"] + terms["team"]


def is_success(committed: np.ndarray) -> np.ndarray:
    """(n,) exactly two agents on the stag and one on the berries."""
    return ((committed == STAG).sum(axis=-1) == 2) & ((committed == BERRIES).sum(axis=-1) == 1)


@dataclass
class StagHuntStep(GameStep):
    """One stag hunt control step. The reward is terminal (0 except in the step that ends a
    game); ``terminated``: every agent committed; ``truncated``: the time limit came first;
    ``success``: the game ended with two on the stag and one on the berries."""

    arrived: np.ndarray = None  # type: ignore[assignment]  # (n_envs, 3) committed in this step


@dataclass(frozen=True)
class StagHuntRows:
    """What compiled code needs to play a stag hunt control step in the state rows itself: the
    driver's columns, the rules' state and numbers, and the outputs :attr:`StagHuntBatch.last_step`
    reads (:meth:`StagHuntBatch.compiled_rows`). Every array is the core's own, written in
    place by the kernels (:mod:`altruism_mj.games.stag_hunt.rules`)."""

    state: np.ndarray  # (n, nstate) the simulations' state rows
    reset_row: np.ndarray  # (nstate,) the row of a model-default reset
    xy_columns: np.ndarray  # (3, 2) each robot's x and y slide; + origin: the position
    origin: np.ndarray  # (3, 2)
    yaw_columns: np.ndarray  # (3,) each robot's yaw
    ctrl_columns: np.ndarray  # (3, 3) each robot's x, y and yaw servo commands
    speed: float
    goals: np.ndarray  # (2, 2) the stag's and the berries' positions
    committed: np.ndarray  # (n, 3)
    arrival_step: np.ndarray  # (n, 3)
    steps: np.ndarray  # (n,)
    w: np.ndarray  # (n,) the self-interest weights
    rule_numbers: tuple[int, float, float, int, float, float]  # the rules kernels' numbers
    stepping: np.ndarray  # (n,) bool scratch: the stepping games' mask
    arrived: np.ndarray  # (n, 3) bool: who committed in the last step
    values: np.ndarray  # (N_VALUES, n, 3): row REWARD is last_step.reward
    flags: np.ndarray  # (3, n) bool: terminated, truncated, success


@functools.cache
def _rules() -> ModuleType:
    """The compiled rules (:mod:`altruism_mj.games.stag_hunt.rules`), imported on first use: numba's
    import costs 0.3 s, and an import statement in a method about 0.4 us a call."""
    from altruism_mj.games.stag_hunt import rules

    return rules


class StagHuntBatch(PlanarLockstep):
    """n stag hunts in lockstep: the hunters' commitments and the terminal payoffs.

    ``kernels``: "numba" judges a step's rules in a compiled kernel
    (:mod:`altruism_mj.games.stag_hunt.rules`), "numpy" in the numpy code of :meth:`step` (the
    reference); both give the same numbers bit for bit. A trainer sets it from its learner's
    ``kernels`` setting.
    """

    agents = AGENTS
    kernels = "numba"
    keeps_positions = True  # move() and reset() forget them, the compiled advance keeps them
    n_agents = 3
    obs_size = 6

    def __init__(self, n_envs: int, config: StagHuntConfig, nthread: int = 0):
        super().__init__(n_envs, config, build_model(config), AGENTS, nthread)
        self.goals = config.goals()
        self.committed = np.zeros((n_envs, 3), dtype=np.int64)
        self.arrival_step = np.full((n_envs, 3), -1, dtype=np.int64)
        self._zeros = np.zeros((n_envs, 3))
        self._zeros.flags.writeable = False
        # advance()'s outputs, the rules kernel's (see _judge), made at its first call (the
        # rules module imports numba) and overwritten at each
        self._arrived = np.empty((n_envs, 3), dtype=bool)
        self._values = self._flags = np.empty(0)
        self.last_step: StepOutcome | None = None
        # the compiled advance's scratch: the positions buffer it writes next (the other one
        # is positions_now()'s), the stepping games' mask, the time limit read once
        self._xy_spare = np.empty((n_envs, 3, 2))
        self._stepping_mask = np.empty(n_envs, dtype=bool)
        #: the rules kernels' numbers from the config, in their order (read once: the config's
        #: time limit is a property)
        self._rule_numbers = (
            config.max_steps,
            config.capture_radius**2,
            float(config.stag_value),
            int(config.min_hunters),
            float(config.lone_hunter_value),
            float(config.berries_value),
        )
        # the planar driver and its robots' xy columns, where the compiled advance reads and
        # drives them in the state rows; None: through the driver's own accessors (two
        # attributes, not a tuple: an env's pickled state leaves out what holds the sim)
        driver = self.driver
        self._rows: PlanarDriver | None = None
        self._xy_columns: np.ndarray | None = None
        if isinstance(driver, PlanarDriver):
            self._rows, self._xy_columns = driver, driver.xy_columns

    # named accessors (agent_xy, agent_vel, agent_yaw, time: PlanarLockstep) ------------------
    def observations(self) -> np.ndarray:
        """(n_envs, 6): x, y of nora, jean, ivan: what every agent's high-level policy sees."""
        return self.agent_xy().reshape(self.n_envs, 6)

    # dynamics --------------------------------------------------------------------------------
    def reset(self, ids: np.ndarray, starts: np.ndarray) -> None:
        """Put environments ``ids`` at rest at ``starts`` (len(ids), 3, 2), nobody committed."""
        ids = np.asarray(ids, dtype=np.int64)
        if not len(ids):
            return
        starts = np.asarray(starts, dtype=np.float64).reshape(len(ids), 3, 2)
        self.clear(ids)  # at rest, no control
        self.driver.place(ids, starts)
        self.steps[ids] = 0
        self.committed[ids] = NONE
        self.arrival_step[ids] = -1

    def sample_starts(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """(n, 3, 2) uniform starts on the field, each at least ``start_clearance`` from a goal."""
        size, clearance = self.config.field_size, self.config.start_clearance
        starts = rng.uniform(0.0, size, size=(n, 3, 2))
        while True:  # rejection rounds, not a loop over environments
            near = (np.linalg.norm(starts[..., None, :] - self.goals, axis=-1) < clearance).any(-1)
            if not near.any():
                return starts
            starts[near] = rng.uniform(0.0, size, size=(int(near.sum()), 2))

    def move(self, heading: np.ndarray, moving: np.ndarray, ids: np.ndarray | None = None) -> None:
        """Drive every agent with ``moving`` (n_envs, 3) along ``heading`` for a control period.

        Pure locomotion, no rules: low-level policies are trained with this.
        """
        self.forget_positions()
        if self.kernels == "numba":
            drive(self.driver, heading, moving, self.config.speed)
        else:
            self.driver.apply(np.asarray(heading, dtype=np.float64), self.config.speed * moving)
        self.sim.step(ids)

    def advance(self, heading: np.ndarray, ids: np.ndarray | None = None) -> int:
        """:meth:`step` without building a :class:`StagHuntStep`: its reward, termination and
        success in :attr:`last_step` (the
        :class:`~altruism_mj.compiled_step.CompiledGameStep` seam). Returns how many games
        ended."""
        self._outcome()
        if self.kernels != "numba":
            step = self.step(heading, ids)
            self._values[_rules().REWARD] = step.reward
            self._flags[:] = step.terminated, step.truncated, step.success
        elif self._rows is not None and self._xy_columns is not None:
            return self._advance_rows(self._rows, self._xy_columns, heading, ids)
        else:
            stepping = self._stepping(ids)
            free = self.committed == NONE
            x0 = self.agent_xy()
            self.move(heading, free, ids)
            self._judge(x0, self.agent_xy(), stepping, self._arrived, self._values, self._flags)
        return int(np.count_nonzero(self._flags[:2]))  # terminated, truncated: never both

    def _advance_rows(
        self,
        driver: PlanarDriver,
        xy_columns: np.ndarray,
        heading: np.ndarray,
        ids: np.ndarray | None,
    ) -> int:
        """:meth:`advance`'s compiled step where the driver's rows are the state's: the
        commands, the physics, and the positions after it with the rules in one kernel, which
        keeps them for the next step (:meth:`positions_now`). The same numbers as
        :meth:`step` (``tests/test_fused_hierarchical.py``)."""
        rules, cfg = _rules(), self.config
        x0 = self.positions_now()
        driver.command(np.ascontiguousarray(heading, dtype=np.float64), self.committed == NONE,
                       cfg.speed)  # fmt: skip
        masked = ids is not None and len(ids) != self.n_envs
        self.sim.step(ids if masked else None)
        x1 = self._xy_spare
        ended: int = rules.rules_after_physics(
            self.sim.state,
            xy_columns,
            driver.origin,
            ids if masked else rules.NO_IDS,
            masked,
            self._stepping_mask,
            x0,
            x1,
            self.goals,
            self.committed,
            self.arrival_step,
            self.steps,
            self.w,
            *self._rule_numbers,
            self._arrived,
            self._values,
            self._flags,
        )
        self._xy_spare = x0
        self.keep_positions(x1)
        return ended

    def compiled_rows(self) -> StagHuntRows | None:
        """The core's arrays for a control step played in compiled code that writes the state
        rows itself (the hierarchical trainer's fused step); None where the driver reads and
        drives through its own accessors. Its outputs are :attr:`last_step`'s arrays. The
        arrays are the core's until it is reset or stepped otherwise: ``w`` as set before."""
        driver = self._rows
        columns = None if driver is None else driver.command_columns
        if driver is None or self._xy_columns is None or columns is None:
            return None
        self._outcome()
        self.forget_positions()  # the compiled step reads them itself and keeps none
        return StagHuntRows(
            self.sim.state,
            self._reset_row,
            self._xy_columns,
            driver.origin,
            *columns,
            float(self.config.speed),
            self.goals,
            self.committed,
            self.arrival_step,
            self.steps,
            self.w,
            self._rule_numbers,
            self._stepping_mask,
            self._arrived,
            self._values,
            self._flags,
        )

    def _outcome(self) -> StepOutcome:
        """:attr:`last_step`, its arrays made at the first call (the rules module imports
        numba) and overwritten by each compiled step."""
        if self.last_step is None:
            rules = _rules()
            self._values = np.zeros((rules.N_VALUES, self.n_envs, 3))
            self._flags = np.zeros((3, self.n_envs), dtype=bool)
            self.last_step = StepOutcome(self._values[rules.REWARD], *self._flags)
        return self.last_step

    def _stepping(self, ids: np.ndarray | None) -> np.ndarray | None:
        """The (n_envs,) mask of ``ids``, or None when every game steps (ids sorted, unique)."""
        if ids is None or len(ids) == self.n_envs:
            return None
        stepping = np.zeros(self.n_envs, dtype=bool)
        stepping[ids] = True
        return stepping

    def step(self, heading: np.ndarray, ids: np.ndarray | None = None) -> StagHuntStep:
        """Apply ``heading`` (n_envs, 3) for one control period to ``ids`` (default all).

        Committed agents stay put. Environments outside ``ids`` do not move and get zero reward.
        """
        # Few numpy calls (this runs every control step): np.add.reduce and maximum/minimum
        # are the same arithmetic as .sum and np.clip without their Python wrappers, and the
        # commitment and terminal bookkeeping run only in the steps that need them.
        cfg = self.config
        stepping = self._stepping(ids)
        free = self.committed == NONE
        x0 = self.agent_xy()
        self.move(heading, free, ids)
        x1 = self.agent_xy()
        if self.kernels == "numba":
            return self._compiled_rules(x0, x1, stepping)
        self.steps += 1 if stepping is None else stepping

        # closest approach to each goal along the segment travelled: (n, 3, goal)
        seg = x1 - x0
        rel = self.goals - x0[:, :, None]
        seg_goal = seg[:, :, None]
        length2 = np.add.reduce(seg * seg, axis=-1)[..., None]
        along = np.add.reduce(rel * seg_goal, axis=-1) / np.maximum(length2, 1e-12)
        np.maximum(along, 0.0, out=along)
        np.minimum(along, 1.0, out=along)
        gap = rel - along[..., None] * seg_goal
        reached = np.add.reduce(gap * gap, axis=-1) <= cfg.capture_radius**2
        arrived = np.logical_or.reduce(reached, axis=-1)
        arrived &= free
        if stepping is not None:
            arrived &= stepping[:, None]
        if np.count_nonzero(arrived):
            first = np.where(reached, along, np.inf).argmin(-1)  # the goal reached first
            code = np.where(first == 0, STAG, BERRIES)
            self.committed = np.where(arrived, code, self.committed)
            self.arrival_step = np.where(arrived, self.steps[:, None], self.arrival_step)

        everyone = np.logical_and.reduce(self.committed != NONE, axis=1)
        terminated = everyone if stepping is None else stepping & everyone
        truncated = ~everyone
        truncated &= self.steps >= cfg.max_steps
        if stepping is not None:
            truncated &= stepping
        done = terminated | truncated
        if np.count_nonzero(done):
            terms, individual = terminal_rewards(self.committed, self.w, cfg)
            keep = done[:, None]
            terms = {k: np.where(keep, v, 0.0) for k, v in terms.items()}
            reward = sum_terms(terms)
            individual = np.where(keep, individual, 0.0)
            parts = individual_parts(self.committed, cfg)
            split = {k: np.where(keep, v, 0.0) for k, v in parts.items()}
            success = done & is_success(self.committed)
        else:
            reward = individual = self._zeros
            terms = dict.fromkeys(REWARD_TERMS, self._zeros)
            split = dict.fromkeys(INDIVIDUAL_TERMS, self._zeros)
            success = np.zeros(self.n_envs, dtype=bool)
        return StagHuntStep(
            reward, terms, terminated, truncated, success, individual, split, arrived=arrived
        )

    def _compiled_rules(
        self, x0: np.ndarray, x1: np.ndarray, stepping: np.ndarray | None
    ) -> StagHuntStep:
        """The rules of :meth:`step` after the physics in one kernel, the same numbers."""
        rules, n = _rules(), self.n_envs
        arrived = np.empty((n, 3), dtype=bool)
        values = np.empty((rules.N_VALUES, n, 3))
        flags = np.empty((3, n), dtype=bool)
        self._judge(x0, x1, stepping, arrived, values, flags)
        terms = dict(zip(REWARD_TERMS, values[rules.TERMS], strict=True))
        split = dict(zip(INDIVIDUAL_TERMS, values[rules.SPLIT], strict=True))
        rows = (rules.REWARD, rules.INDIVIDUAL)
        return StagHuntStep.from_kernel(values, flags, rows, terms, split, arrived=arrived)

    def _judge(
        self,
        x0: np.ndarray,
        x1: np.ndarray,
        stepping: np.ndarray | None,
        arrived: np.ndarray,
        values: np.ndarray,
        flags: np.ndarray,
    ) -> None:
        """The rules kernel on a step's positions before and after it, into ``arrived``,
        ``values`` and ``flags`` (:func:`altruism_mj.games.stag_hunt.rules.rules`)."""
        rules = _rules()
        rules.rules(
            x0,
            x1,
            self.goals,
            self.committed,
            self.arrival_step,
            self.steps,
            rules.NO_MASK if stepping is None else stepping,
            stepping is not None,
            self.w,
            *self._rule_numbers,
            arrived,
            values,
            flags,
        )

    def snapshot(self, action: np.ndarray | None) -> dict[str, np.ndarray]:
        """Trace frame: every agent's position and yaw, and the heading it is about to take."""
        heading = np.full((self.n_envs, 3), np.nan) if action is None else np.asarray(action)
        return {"position": self.agent_xy(), "yaw": self.agent_yaw(), "heading": heading}

    def outcome(self) -> dict[str, np.ndarray]:
        """End-of-game facts: each agent's commitment and the control step it committed in."""
        return {"committed": self.committed.copy(), "arrival_step": self.arrival_step.copy()}


# scripted policies ----------------------------------------------------------------------------
def heading_to(goals: np.ndarray, xy: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Straight-line heading (n, 3) from ``xy`` (n, 3, 2) to goal ``targets`` (codes, n x 3)."""
    delta = goals[targets - 1] - xy
    return np.arctan2(delta[..., 1], delta[..., 0])


def follow(config: StagHuntConfig, targets: np.ndarray) -> Policy:
    """A ``policy(env)`` that sends each agent straight to its fixed target (n, 3) codes."""
    goals = config.goals()
    targets = np.asarray(targets, dtype=np.int64)

    def policy(env: StagHuntBatch) -> np.ndarray:
        return heading_to(goals, env.agent_xy(), targets)

    return policy


def nearest_two_hunt(config: StagHuntConfig, starts: np.ndarray) -> np.ndarray:
    """Targets (n, 3): the two agents nearest the stag hunt it, the third takes the berries.

    Ties in distance go to the earlier agent (nora, then jean, then ivan): a stable sort.
    """
    d = np.linalg.norm(np.asarray(starts) - np.asarray(config.stag), axis=-1)
    rank = np.argsort(np.argsort(d, axis=1, kind="stable"), axis=1, kind="stable")
    return np.where(rank < 2, STAG, BERRIES)


def nearest_goal(config: StagHuntConfig, starts: np.ndarray) -> np.ndarray:
    """Targets (n, 3): each agent takes the goal nearest to it (ties go to the stag)."""
    d = np.linalg.norm(np.asarray(starts)[..., None, :] - config.goals(), axis=-1)
    return np.where(d[..., 0] <= d[..., 1], STAG, BERRIES)


def all_stag(config: StagHuntConfig, starts: np.ndarray) -> np.ndarray:
    """Targets (n, 3): everyone hunts the stag, what each agent's R_ind alone recommends."""
    return np.full(np.asarray(starts).shape[:2], STAG)


def all_berries(config: StagHuntConfig, starts: np.ndarray) -> np.ndarray:
    """Targets (n, 3): everyone takes the safe berries."""
    return np.full(np.asarray(starts).shape[:2], BERRIES)


def random_action(rng: np.random.Generator, env: StagHuntBatch) -> np.ndarray:
    """Uniform headings, (n_envs, 3) (tests, bench)."""
    return rng.uniform(-np.pi, np.pi, (env.n_envs, 3))


def scripted(
    choose: Callable[[StagHuntConfig, np.ndarray], np.ndarray],
) -> Callable[[StagHuntConfig], Policy]:
    """A policy factory from a target rule ``choose(config, xy (n, 3, 2)) -> codes (n, 3)``.

    Each game's targets are chosen from where the agents stand when it starts (step 0), then
    followed straight; a fresh policy per call, since it keeps the targets per environment.
    """

    def factory(config: StagHuntConfig) -> Policy:
        goals = config.goals()
        state: dict[str, np.ndarray] = {}

        def policy(env: StagHuntBatch) -> np.ndarray:
            xy = env.agent_xy()
            fresh = env.steps == 0
            if "targets" not in state or len(state["targets"]) != len(xy):
                state["targets"] = choose(config, xy)
            elif np.count_nonzero(fresh):
                state["targets"][fresh] = choose(config, xy[fresh])
            return heading_to(goals, xy, state["targets"])

        return policy

    return factory


SCRIPTED = {
    "nearest_two_hunt": nearest_two_hunt,
    "nearest_goal": nearest_goal,
    "all_stag": all_stag,
    "all_berries": all_berries,
}


# the selfish policy (the altruism counterfactual) ---------------------------------------------
#: An agent slower than this fraction of ``speed`` is at rest: its velocity shows no goal.
AT_REST = 0.1
#: ``steer(xy (n, 3, 2), targets (n, 3) codes) -> heading (n, 3)``: how targets become headings.
Steer = Callable[[np.ndarray, np.ndarray], np.ndarray]


def headed_for(env: StagHuntBatch, first_guess: int = STAG) -> np.ndarray:
    """(n, 3) where each agent is headed (STAG or BERRIES), as another agent can tell.

    Nothing but positions and velocities is used (there is no communication): a committed agent
    is headed for its commitment; a moving one (faster than ``AT_REST * speed``) for the goal it
    approaches fastest (the larger component of its velocity along the bearing to the goal;
    equal components: the stag); one at rest, as every agent is at the first decision, for
    ``first_guess``.
    """
    cfg = env.config
    xy, vel = env.agent_xy(), env.agent_vel()
    bearing = env.goals - xy[:, :, None]  # (n, 3, goal, 2)
    bearing /= np.maximum(np.linalg.norm(bearing, axis=-1, keepdims=True), 1e-12)
    approach = (vel[:, :, None] * bearing).sum(axis=-1)  # (n, 3, goal) m/s towards each goal
    moving_for = np.where(approach[..., 0] >= approach[..., 1], STAG, BERRIES)
    moving = np.hypot(vel[..., 0], vel[..., 1]) > AT_REST * cfg.speed
    guess = np.where(moving, moving_for, first_guess)
    return np.where(env.committed != NONE, env.committed, guess)


def own_payoffs(config: StagHuntConfig, headed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(stag, berries) R_ind (n, 3) each agent would get if the *others* end where ``headed``
    (n, 3) says: the stag shared with the others headed for it (or -2 alone), or the berries."""
    others = (headed == STAG).sum(axis=1, keepdims=True) - (headed == STAG)
    hunters = others + 1
    stag = np.where(
        hunters >= config.min_hunters,
        config.stag_value / hunters,
        config.lone_hunter_value,
    )
    return stag, np.full(headed.shape, float(config.berries_value))


def best_goal(config: StagHuntConfig, headed: np.ndarray, current: np.ndarray) -> np.ndarray:
    """(n, 3) codes: the goal with the higher own payoff given ``headed``; a tie keeps
    ``current`` (the agent's present target)."""
    stag, berries = own_payoffs(config, headed)
    return np.where(stag > berries, STAG, np.where(stag < berries, BERRIES, current))


def best_response(first_guess: int = STAG, steer: Steer | None = None) -> Callable[..., Policy]:
    """The selfish policy: at each decision, the goal with the higher own payoff, given where
    the others are headed.

    It decides when the HLPs do (every ``decision_period``, from t = 0) and only for agents that
    have not committed; between decisions it holds its target. "Where the others are headed" is
    :func:`headed_for`: commitments, else the goal each agent's velocity approaches fastest.
    At the first decision nobody has moved yet, so every other agent is taken to head for
    ``first_guess``, by default the stag: the richer prize, which each agent's payoff alone
    points at before anyone coordinates (and where an untrained HLP, output 0, sends everyone).
    A tie in payoff keeps the agent's target (at the first decision: ``first_guess``). With the
    SPEC's payoffs (10 / k against 4) the best response is the stag exactly when one other agent
    is headed there (5 > 4); with two (10/3 < 4) or none (-2 < 4) it is the berries.

    ``steer`` turns targets into headings (default: straight at the goal; a learned policy's
    counterfactual passes its own low-level policies, so only the choice of goal changes).
    """

    def factory(config: StagHuntConfig) -> Policy:
        goals = config.goals()
        drive = steer or (lambda xy, targets: heading_to(goals, xy, targets))
        state: dict[str, np.ndarray] = {}

        def policy(env: StagHuntBatch) -> np.ndarray:
            xy = env.agent_xy()
            if "targets" not in state or len(state["targets"]) != len(xy):
                state["targets"] = np.full(xy.shape[:2], first_guess, dtype=np.int64)
            deciding = env.steps % config.decision_steps == 0
            if np.count_nonzero(deciding):
                targets = state["targets"]
                targets[env.steps == 0] = first_guess  # a new game: no target yet
                choice = best_goal(config, headed_for(env, first_guess), targets)
                free = env.committed == NONE
                state["targets"] = np.where(deciding[:, None] & free, choice, targets)
            return drive(xy, state["targets"])

        return policy

    return factory
