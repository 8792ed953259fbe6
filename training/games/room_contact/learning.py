"""Hierarchical FACL on the contact room (issue 18): the room's learner, one stop/go HLP shared
by the five wheeled robots, over a "go" LLP.

- **HLP**: as the room's (:mod:`training.games.room.learning`): one FACL per run shared by the
  run's five robots; every ``decision_period`` (1 s here) each robot still in the room reads
  its 5 signed distances (4 others nearest first, then the door), 6 MFs each, 7776 rules; a
  positive output stops it, zero or negative lets it go. The room's grid, choice rule, learner
  settings and genes (gamma, w, sigma) are used as they are; only the input ranges are set to
  this game's smaller scale in the configs.
- **LLP "go"**, chosen by ``learner.llp.go``:

  - ``"recorded"`` (the shipped configs): the learned go LLP below as test set v2 records it,
    the weights the set was certified on, the same everywhere. Training it again on another
    machine can give other weights (on a 2-core AMD EPYC VM without AVX-512, 12 of its 36
    weights differ by up to 0.10, with mujoco 4.2.0 and 4.1.0 alike: 2000 episodes of
    contacts amplify last-bit differences of the machine's arithmetic), and a set is
    certified for one LLP, so the benchmark ships the LLP with it.
    :func:`recorded_llps` refuses LLP settings or physics other than those it was trained in.
  - ``"learned"``: the room's FACL go LLP (input (x, y), output a
    heading), trained here with :func:`training.learners.hierarchical.train_llp` on one wheeled
    robot alone in this scene (the other four parked outside, frictional walls and door), to
    pass within ``door_width / 2 - radius`` of the exit point (the room's goal and arrival
    terminal), and cached like the room's. The wheeled robot's heading loop turns the heading
    into wheel commands. Its grid reads x and y on ``learner.llp.x_range`` and ``y_range``.
  - ``"scripted"`` (the built-in default, so run folders written before the learned LLP keep
    their meaning): the game's go path
    :func:`altruism_mj.games.room_contact.core.door_line_heading`; no LLP is trained.

  The selfish counterfactual (:func:`selfish_policy`) always goes along the same go LLP, so
  only the stop/go choice differs from the learner's. Test set v2 is certified on both paths
  (:mod:`training.games.room_contact.certify`), v1 on the scripted path only.
- **Rewards** per step (``rewards_every_step``): time and damage costs every step, the exit
  rewards at the end (:class:`~altruism_mj.games.room_contact.RoomContactBatch`).

The loop is :func:`training.learners.hierarchical_trainer.train_hierarchical`.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field

import numpy as np

from altruism_mj.config import setting
from altruism_mj.contract import Policy
from altruism_mj.errors import ConfigError
from altruism_mj.games.room import go_along
from altruism_mj.games.room.testset import Steer
from altruism_mj.games.room_contact import (
    AGENTS,
    N_ROBOTS,
    RoomContactBatch,
    RoomContactConfig,
    steer,
)
from altruism_mj.games.room_contact.core import fold_x, mirrored, unfold_heading
from altruism_mj.games.room_contact.testset import (
    ROOM_CONTACT_VERSION,
    recorded_certification,
    room_contact_tests,
)
from training.games.room.learning import (
    GENES,
    GO_LLP,
    RoomHyper,
    RoomLearner,
    RoomRollout,
    SoloMover,
    llp_goal,
    make_grid,
    room_llp_defaults,
    shared_greedy_policy,
    shared_hlp_task,
    solo_starts,
)
from training.games.room.learning import LLP_FIELDS as ROOM_LLP_FIELDS
from training.learners import hierarchical, hierarchical_trainer
from training.learners.fuzzy import FuzzyGrid
from training.learners.hierarchical import (
    LLPConfig,
    LLPTask,
    LowLevelPolicies,
    Mover,
    game_llps,
    llp_success,
)
from training.learners.hierarchical_trainer import HierarchicalExperiment, HierarchicalTask

__all__ = [
    "AGENTS", "EXPERIMENT", "GENES", "RoomContactExperiment", "RoomContactRollout", "evaluate",
    "go_steer", "go_success", "greedy_policy", "learning_step", "low_level_policies",
    "recorded_llps", "replay", "selfish_policy", "selfish_steering", "task", "train",
]  # fmt: skip

GO_PATHS = ("scripted", "learned", "recorded")
#: the go paths that steer by a FACL go LLP (the others follow the game's door-line path)
LLP_GO_PATHS = ("learned", "recorded")
#: the game config fields that change the go LLP (with the robot and the start box): the
#: room's and the contact friction
LLP_FIELDS = (*ROOM_LLP_FIELDS, "robot_friction", "wall_friction")


@dataclass(frozen=True)
class ContactLLPConfig(LLPConfig):
    """The room's go-LLP settings, which go path the robots follow, and the LLP's grid."""

    go: str = setting(
        "scripted",
        "the go low-level policy: the FACL LLP learned on the wheeled robot in this scene, as"
        " the test set records it (recorded: the one it was certified on, the same everywhere)"
        " or trained here (learned: the weights can differ between machines), or the game's"
        " door-line path (scripted: test set v1's and older runs')",
        choices=GO_PATHS,
    )
    mirror: bool = setting(
        True,
        "fold the room about the door's axis x = 5 (the scene is symmetric): the LLP learns"
        " the west half, robots east of the axis steer by its mirror image",
    )
    x_range: tuple[float, float] = setting(
        (0.0, 5.0), "x range of the go LLP's MFs, m (folded x with mirror; else e.g. 0 to 10)"
    )
    y_range: tuple[float, float] = setting((0.0, 10.0), "y range of the go LLP's MFs, m")


def contact_llp_defaults() -> ContactLLPConfig:
    """The room's go LLP settings (SPEC 2.3: 6 MFs per input, sigma 0.5, 2000 episodes)."""
    return ContactLLPConfig(**vars(room_llp_defaults()))


