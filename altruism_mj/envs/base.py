"""What every single-game PettingZoo wrapper shares: agent bookkeeping and offscreen frames.

A wrapper holds a batched core of one environment (the same class the learners use), so the
physics and the rules a PettingZoo user sees are exactly those the FACL trainers see.

Envs pickle and deep-copy (SuperSuit, Ray and every tool that ships an env to a worker by value
need it), although a ``mujoco.batch.Batch`` does not: the pickle holds the config, the core's
array and scalar attributes and the batch's state rows (MuJoCo's integration state, warm start
and time included), and unpickling builds a fresh core and writes them back, so a copy
continues the same episode bit for bit (:func:`core_state`, :func:`restore_core`).
"""

from __future__ import annotations

import copy
import weakref
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from altruism_mj.config import from_mapping
from altruism_mj.contract import GameSpec
from altruism_mj.gl import offscreen_renderer

#: env attributes that are rebuilt on unpickling instead of pickled (a batch, a GL context,
#: and the game spec, whose policies are lambdas); every other attribute is pickled as is
_REBUILT = ("_batch", "_renderer", "_close_at_exit", "spec")


def core_state(core: Any) -> dict[str, Any]:
    """What a batched core is beyond its config: its attributes and the physics state rows.

    Every attribute is kept except the simulation itself and the objects bound to it (a robot
    driver holds ``sim``); those are rebuilt from the config by :func:`restore_core`'s fresh
    core. ``physics`` is ``sim.state`` (n_envs, nstate), the batch's integration state.
    """
    sim = core.sim
    attributes = {
        name: copy.deepcopy(value)
        for name, value in vars(core).items()
        if value is not sim and getattr(value, "sim", None) is not sim
    }
    return {"attributes": attributes, "physics": np.array(sim.state, copy=True)}


def restore_core(core: Any, state: dict[str, Any]) -> None:
    """Write :func:`core_state` into a fresh core built from the same config and ``n_envs``.

    Arrays go back in place where the fresh one is writable and alike (so views and aliases
    the core set up stay live); read-only arrays are the core's constants and stay as built.
    The physics rows go last, over anything the attributes wrote into the simulation.
    """
    for name, value in state["attributes"].items():
        fresh = getattr(core, name, None)
        if isinstance(fresh, np.ndarray) and isinstance(value, np.ndarray):
            if not fresh.flags.writeable:
                continue
            if fresh.shape == value.shape and fresh.dtype == value.dtype:
                fresh[...] = value
                continue
        setattr(core, name, value)
    physics = state["physics"]
    if physics.shape != core.sim.state.shape:
        raise ValueError(
            f"physics state of shape {physics.shape} does not fit this core's "
            f"{core.sim.state.shape}: the model or n_envs differ"
        )
    core.sim.state[...] = physics
    forget = getattr(core, "forget_positions", None)  # positions a step kept: read them anew
    if forget is not None:
        forget()


