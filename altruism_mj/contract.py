"""The game contract: what every game declares, and the batched core every learner steps.

A game is one :class:`GameSpec` (its name, config type, batched core, test set, scripted
policies, PettingZoo env and bench scene) registered in :mod:`altruism_mj.games`, built-in games
through the same entry-point group (``altruism_mj.games``) that an outside package uses. The
learners, the GA, the altruism measures and the CLI only talk to this contract, so a fourth game
is one package that fills it in.

The batched core (:class:`BatchedGame`) holds ``n_envs`` independent games in lockstep on one
``mujoco.batch.Batch``. A *policy* is one convention for every game and every caller:
``policy(env) -> action``, called once per control step with the core itself, returning what
``env.step(action, ids)`` takes; actions carry the agent axis second, ``(n_envs, n_agents, ...)``,
so that one agent's part can be swapped for another policy's (:func:`mix`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import (
    TYPE_CHECKING,
    Any,
    Generic,
    NamedTuple,
    Protocol,
    Self,
    TypeVar,
    runtime_checkable,
)

import numpy as np

if TYPE_CHECKING:
    import mujoco

    from altruism_mj.bench_scene import BenchScene
    from altruism_mj.physics import BatchedSim


@dataclass
class GameStep:
    """What one batched control step returns; per-agent arrays are ``(n_envs, n_agents)``.

    ``terms`` add up to ``reward`` exactly, in the game's documented order. ``individual`` is
    each agent's own reward R_ind in this step (no team mixing, no ``w``): the quantity the
    altruism measures compare between the actual and the selfish counterfactual games.
    ``individual_terms`` splits it by reward term (the game's ``GameSpec.individual_terms``,
    whose sum in that order is ``individual`` exactly), so that a cost or a benefit can be
    told apart by where it came from (a hallway's terminal reward against its progress).
    """

    reward: np.ndarray
    terms: dict[str, np.ndarray]
    terminated: np.ndarray  # (n_envs,) the game reached its end state
    truncated: np.ndarray  # (n_envs,) the time limit ended it first
    success: np.ndarray  # (n_envs,) it ended in the game's good outcome (the test's pass)
    individual: np.ndarray  # (n_envs, n_agents) R_ind earned in this step
    individual_terms: dict[str, np.ndarray] = field(default_factory=dict)  # R_ind by term

    @classmethod
    def from_kernel(
        cls,
        values: np.ndarray,
        flags: np.ndarray,
        rows: tuple[int, int],
        terms: dict[str, np.ndarray],
        individual_terms: dict[str, np.ndarray],
        **extra: Any,
    ) -> Self:
        """A step from a compiled rules kernel's outputs: ``values[rows[0]]`` the reward and
        ``values[rows[1]]`` R_ind (``values`` (rows, n_envs, n_agents)), ``flags`` (3, n_envs)
        terminated, truncated and success; ``extra``: the game's own fields."""
        terminated, truncated, success = flags
        reward, individual = rows
        return cls(
            values[reward], terms, terminated, truncated, success, values[individual],
            individual_terms, **extra,
        )  # fmt: skip


@runtime_checkable
class BatchedGame(Protocol):
    """n independent games in lockstep; each environment resets on its own.

    ``w`` (n_envs,) is the self-interest weight of the terminal rewards, per environment, so one
    batch can hold many GA members. ``steps`` (n_envs,) counts each environment's control steps
    since its reset.
    """

    w: np.ndarray
    steps: np.ndarray

    @property
    def agents(self) -> Sequence[str]:
        """The agents' names, in the order of the agent axis."""
        ...

    @property
    def n_envs(self) -> int: ...

    @property
    def sim(self) -> BatchedSim:
        """The MuJoCo batch: ``sim.model``, ``sim.qpos`` ... (rendering and replays read it)."""
        ...

    def reset(self, ids: np.ndarray, starts: np.ndarray) -> None:
        """Put environments ``ids`` at rest at ``starts`` (len(ids), *start_shape)."""
        ...

    def sample_starts(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """(n, *start_shape) training starts from the game's start distribution."""
        ...

    def observations(self) -> np.ndarray:
        """(n_envs, n_agents, obs_size): what each agent sees."""
        ...

    def step(self, action: Any, ids: np.ndarray | None = None) -> GameStep:
        """One control step for ``ids`` (default all); the others stand still with reward 0."""
        ...

    def snapshot(self, action: Any | None) -> dict[str, np.ndarray]:
        """Per-environment arrays to record this control step (``action`` None: the last frame).

        Keys are the game's trace names (``position``, ``yaw``, ...), values ``(n_envs, ...)``
        float arrays; NaN where a value does not apply (a robot that left the game).
        """
        ...

    def outcome(self) -> dict[str, np.ndarray]:
        """Per-environment end-of-game facts (commitments, exit ranks, crash steps, ...)."""
        ...


#: ``policy(env) -> action`` for ``env.step(action, ids)``; called once per control step.
Policy = Callable[[Any], Any]
#: ``factory(config) -> Policy``: a fresh policy (scripted policies may keep per-env state).
PolicyFactory = Callable[[Any], Policy]

C = TypeVar("C")


class PlanarAction(NamedTuple):
    """The action of a planar game whose agents can also stand still: heading and go, (n, A)."""

    heading: np.ndarray
    go: np.ndarray


def lazy(target: str) -> Callable[..., Any]:
    """``"package.module:name"`` as a callable that imports its module on first call, so a
    spec can name its env and bench scene without importing PettingZoo or bench code."""
    module, _, name = target.partition(":")

    def call(*args: Any, **kwargs: Any) -> Any:
        from importlib import import_module

        return getattr(import_module(module), name)(*args, **kwargs)

    call.__qualname__ = call.__name__ = name
    return call


def mix(action: Any, other: Any, use_other: np.ndarray) -> Any:
    """``action`` with the agents where ``use_other`` (n_envs, n_agents) taken from ``other``.

    Works on plain arrays ``(n_envs, n_agents, ...)`` and on (named) tuples of them.
    """
    if isinstance(action, tuple):
        parts = [mix(a, o, use_other) for a, o in zip(action, other, strict=True)]
        return type(action)(*parts) if hasattr(action, "_fields") else tuple(parts)
    action = np.asarray(action)
    mask = use_other.reshape(use_other.shape + (1,) * (action.ndim - use_other.ndim))
    return np.where(mask, np.asarray(other), action)


@dataclass(frozen=True)
class GameSpec(Generic[C]):
    """Everything the benchmark declares about one game.

    ``policies`` are scripted policy factories by name; ``selfish`` names the one that serves
    each agent's R_ind alone (the altruism measures' counterfactual, :mod:`altruism_mj.altruism`)
    and ``altruist`` a script that passes every test game. ``test_starts(version)`` loads a
    shipped test set.
    """

    name: str
    description: str
    agents: tuple[str, ...]
    config_type: type[C]
    core: Callable[..., BatchedGame]  # (n_envs, config, nthread=0) -> the batched core
    build_model: Callable[[C], mujoco.MjModel]
    test_starts: Callable[[int], np.ndarray]
    test_version: int
    start_shape: tuple[int, ...]  # one game's starts, e.g. (n_agents, 2)
    policies: Mapping[str, PolicyFactory] = field(default_factory=dict)
    selfish: str | None = None
    altruist: str | None = None
    individual_reward: str = ""  # what R_ind is, in words (the spec sheet's definition)
    env: Callable[..., Any] | None = None  # (**kwargs) -> PettingZoo ParallelEnv
    env_version: int = 0
    bench_scene: Callable[[C], BenchScene] | None = None
    reward_terms: tuple[str, ...] = ()  # the order in which the terms add up to the reward
    #: the order in which ``GameStep.individual_terms`` add up to R_ind (empty: not split)
    individual_terms: tuple[str, ...] = ()
    #: ``random_action(rng, env) -> action``: uniform over the action space (tests, bench)
    random_action: Callable[[np.random.Generator, Any], Any] | None = None
    #: re-runs the documented procedure of the current test set (a test compares the file)
    generate_tests: Callable[[], Any] | None = None
    #: ``captions() -> altruism_mj.captions.GameCaptions``: what the video HUD says of a played
    #: game (agents' states, landmarks, verdict) and its camera; None: names, clock, verdict
    captions: Callable[[], Any] | None = None

    @classmethod
    def from_package(
        cls,
        package: str,
        *,
        description: str,
        config_type: type[C],
        core: Callable[..., BatchedGame],
        start_shape: tuple[int, ...],
        policies: Mapping[str, PolicyFactory],
        selfish: str,
        altruist: str,
        individual_reward: str,
        **fields: Any,
    ) -> GameSpec[C]:
        """The spec of a game package laid out by the convention, so the package declares only
        what is its own (the arguments) and the rest is found by name:

        - ``<package>.core``: ``AGENTS``, ``REWARD_TERMS``, ``INDIVIDUAL_TERMS``, ``build_model``
          and ``random_action(rng, env)``;
        - ``<package>.testset``: ``<name>_tests(version)``, ``<NAME>_VERSION`` and
          ``generate_<name>()``, ``<name>`` being the game's name (the package's last part
          unless ``name=`` is given);
        - where the module exists, loaded only when first used: ``<package>.env:<Name>Env``
          (PettingZoo), ``<package>.bench_scene:bench_scene`` and
          ``<package>.captions:captions``.

        ``fields`` override what is found (``name``, say). A missing name is a one-line error
        naming the module and what it lacks.
        """
        from importlib import import_module
        from importlib.util import find_spec

        name = fields.pop("name", package.rpartition(".")[2])
        rules, tests = import_module(f"{package}.core"), import_module(f"{package}.testset")

        def find(module: Any, attribute: str) -> Any:
            if not hasattr(module, attribute):
                raise ImportError(f"game '{name}': {module.__name__} defines no '{attribute}'")
            return getattr(module, attribute)

        def optional(module: str, attribute: str) -> Callable[..., Any] | None:
            target = f"{package}.{module}"
            return lazy(f"{target}:{attribute}") if find_spec(target) is not None else None

        camel = "".join(part.title() for part in name.split("_"))
        found: dict[str, Any] = {
            "agents": tuple(find(rules, "AGENTS")),
            "reward_terms": tuple(find(rules, "REWARD_TERMS")),
            "individual_terms": tuple(find(rules, "INDIVIDUAL_TERMS")),
            "build_model": find(rules, "build_model"),
            "random_action": find(rules, "random_action"),
            "test_starts": find(tests, f"{name}_tests"),
            "test_version": find(tests, f"{name.upper()}_VERSION"),
            "generate_tests": find(tests, f"generate_{name}"),
            "env": optional("env", f"{camel}Env"),
            "bench_scene": optional("bench_scene", "bench_scene"),
            "captions": optional("captions", "captions"),
        }
        return cls(
            name=name,
            description=description,
            config_type=config_type,
            core=core,
            start_shape=start_shape,
            policies=policies,
            selfish=selfish,
            altruist=altruist,
            individual_reward=individual_reward,
            **{**found, **fields},
        )

    def make_core(self, n_envs: int, config: C, nthread: int = 0) -> BatchedGame:
        return self.core(n_envs, config, nthread=nthread)

    def policy(self, name: str, config: C) -> Policy:
        """A fresh scripted policy by name; a one-line error names the ones that exist."""
        from altruism_mj.errors import ConfigError

        if name not in self.policies:
            raise ConfigError(
                f"game '{self.name}' has no scripted policy '{name}' "
                f"(has: {', '.join(sorted(self.policies))})"
            )
        return self.policies[name](config)