@dataclass(frozen=True)
class RoomContactLearner(RoomLearner):
    """The room's shared HLP settings, and the contact room's go LLP."""

    llp: ContactLLPConfig = field(default_factory=contact_llp_defaults)


@dataclass(frozen=True)
class RoomContactExperiment(
    HierarchicalExperiment[RoomContactConfig, RoomContactLearner, RoomHyper],
    test_version=ROOM_CONTACT_VERSION,
):
    """Everything one contact-room experiment needs; read from configs/room_contact/*.toml."""


# the go low-level policy ----------------------------------------------------------------------
def llp_context(game: RoomContactConfig) -> dict:
    """What about the game changes the go LLP: physics, robot (file content), speed, door,
    friction and the start box."""
    start = [list(game.start_x), list(game.start_y), game.start_gap]
    return hierarchical.llp_context(game, LLP_FIELDS, start=start, game="room_contact")


class MirroredMover:
    """A mover seen through the fold about the door's axis: positions folded onto the west
    half (:func:`~altruism_mj.games.room_contact.core.fold_x`), headings mirrored back for
    robots east of it, so that the LLP trainer learns one half from both."""

    def __init__(self, mover: Mover):
        self.mover = mover
        self.n_envs = mover.n_envs

    def reset(self, ids: np.ndarray, starts: np.ndarray) -> None:
        self.mover.reset(ids, starts)

    def agent_xy(self) -> np.ndarray:
        return fold_x(self.mover.agent_xy())

    def move(self, heading: np.ndarray, moving: np.ndarray, ids: np.ndarray | None = None) -> None:
        self.mover.move(unfold_heading(heading, self.mover.agent_xy()), moving, ids)


def solo_mover(exp: RoomContactExperiment, n: int, nthread: int = 0) -> Mover:
    """One wheeled robot alone in each of ``n`` contact rooms (the room's :class:`SoloMover`
    over this game's core), folded when ``learner.llp.mirror``."""
    mover = SoloMover(n, exp.game, nthread=nthread, core=RoomContactBatch)
    return MirroredMover(mover) if exp.learner.llp.mirror else mover


def low_level_policies(exp: RoomContactExperiment) -> LowLevelPolicies:
    """The learned go LLP of this game: the test set's record (``go = "recorded"``), or
    memoised, cached on disk, or trained here: the room's LLP task with a mover over this
    game's core (one wheeled robot, the others parked)."""
    if exp.learner.llp.go == "recorded":
        return recorded_llps(exp)
    game, settings = exp.game, exp.learner.llp
    goal, radius = llp_goal(game.room())

    def llp_task() -> LLPTask:
        return LLPTask(
            names=("go",),
            goals=goal[None],
            radius=radius,
            ranges=[settings.x_range, settings.y_range],
            make_mover=lambda n: solo_mover(exp, n, exp.train.threads),
            sample_starts=solo_starts(game, RoomContactBatch),
            context=llp_context(game),
        )

    return game_llps(game, settings, llp_task)


def llp_provenance(exp: RoomContactExperiment) -> dict[str, dict]:
    """What a test-set file records of how its go LLP was made (besides its table): the LLP
    settings (but the cache folder) and the physics fields that change it, with the robot."""
    return {
        "llp_settings": {k: v for k, v in asdict(exp.learner.llp).items() if k != "cache"},
        "game": {k: getattr(exp.game, k) for k in LLP_FIELDS} | {"robot": exp.game.robot},
    }