class BatchOfOneEnv(ParallelEnv):
    """A ParallelEnv over a batched core with ``n_envs = 1``.

    A game's wrapper names its game (``game``: the :class:`~altruism_mj.contract.GameSpec` it
    wraps, which gives the config type, the core, the agents, the test set, the start shape
    and the reward terms), builds its spaces in :meth:`_spaces`, turns the agents' actions
    into the core's in :meth:`batch_action` and writes ``state``. Shared here: construction,
    the spaces, ``reset`` (random, given or test-set starts), ``step`` and its infos (the
    reward terms, which sum exactly to the reward; R_ind as ``individual``; ``success``; and
    what :meth:`_agent_infos` adds), pickling and copying.

    :meth:`batch_action` and :meth:`batch_observations` work on a core of any ``n_envs``:
    this env calls them with its core of one, and
    :class:`~altruism_mj.envs.vector.GameVectorEnv` with its core of N, so both see the same
    actions and observations by construction.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 30}
    game: ClassVar[str]  # the registered GameSpec this env wraps
    _batch: Any
    _renderer: Any  # a mujoco.Renderer once render() ran, else None

    def __init__(
        self,
        render_mode: str | None = None,
        w: float = 0.5,
        camera: str = "angled",
        width: int = 640,
        height: int = 480,
        **config: Any,
    ):
        self._setup_rendering(render_mode, camera, width, height)
        from altruism_mj.games import game_spec

        self.spec: GameSpec[Any] = game_spec(self.game)
        self.env_id = f"{self.spec.name}-v{self.spec.env_version}"
        self.agent_names = tuple(self.spec.agents)
        self.reward_terms = self.spec.reward_terms
        self.config: Any = from_mapping(self.spec.config_type, config, f"{self.env_id} arguments")
        self.possible_agents = list(self.agent_names)
        self.agents: list[str] = []
        self._batch = self.spec.make_core(1, self.config, nthread=1)
        self._batch.w[:] = w
        self._rng = np.random.default_rng()
        self._action_space, self._observation_space, self.state_space = self._spaces()

    def _spaces(self) -> tuple[spaces.Space, spaces.Space, spaces.Box]:
        """(action space, observation space, state space); the same for every agent."""
        raise NotImplementedError

    @classmethod
    def batch_action(cls, core: Any, actions: np.ndarray) -> Any:
        """The core's action for all of ``core``'s games from the agents' actions stacked as
        (n_envs, n_agents, *action shape); the default suits one number per agent (a force,
        a heading) and gives the core (n_envs, n_agents) float64."""
        actions = np.asarray(actions, dtype=np.float64)
        return actions.reshape(actions.shape[0], actions.shape[1])

    @classmethod
    def batch_observations(cls, core: Any) -> np.ndarray:
        """(n_envs, n_agents, obs size): every agent's observation in every game of ``core``."""
        return core.observations()

    def __getstate__(self) -> dict[str, Any]:
        """The env without its batch, renderer and spec; the core's state goes separately."""
        state = {k: v for k, v in self.__dict__.items() if k not in _REBUILT}
        state["_core_state"] = core_state(self._batch)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Rebuild the core from the config, then write its state back (see the module)."""
        from altruism_mj.games import game_spec

        state = dict(state)
        saved = state.pop("_core_state")
        self.__dict__.update(state)
        self.spec = game_spec(self.game)
        self._renderer = None
        self._batch = self.spec.make_core(saved["physics"].shape[0], self.config, nthread=1)
        restore_core(self._batch, saved)

    def observation_space(self, agent: str) -> spaces.Space:
        return self._observation_space

    def action_space(self, agent: str) -> spaces.Space:
        return self._action_space

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        """Options: ``{"starts": array}`` (one game's starts) or ``{"test": k}`` (test game
        k); otherwise starts drawn from the game's start distribution with the seeded stream."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
            self._action_space.seed(seed)
        options = options or {}
        if "starts" in options:
            starts = np.asarray(options["starts"], dtype=np.float64)
        elif "test" in options:
            starts = self.spec.test_starts(self.spec.test_version)[int(options["test"])]
        else:
            starts = self._batch.sample_starts(self._rng, 1)
        self._batch.reset(np.array([0]), starts.reshape(1, *self.spec.start_shape))
        self.agents = list(self.agent_names)
        return self._observations(), {a: {} for a in self.agent_names}

    def _observations(self) -> dict[str, np.ndarray]:
        """Each agent's row of the core's (1, n_agents, obs) observations."""
        obs = self.batch_observations(self._batch)[0]
        return {a: obs[i].copy() for i, a in enumerate(self.agent_names)}

    def _action(self, actions: dict[str, Any]) -> Any:
        """The core's action for one game from the agents' actions: by default each agent's
        first number (a force, a heading), through :meth:`batch_action`."""
        first = [[float(np.asarray(actions[a]).reshape(-1)[0]) for a in self.agent_names]]
        return self.batch_action(self._batch, np.array(first))

    def _agent_infos(self, result: Any) -> list[dict[str, Any]]:
        """Game-specific info entries per agent (none by default)."""
        return [{} for _ in self.agent_names]

    def step(self, actions: dict[str, Any]):
        if not self.agents:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        result = self._batch.step(self._action(actions))
        success = bool(result.success[0])
        extra = self._agent_infos(result)
        rewards, infos = {}, {}
        for i, agent in enumerate(self.agent_names):
            rewards[agent] = float(result.reward[0, i])
            infos[agent] = {
                **{t: float(result.terms[t][0, i]) for t in self.reward_terms},
                "individual": float(result.individual[0, i]),
                "success": success,
                **extra[i],
            }
        terminations, truncations = self._finish(
            bool(result.terminated[0]), bool(result.truncated[0])
        )
        return self._observations(), rewards, terminations, truncations, infos

    def _setup_rendering(
        self, render_mode: str | None, camera: str, width: int, height: int
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self._camera, self._size = camera, (width, height)
        self._renderer = None

    def render(self) -> np.ndarray | None:
        """The current frame as (H, W, 3) uint8, rendered offscreen (OSMesa or EGL)."""
        if self.render_mode is None:
            return None
        import mujoco

        model = self._batch.sim.model
        if self._renderer is None:
            width = min(self._size[0], model.vis.global_.offwidth)
            height = min(self._size[1], model.vis.global_.offheight)
            self._renderer = offscreen_renderer(model, height, width)
            # an env left open is closed at exit, before the GL libraries are torn down
            self._close_at_exit = weakref.finalize(self, self._renderer.close)
        data = self._batch.sim.get_data(0)
        mujoco.mj_forward(model, data)
        self._renderer.update_scene(data, camera=self._camera)
        return self._renderer.render()

    def close(self) -> None:
        if getattr(self, "_renderer", None) is not None:
            self._close_at_exit()  # closes the renderer once
            self._renderer = None

    def _finish(self, terminated: bool, truncated: bool) -> tuple[dict[str, bool], dict[str, bool]]:
        """Termination and truncation dicts; a finished game has no agents left."""
        agents = list(self.possible_agents)
        if terminated or truncated:
            self.agents = []
        return {a: terminated for a in agents}, {a: truncated for a in agents}
