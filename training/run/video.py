"""Labelled videos of a run's test games: the learned policy, and beside it the selfish
counterfactual of the altruism measures, from the same start and on one clock.

Both panels are one batched :func:`altruism_mj.play.play` with ``record=True``: environment 0
plays the greedy learned policy (``GameLearning.greedy``), environment 1 the same policy with
the chosen agents' actions replaced by the selfish counterpart (``GameLearning.selfish``, else
the game's scripted ``GameSpec.selfish``) through :func:`altruism_mj.contract.mix`, exactly as
:func:`training.games.measure_altruism` builds its counterfactuals; with one agent chosen the
second panel is that agent's counterfactual in the measures. Each game is turned into qpos by
the game's own ``GameLearning.replay`` and captioned by :mod:`altruism_mj.captions`.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from altruism_mj.captions import Played, captions_of, generic
from altruism_mj.contract import GameSpec, Policy, mix
from altruism_mj.errors import ConfigError, RunFolderError
from altruism_mj.play import play
from altruism_mj.video import (
    FOLLOW,
    Panel,
    Written,
    cameras,
    check_camera,
    frames,
    mp4_writer,
    video_clock,
    write,
)
from training.games import GameLearning
from training.run.folder import RunFolder
from training.run.report import check_test

COMPARE = ("selfish",)


@dataclass
class Options:
    """How a test game is rendered (the ``render`` command's options)."""

    size: tuple[int, int] = (1280, 720)
    fps: int = 30
    camera: str | None = None  # None: the game's default (captions), else a scene camera/follow
    hud: bool = True
    trails: bool = False
    compare: str | None = None  # "selfish": the counterfactual beside the learned policy
    agent: str | None = None  # the one agent made selfish (None: all of them)
    gif: Path | None = None
    gif_width: int = 480
    gif_fps: int = 10
    strip: Path | None = None
    hold: float = 1.5  # seconds on the last frame, with the verdict
    speed: float = 1.0  # game seconds per video second (a time-lapse for long games)
    learned: Path | None = None  # with compare: also the learned panel alone, as this MP4


def shown_by_default(passed: list[bool], block: dict[str, Any] | None) -> int:
    """The test game ``render`` shows without ``--test``: the first passed game with an
    altruist (in the run's altruism block), else the first passed, else 0."""
    for record in (block or {}).get("games", []):
        if record.get("passed") and record.get("altruists"):
            return int(record["test"])
    return next((t for t, ok in enumerate(passed) if ok), 0)


def typical_run(records: list[dict[str, Any]]) -> int:
    """The run of a repeat study whose fitness is nearest the median (the first such): what a
    video of "the found genes" should show, rather than the luckiest run."""
    fitness = np.array([r["fitness"] for r in records])
    return int(records[int(np.argmin(np.abs(fitness - np.median(fitness))))]["run"])


def study_run(folder: RunFolder, requested: int | None) -> tuple[np.ndarray, int, list, dict]:
    """A repeat study's actor of the asked run (default: :func:`typical_run`), from the runs
    it has finished, with that run's passed games and altruism block (what picks the test
    game ``render`` shows by default)."""
    records = {int(r["run"]): r for r in folder.records()}
    if not records:
        raise RunFolderError(f"{folder.path}: the repeat study has no finished run yet")
    run = typical_run(list(records.values())) if requested is None else requested
    if run not in records:
        raise RunFolderError(
            f"--run {run}: the study has finished runs {min(records)}..{max(records)} "
            f"({len(records)} of them), not this one"
        )
    record = records[run]
    return folder.run_actor(run), run, record.get("passed", []), record.get("altruism") or {}


def _selfish(game: GameLearning, spec: GameSpec[Any], exp: Any, n: int) -> Policy:
    """The selfish counterpart the altruism measures use (:func:`measure_altruism`)."""
    if game.selfish is not None:
        return game.selfish(exp, n)
    if spec.selfish is None:
        raise ConfigError(f"game '{spec.name}' names no selfish policy to compare with")
    return spec.policy(spec.selfish, exp.game)


def _ended(episodes: Any, end: dict[str, np.ndarray], env: int) -> Played:
    """One environment's game with its end state appended: ``play`` records each frame before
    a step, so the state after the last step is read from the core when play returns."""
    steps = int(episodes.steps[env])
    trace = {}
    for name, values in episodes.trace.items():
        rows = np.array(values[env][: steps + 1], dtype=np.float64)
        if len(rows) < steps + 1:
            rows = np.concatenate([rows, np.full((steps + 1 - len(rows), *rows.shape[1:]), np.nan)])
        rows[steps] = end[name][env]
        trace[name] = rows
    played = Played.of(episodes, env)
    played.trace = trace
    played.time = np.asarray(episodes.time)[: steps + 1]
    if len(played.time) < steps + 1:
        dt = float(episodes.time[1] - episodes.time[0]) if len(episodes.time) > 1 else 0.0
        played.time = np.arange(steps + 1) * dt
    return played


def play_test(
    game: GameLearning,
    exp: Any,
    actor: np.ndarray,
    test: int,
    compare: str | None = None,
    agent: str | None = None,
    w: float | None = None,
) -> tuple[list[Played], list[str]]:
    """Play test game ``test`` with one run's ``actor``; with ``compare`` also its selfish
    counterfactual, in the same batch. Returns the games and each one's title line."""
    spec = game.game_spec()
    if spec is None or game.greedy is None:
        raise RunFolderError(
            f"game '{game.name}' declares no greedy policy or benchmark spec, so its test "
            "games cannot be replayed for a labelled video"
        )
    starts = spec.test_starts(exp.test_version)
    check_test(test, len(starts))
    agents = tuple(spec.agents)
    if agent is not None and agent not in agents:
        raise ConfigError(f"--agent '{agent}' is not an agent of {spec.name} ({', '.join(agents)})")
    if compare is not None and compare not in COMPARE:
        raise ConfigError(f"--compare '{compare}' is not one of: {', '.join(COMPARE)}")
    n = 2 if compare else 1
    learned = game.greedy(exp, np.repeat(np.asarray(actor)[None], n, axis=0))
    titles = ["Learned policy"]
    policy: Policy = learned
    if compare:
        selfish = _selfish(game, spec, exp, n)
        mask = np.zeros((n, len(agents)), dtype=bool)
        mask[1] = [agent is None or a == agent for a in agents]
        who = "every agent" if agent is None else f"{agent} only"
        titles.append(f"Selfish counterfactual: {who}")

        def policy(env: Any) -> Any:
            return mix(learned(env), selfish(env), mask)

    holder: dict[str, Any] = {}

    def core(n_envs: int, config: Any, nthread: int = 0) -> Any:
        holder["env"] = spec.make_core(n_envs, config, nthread=nthread)
        return holder["env"]

    weight = getattr(exp.hyper, "w", 0.5) if w is None else w
    episodes = play(
        core, exp.game, starts[[test] * n], policy, w=weight, record=True,
        nthread=exp.train.threads,
    )  # fmt: skip
    end = holder["env"].snapshot(None)
    games = [_ended(episodes, end, e) for e in range(n)]
    for played in games:
        for name, extra in (game.video_traces or {}).items():
            played.trace[name] = extra(exp, played)
    return games, titles


def panels(
    game: GameLearning,
    exp: Any,
    games: Sequence[Played],
    titles: Sequence[str],
    test: int,
    run: int,
    agent: str | None = None,
) -> list[Panel]:
    """Each played game as a panel: qpos from the game's replay, captions from its traces."""
    if game.replay is None:
        raise RunFolderError(f"game '{game.name}' cannot be rendered (it has no replay)")
    spec = game.game_spec()
    agents = tuple(spec.agents if spec is not None else game.agents)
    style = captions_of(spec)
    out = []
    for i, (played, title) in enumerate(zip(games, titles, strict=True)):
        recorded = SimpleNamespace(
            time=played.time,
            passed=np.array([[played.success]]),
            steps=np.array([[played.steps]]),
            **{k: v[None, None] for k, v in played.trace.items()},
        )
        model, times, qpos = game.replay(exp, recorded, 0)
        caption = style.caption(played, exp.game, model, agents)
        if i == 0:
            subtitle = f"{game.name}, test {test}, run {run}"
        else:
            who = "all agents" if agent is None else agent
            subtitle = f"{who}: {game.selfish_name(exp)}"
        out.append(
            Panel(
                model=model,
                times=np.asarray(times, dtype=np.float64),
                qpos=qpos,
                agents=agents,
                caption=caption,
                title=title,
                subtitle=subtitle,
                framing=style.framing,
                tags_show_state=style.tags_show_state,
                show_contacts=style.show_contacts,
            )
        )
    return out


def _evaluated_panel(game: GameLearning, exp: Any, actor: np.ndarray, test: int, run: int) -> Panel:
    """A game that declares no greedy policy: its own ``evaluate`` and ``replay``, captioned
    with names, the clock and the verdict only."""
    assert game.replay is not None
    rollout = game.evaluate(exp, np.asarray(actor)[None], record=True)
    check_test(test, rollout.passed.shape[1])
    model, times, qpos = game.replay(exp, rollout, test)
    spec = game.game_spec()
    agents = tuple(spec.agents if spec is not None else game.agents)
    played = Played(
        time=np.asarray(times, dtype=np.float64),
        trace={},
        outcome={},
        success=bool(rollout.passed[0, test]),
        individual=np.full(len(agents), np.nan),
        steps=len(times) - 1,
    )
    return Panel(
        model=model,
        times=played.time,
        qpos=qpos,
        agents=agents,
        caption=generic(played, exp.game, model, agents),
        title="Learned policy",
        subtitle=f"{game.name}, test {test}, run {run}",
    )


def _tee(
    stream: Iterator[np.ndarray], path: Path, width: int, count: int, fps: int
) -> Iterator[np.ndarray]:
    """Pass ``stream`` on, writing the first ``count`` frames' left ``width`` pixels (the
    learned panel) to their own MP4 on the way: the learned policy alone, on its own clock,
    without rendering it twice."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    writer = mp4_writer(tmp, fps)
    done = False
    try:
        for k, frame in enumerate(stream):
            if k < count:
                writer.append_data(np.ascontiguousarray(frame[:, :width]))
            yield frame
        done = True
    finally:
        writer.close()
        if done:
            tmp.replace(path)
        else:
            tmp.unlink(missing_ok=True)


def default_camera(game: GameLearning) -> str:
    """The game's default camera (captions), or ``angled``."""
    spec = game.game_spec()
    return captions_of(spec).camera


def render_test(
    game: GameLearning,
    exp: Any,
    actor: np.ndarray,
    test: int,
    out: Path,
    options: Options,
    run: int = 0,
) -> Written:
    """Play, caption and render test game ``test`` of one run into ``out`` (MP4), and the GIF
    and key-frame strip the options ask for."""
    if game.replay is None:
        raise RunFolderError(f"game '{game.name}' cannot be rendered (it has no replay)")
    spec = game.game_spec()
    if options.compare is None and (spec is None or game.greedy is None):
        laid = [_evaluated_panel(game, exp, actor, test, run)]
    else:
        games, titles = play_test(game, exp, actor, test, options.compare, options.agent)
        laid = panels(game, exp, games, titles, test, run, options.agent)
    camera = options.camera or default_camera(game)
    if camera not in cameras(laid[0].model):
        if options.camera is None:
            camera = "angled" if "angled" in cameras(laid[0].model) else FOLLOW
        check_camera(laid[0].model, camera)
    end = max(p.end for p in laid)
    speed = options.speed
    # key frames: the start, two moments of play and the verdict (video seconds)
    strip_times = (0.0, end / 3 / speed, 2 * end / 3 / speed, end / speed + options.hold / 2)
    stream = frames(
        laid, options.size, options.fps, camera, options.hud, options.trails, options.hold,
        speed=speed,
    )  # fmt: skip
    if options.learned is not None and len(laid) > 1:
        alone = len(video_clock(laid[:1], options.fps, options.hold, speed))
        stream = _tee(stream, options.learned, options.size[0], alone, options.fps)
    return write(
        stream,
        out,
        options.fps,
        gif=options.gif,
        gif_width=options.gif_width,
        gif_fps=options.gif_fps,
        strip=options.strip,
        strip_times=strip_times if options.strip else (),
    )