def recorded_differences(exp: RoomContactExperiment, certification: dict) -> list[str]:
    """The LLP settings and physics fields of ``exp`` that differ from those the recorded go
    LLP was trained with (``certification``: the test set's record), as ``name=recorded``;
    the go path itself is not compared (it says how the LLP is obtained, not how it was made)."""
    prefixes = {"llp_settings": "learner.llp", "game": "game"}
    differs = []
    for part, ours in llp_provenance(exp).items():
        theirs = certification.get(part, {})
        for key, value in ours.items():
            recorded = theirs.get(key)
            if key != "go" and json.loads(json.dumps(value)) != recorded:
                differs.append(f"{prefixes[part]}.{key}={json.dumps(recorded)}")
    return differs


def recorded_llps(exp: RoomContactExperiment) -> LowLevelPolicies:
    """The go LLP the experiment's test set records (``go = "recorded"``), as the learning
    side's LLPs; a one-line error when the set records none or the experiment's LLP settings
    or physics are not those it was trained with (then its certificate would not apply)."""
    version = exp.test_version
    certification = recorded_certification(version)
    table = certification.get("go_llp")
    where = f"learner.llp.go = 'recorded': room_contact test set v{version}"
    if table is None:
        raise ConfigError(f"{where} records no go LLP; use 'learned' or 'scripted'")
    differs = recorded_differences(exp, certification)
    if differs:
        raise ConfigError(
            f"{where}'s go LLP was trained with {', '.join(differs)}; set those, or"
            " learner.llp.go = 'learned' to train one for these settings"
        )
    grid = FuzzyGrid([(float(a), float(b)) for a, b in table["ranges"]], table["mfs"])
    actor = np.array([table["actor"]], dtype=np.float64)
    return LowLevelPolicies(grid, actor, np.array([float(table["centre"])]), ("go",))


def go_success(exp: RoomContactExperiment, starts: np.ndarray) -> np.ndarray:
    """(n,) whether the greedy learned go LLP takes a lone robot from ``starts`` (n, 2) out
    (past the exit point within the arrival radius, within the game's time limit)."""
    llps = low_level_policies(exp)
    goal, radius = llp_goal(exp.game.room())  # on the axis: folding leaves it where it is
    mover = solo_mover(exp, len(starts))
    reached = llp_success(
        llps, GO_LLP, mover, np.asarray(starts)[:, None], goal, radius, exp.game.max_steps
    )
    return reached[:, 0]


def llp_steer(llps: LowLevelPolicies, mirror: bool) -> Steer:
    """``steer(xy (n, 5, 2)) -> heading (n, 5)`` of the go LLP of ``llps`` (mirrored onto the
    east half when it was learned folded)."""

    def heading(xy: np.ndarray) -> np.ndarray:
        return llps.heading(np.full(xy.shape[:-1], GO_LLP, dtype=np.int64), xy)

    return mirrored(heading) if mirror else heading


def go_steer(exp: RoomContactExperiment) -> Steer:
    """The go path of ``exp``: the learned LLP, or the game's scripted path."""
    if exp.learner.llp.go in LLP_GO_PATHS:
        return llp_steer(low_level_policies(exp), exp.learner.llp.mirror)
    return steer(exp.game)


#: With the scripted go path the shared trainer hands its ``llps`` to the game's ``heading``
#: only, which then ignores it. One placeholder LLP.
NO_LEARNED_LLP = LowLevelPolicies(
    grid=FuzzyGrid([(0.0, 1.0), (0.0, 1.0)], 2),
    actor=np.zeros((1, 4)),
    centre=np.zeros(1),
    names=("go (the game's go path)",),
)


def task(exp: RoomContactExperiment) -> HierarchicalTask:
    """The room's HLP layout (:func:`training.games.room.learning.shared_hlp_task`) on the
    contact room: one HLP per run shared by the five robots, the robots still in the room
    decide, time and damage costs are paid every step; going follows the go LLP."""
    core = RoomContactBatch  # a room-like core (in_room, stop/go)
    grid = make_grid(exp)  # type: ignore[arg-type]  # the room's grid over the same learner
    if exp.learner.llp.go in LLP_GO_PATHS:
        mirror = exp.learner.llp.mirror
        return shared_hlp_task(
            exp,
            core,  # type: ignore[arg-type]
            grid,
            low_level_policies(exp),
            heading=lambda llps, env, go: llp_steer(llps, mirror)(env.agent_xy()),
        )
    go_path = steer(exp.game)
    return shared_hlp_task(
        exp,
        core,  # type: ignore[arg-type]
        grid,
        NO_LEARNED_LLP,
        heading=lambda llps, env, go: go_path(env.agent_xy()),
    )


