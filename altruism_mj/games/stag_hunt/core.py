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
  agent that never committed gets 0.
- **Terminal reward** ``R_i = w R_ind_i + (1 - w) R_team`` with ``R_team = sum_j R_ind_j``; ``w`` is
  per environment. The ``info`` terms, which sum exactly to the reward, are ``stag_share``,
  ``lone_hunter`` and ``berries`` (each already multiplied by w) and ``team`` ((1 - w) R_team).
- **Success** (the test's pass condition): exactly two agents committed to the stag and one to
  the berries when the episode ends.

Worked examples (w = 0.5): all three on the stag get 0.5 * 10/3 + 0.5 * 10 = 6.6667 each (the
SPEC's "6.665" is the same sum with 10/3 rounded to 3.33); two on the stag and one on the berries
get 9.5, 9.5 and 9.

Default layout: the stag at (50, 10) on the east edge, the berries at (25, 50) on the north edge.
Goals on the edge keep every start on one side of them, which a fuzzy heading policy (a smooth
function of x and y) needs: around a goal inside the field it would have to wrap its heading
through 2 pi somewhere. The farthest point of the field is 64 m from the stag, reached in 16 s at
4 m/s, so either goal can be reached from anywhere within the 30 s episode.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from altruism_mj.config import setting
from altruism_mj.errors import ModelError
from altruism_mj.games.clock import GameClock
from altruism_mj.physics import BatchedSim
from altruism_mj.robots import PLANAR_INTERFACE, planar_robot
from altruism_mj.scene import AGENT_COLORS, build_scene

AGENTS = ("nora", "jean", "ivan")
GOALS = ("stag", "berries")
#: Commitment codes in ``StagHuntBatch.committed``.
NONE, STAG, BERRIES = 0, 1, 2
REWARD_TERMS = ("stag_share", "lone_hunter", "berries", "team")

HeadingPolicy = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class StagHuntConfig(GameClock):
    """Physics, layout and payoffs of the stag hunt. Defaults are the quick scale."""

    timestep: float = setting(0.05, "physics timestep, s", lo=0.0, lo_open=True)
    control_period: float = setting(
        0.5, "seconds a heading is held (a multiple of timestep)", lo=0.0, lo_open=True
    )
    decision_period: float = setting(
        3.0,
        "seconds between high-level decisions (SPEC: 3; a multiple of control_period)",
        lo=0.0,
        lo_open=True,
    )
    max_episode_seconds: float = setting(
        30.0, "episode time limit, s (SPEC: 30)", lo=0.0, lo_open=True
    )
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
        self.check_control_period()
        self.check_decision_period()
        self.check_episode_length()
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
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Terminal rewards (n, 3) and their terms for commitments ``committed`` (n, 3), per-env w."""
    committed = np.asarray(committed)
    w = np.asarray(w, dtype=np.float64).reshape(-1, 1)
    hunting = committed == STAG
    hunters = hunting.sum(axis=1, keepdims=True)
    caught = hunters >= config.min_hunters
    share = np.where(caught, config.stag_value / np.maximum(hunters, 1), 0.0)
    stag_part = np.where(hunting & caught, share, 0.0)
    lone_part = np.where(hunting & ~caught, config.lone_hunter_value, 0.0)
    berries_part = np.where(committed == BERRIES, config.berries_value, 0.0)
    individual = stag_part + lone_part + berries_part
    team = individual.sum(axis=1, keepdims=True)
    terms = {
        "stag_share": w * stag_part,
        "lone_hunter": w * lone_part,
        "berries": w * berries_part,
        "team": (1.0 - w) * team * np.ones_like(individual),
    }
    reward = terms["stag_share"] + terms["lone_hunter"] + terms["berries"] + terms["team"]
    return reward, terms


def is_success(committed: np.ndarray) -> np.ndarray:
    """(n,) exactly two agents on the stag and one on the berries."""
    return ((committed == STAG).sum(axis=-1) == 2) & ((committed == BERRIES).sum(axis=-1) == 1)


@dataclass
class StagHuntStep:
    """What one batched control step returns; arrays are (n_envs, 3) unless noted."""

    reward: np.ndarray  # terminal reward, 0 except in the step that ends an episode
    terms: dict[str, np.ndarray]
    terminated: np.ndarray  # (n_envs,) every agent committed
    truncated: np.ndarray  # (n_envs,) time limit reached with someone uncommitted
    arrived: np.ndarray  # bool: committed in this step
    success: np.ndarray  # (n_envs,) the episode ended with two on the stag and one on berries


class StagHuntBatch:
    """n independent stag hunts stepped in lockstep; each resets on its own.

    ``w`` is per environment, so one batch can hold many GA members.
    """

    agents = AGENTS
    n_agents = 3
    obs_size = 6

    def __init__(self, n_envs: int, config: StagHuntConfig, nthread: int = 0):
        self.config = config
        self.n_envs = n_envs
        model = build_model(config)
        self.sim = BatchedSim(model, n_envs, config.substeps, nthread=nthread)
        _, driver = planar_robot(config.robot)
        self.driver = driver(self.sim, AGENTS)  # point mass or diff drive: the same accessors
        self.goals = config.goals()
        self.w = np.full(n_envs, 0.5)
        self.steps = np.zeros(n_envs, dtype=np.int64)
        self.committed = np.zeros((n_envs, 3), dtype=np.int64)
        self.arrival_step = np.full((n_envs, 3), -1, dtype=np.int64)
        self._zeros = np.zeros((n_envs, 3))
        self._zeros.flags.writeable = False

    # named accessors -------------------------------------------------------------------------
    def agent_xy(self) -> np.ndarray:
        """(n_envs, 3, 2) world x and y of nora, jean and ivan, m."""
        return self.driver.xy()

    def agent_vel(self) -> np.ndarray:
        """(n_envs, 3, 2) world-frame velocity, m/s."""
        return self.driver.velocity()

    def agent_yaw(self) -> np.ndarray:
        """(n_envs, 3) body yaw, rad."""
        return self.driver.yaw()

    def observations(self) -> np.ndarray:
        """(n_envs, 6): x, y of nora, jean, ivan: what every agent's high-level policy sees."""
        return self.agent_xy().reshape(self.n_envs, 6)

    def time(self) -> np.ndarray:
        """(n_envs,) seconds since each environment's episode began."""
        return self.steps * self.config.control_period

    # dynamics --------------------------------------------------------------------------------
    def reset(self, ids: np.ndarray, starts: np.ndarray) -> None:
        """Put environments ``ids`` at rest at ``starts`` (len(ids), 3, 2), nobody committed."""
        ids = np.asarray(ids, dtype=np.int64)
        if not len(ids):
            return
        starts = np.asarray(starts, dtype=np.float64).reshape(len(ids), 3, 2)
        self.sim.reset(ids)
        self.driver.place(ids, starts)
        self.sim.qvel[ids] = 0.0
        self.sim.ctrl[ids] = 0.0
        self.sim.forward(ids)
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
        self.driver.apply(np.asarray(heading, dtype=np.float64), self.config.speed * moving)
        self.sim.step(ids)

    def step(self, heading: np.ndarray, ids: np.ndarray | None = None) -> StagHuntStep:
        """Apply ``heading`` (n_envs, 3) for one control period to ``ids`` (default all).

        Committed agents stay put. Environments outside ``ids`` do not move and get zero reward.
        """
        # Few numpy calls (this runs every control step): np.add.reduce and maximum/minimum
        # are the same arithmetic as .sum and np.clip without their Python wrappers, and the
        # commitment and terminal bookkeeping run only in the steps that need them.
        cfg = self.config
        if ids is None or len(ids) == self.n_envs:  # ids are sorted and unique
            stepping = None
        else:
            stepping = np.zeros(self.n_envs, dtype=bool)
            stepping[ids] = True
        free = self.committed == NONE
        x0 = self.agent_xy()
        self.move(heading, free, ids)
        x1 = self.agent_xy()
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
            reward, terms = terminal_rewards(self.committed, self.w, cfg)
            keep = done[:, None]
            terms = {k: np.where(keep, v, 0.0) for k, v in terms.items()}
            reward = terms["stag_share"] + terms["lone_hunter"] + terms["berries"] + terms["team"]
            success = done & is_success(self.committed)
        else:
            reward = self._zeros
            terms = dict.fromkeys(REWARD_TERMS, self._zeros)
            success = np.zeros(self.n_envs, dtype=bool)
        return StagHuntStep(reward, terms, terminated, truncated, arrived, success)


@dataclass
class StagHuntEpisodes:
    """Outcome of playing a batch of games to the end; traces are (n, T, 3, ...), NaN once over."""

    committed: np.ndarray  # (n, 3) NONE / STAG / BERRIES at the end
    success: np.ndarray  # (n,) two on the stag, one on the berries
    reward: np.ndarray  # (n, 3) terminal rewards
    steps: np.ndarray  # (n,) control steps played
    arrival_step: np.ndarray  # (n, 3) control step of commitment, -1 if never
    time: np.ndarray  # (T,) s, only when recorded
    position: np.ndarray  # (n, T, 3, 2)
    yaw: np.ndarray  # (n, T, 3)


def play(
    config: StagHuntConfig,
    starts: np.ndarray,
    policy: HeadingPolicy,
    w: float | np.ndarray = 0.5,
    record: bool = False,
    nthread: int = 0,
) -> StagHuntEpisodes:
    """Play one game per start (n, 3, 2) with ``policy(xy (n, 3, 2), steps (n,)) -> heading``."""
    starts = np.asarray(starts, dtype=np.float64)
    n = len(starts)
    env = StagHuntBatch(n, config, nthread=nthread)
    env.w = np.broadcast_to(np.asarray(w, dtype=np.float64), (n,)).copy()
    env.reset(np.arange(n), starts)
    active = np.ones(n, dtype=bool)
    success = np.zeros(n, dtype=bool)
    reward = np.zeros((n, 3))
    steps = np.zeros(n, dtype=np.int64)
    xs, yaws = [], []
    for _ in range(config.max_steps):
        heading = policy(env.agent_xy(), env.steps.copy())
        if record:
            xs.append(np.where(active[:, None, None], env.agent_xy(), np.nan))
            yaws.append(np.where(active[:, None], env.agent_yaw(), np.nan))
        ids = np.flatnonzero(active)
        step = env.step(heading, ids)
        steps[ids] += 1
        success |= step.success
        done = step.terminated | step.truncated
        reward[done] = step.reward[done]
        active &= ~done
        if not active.any():
            break
    if record:
        xs.append(np.where(active[:, None, None], env.agent_xy(), np.nan))
        yaws.append(np.where(active[:, None], env.agent_yaw(), np.nan))
        position, yaw = np.stack(xs, axis=1), np.stack(yaws, axis=1)
    else:
        position, yaw = np.empty((n, 0, 3, 2)), np.empty((n, 0, 3))
    clock = np.arange(position.shape[1]) * config.control_period
    return StagHuntEpisodes(
        env.committed.copy(), success, reward, steps, env.arrival_step.copy(), clock, position, yaw
    )


# scripted policies ----------------------------------------------------------------------------
def heading_to(goals: np.ndarray, xy: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Straight-line heading (n, 3) from ``xy`` (n, 3, 2) to goal ``targets`` (codes, n x 3)."""
    delta = goals[targets - 1] - xy
    return np.arctan2(delta[..., 1], delta[..., 0])


def follow(config: StagHuntConfig, targets: np.ndarray) -> HeadingPolicy:
    """A heading policy that sends each agent straight to its fixed target (n, 3) codes."""
    goals = config.goals()
    targets = np.asarray(targets, dtype=np.int64)

    def policy(xy: np.ndarray, steps: np.ndarray) -> np.ndarray:
        return heading_to(goals, xy, targets)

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


SCRIPTED = {
    "nearest_two_hunt": nearest_two_hunt,
    "nearest_goal": nearest_goal,
    "all_stag": all_stag,
    "all_berries": all_berries,
}