#: train(exp, genes, seeds, progress=None); actor and critic come back (runs, n_rules)
train = hierarchical_trainer.Trainer(task)


@dataclass
class RoomContactRollout(RoomRollout):
    """Greedy test games of every run: the room's rollout (``passed``: all five out, damage
    under the threshold; ``crash_step`` always -1, nobody crashes, so the room's figures read
    it) plus the team outcomes and the impulse trace."""

    evacuation_time: np.ndarray  # (runs, n_tests) s: the last exit, or the time limit
    damage: np.ndarray  # (runs, n_tests) N s received by all robots together
    robots_out: np.ndarray  # (runs, n_tests)
    impulse: np.ndarray  # (runs, n_tests, T, 5) N s received in the step before the frame


def greedy_policy(
    exp: RoomContactExperiment, actor: np.ndarray, trace: list | None = None
) -> Policy:
    """The noise-free hierarchical ``policy(env)`` of ``actor`` (n_envs, n_rules), one run's
    weights per environment; robots in the room re-decide every ``decision_period``."""
    return shared_greedy_policy(task(exp), actor, go_steer(exp), trace)


def selfish_policy(exp: RoomContactExperiment, n_envs: int) -> Policy:
    """The selfish counterpart of :func:`greedy_policy`: always go, along the same go LLP (with
    the scripted path this is the game's ``all_go``)."""
    return go_along(go_steer(exp))


def selfish_steering(exp: RoomContactExperiment) -> str:
    """The go path :func:`selfish_policy` keeps, in words: it follows ``learner.llp.go``."""
    go = exp.learner.llp.go
    if go == "recorded":
        return f"the learned go LLP test set v{exp.test_version} records"
    return "the learned go LLP" if go == "learned" else "the scripted go path"


def evaluate(
    exp: RoomContactExperiment,
    actor: np.ndarray,
    record: bool = False,
    tests: np.ndarray | None = None,
) -> RoomContactRollout:
    """Play every test game greedily for every run in ``actor`` (runs, n_rules)."""
    starts = room_contact_tests(exp.test_version) if tests is None else np.asarray(tests, float)
    actor = np.asarray(actor, dtype=np.float64).reshape(-1, make_grid(exp).n_rules)  # type: ignore[arg-type]
    runs, n_tests = actor.shape[0], len(starts)
    played, output = hierarchical_trainer.play_greedy(
        exp, RoomContactBatch, greedy_policy, actor, starts, record
    )
    n_steps, n = len(played.time), runs * n_tests
    go = played.trace.get("go", np.empty((n, 0, N_ROBOTS)))
    output = np.where(np.isnan(go), np.nan, output)
    shape = (runs, n_tests)

    def per_robot(name: str, *tail: int) -> np.ndarray:
        empty = np.empty((n, 0, N_ROBOTS, *tail))
        return played.trace.get(name, empty).reshape(*shape, n_steps, N_ROBOTS, *tail)

    outcome = played.outcome
    return RoomContactRollout(
        passed=played.success.reshape(shape),
        evacuation_time=outcome["evacuation_time"].reshape(shape),
        damage=outcome["damage"].reshape(shape),
        robots_out=outcome["robots_out"].reshape(shape),
        exit_rank=outcome["exit_rank"].reshape(*shape, N_ROBOTS),
        crash_step=np.full((*shape, N_ROBOTS), -1, dtype=np.int64),
        reward=played.returns.reshape(*shape, N_ROBOTS),
        steps=played.steps.reshape(shape),
        time=played.time,
        position=per_robot("position", 2),
        yaw=per_robot("yaw"),
        go=go.reshape(*shape, n_steps, N_ROBOTS),
        impulse=per_robot("impulse"),
        hlp_output=output.reshape(*shape, -1, N_ROBOTS),
        actor_mean=actor.mean(axis=-1, keepdims=True),
    )


def replay(exp: RoomContactExperiment, rollout: RoomContactRollout, test: int, run: int = 0):
    """The model and per-step qpos of one recorded test game, for rendering (robots that
    exited are shown at their parking spots north of the door)."""
    return hierarchical_trainer.replay(RoomContactBatch(1, exp.game), rollout, test, run)


#: the experiment type of this game (``GameLearning.from_module`` reads it)
EXPERIMENT = RoomContactExperiment


def learning_step(exp: RoomContactExperiment) -> float:
    """Seconds between two learning steps of the HLP: one decision period."""
    return exp.game.decision_period
