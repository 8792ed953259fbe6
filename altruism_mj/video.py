"""Labelled videos of played games: panels side by side on one clock, MP4, GIF and key frames.

A :class:`Panel` is one recorded game (its model and per-frame qpos, from a replay) with its
captions (:mod:`altruism_mj.captions`). :func:`frames` renders one or more panels from the same
clock, frame by frame (a 30 s game at 1280 x 720 would need gigabytes held at once), with the
HUD of :mod:`altruism_mj.hud` drawn on each; :func:`write` streams them into the MP4 (H.264,
yuv420p, so that browsers and slide software play it), and optionally a small GIF and a PNG
strip of key frames, in one pass.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from altruism_mj.captions import Caption, Framing
from altruism_mj.errors import AltruismError
from altruism_mj.gl import offscreen_renderer
from altruism_mj.hud import FAIL, INK, PASS, WHITE, AgentHUD, FrameHUD, Mark, View, draw
from altruism_mj.scene import AGENT_COLORS

#: colours a GIF's palette holds exactly: the agents' and the HUD's text and verdicts
GIF_COLOURS = [
    *(tuple(round(255 * c) for c in colour[:3]) for colour in AGENT_COLORS),
    WHITE,
    INK,
    PASS,
    FAIL,
]
SEAM = (200, 200, 200)
FOLLOW = "follow"  # a free camera that tracks the agents, frame by frame
FRAME = "frame"  # a fixed free camera that frames the whole game (agents and landmarks)
#: a single frame's longest side, and the smallest, in pixels
MAX_SIDE, MIN_SIDE = 3840, 64


def parse_size(text: str) -> tuple[int, int]:
    """``"1280x720"`` as (1280, 720); one clear line for anything else."""
    match = re.fullmatch(r"\s*(\d+)\s*[xX×]\s*(\d+)\s*", text or "")
    if not match:
        raise AltruismError(f"--size '{text}' is not WIDTHxHEIGHT, e.g. 1280x720")
    width, height = int(match[1]), int(match[2])
    check_size(width, height)
    return width, height


def check_size(width: int, height: int) -> None:
    """H.264 in yuv420p needs even sides; keep them within what one renderer can hold."""
    for name, value in (("width", width), ("height", height)):
        if not MIN_SIDE <= value <= MAX_SIDE:
            raise AltruismError(f"video {name} {value} is out of range ({MIN_SIDE}..{MAX_SIDE})")
        if value % 2:
            raise AltruismError(f"video {name} {value} must be even (H.264 in yuv420p)")


def cameras(model: mujoco.MjModel) -> list[str]:
    """The cameras a game can be rendered from: the scene's own, ``follow`` and ``frame``."""
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(model.ncam)]
    return [*names, FOLLOW, FRAME]


def check_camera(model: mujoco.MjModel, camera: str) -> None:
    if camera not in cameras(model):
        raise AltruismError(f"unknown camera '{camera}' (available: {', '.join(cameras(model))})")


@dataclass
class Panel:
    """One recorded game to render, with what its HUD says.

    ``times`` (T,) and ``qpos`` (T, nq) are the recorded frames (a game's replay);
    ``caption.states`` has one row per recorded frame.
    """

    model: mujoco.MjModel
    times: np.ndarray
    qpos: np.ndarray
    agents: tuple[str, ...]
    caption: Caption
    title: str
    subtitle: str
    framing: Framing = field(default_factory=Framing)
    tags_show_state: bool = True
    show_contacts: bool = False  # draw contact points and forces (GameCaptions.show_contacts)

    @property
    def end(self) -> float:
        return float(self.times[-1]) if len(self.times) else 0.0


# --- where the agents are ----------------------------------------------------------------------
def _agent_ids(model: mujoco.MjModel, agents: Sequence[str]) -> list[tuple[str, int]]:
    """Each agent's anchor: its ``<agent>/center`` site, else its root body ("body", id)."""
    found = []
    for agent in agents:
        site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{agent}/center")
        if site >= 0:
            found.append(("site", site))
            continue
        roots = [
            b
            for b in range(1, model.nbody)
            if model.body_parentid[b] == 0
            and (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or "").startswith(
                f"{agent}/"
            )
        ]
        if not roots:
            raise AltruismError(f"the model has no body of agent '{agent}' to label")
        found.append(("body", roots[0]))
    return found


def _agent_radius(model: mujoco.MjModel, agent: str) -> float:
    """The largest geom radius of an agent's bodies (the ring round it on screen)."""
    radius = 0.0
    for g in range(model.ngeom):
        body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[g]) or ""
        if body.startswith(f"{agent}/"):
            radius = max(radius, float(model.geom_rbound[g]))
    return radius or 0.15


def anchors(model: mujoco.MjModel, qpos: np.ndarray, agents: Sequence[str]) -> np.ndarray:
    """(T, A, 3) world position of each agent's anchor at each row of ``qpos``."""
    ids = _agent_ids(model, agents)
    data = mujoco.MjData(model)
    out = np.empty((len(qpos), len(agents), 3))
    for k, q in enumerate(qpos):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        for a, (kind, i) in enumerate(ids):
            out[k, a] = data.site_xpos[i] if kind == "site" else data.xpos[i]
    return out


def _agent_columns(model: mujoco.MjModel, agents: Sequence[str]) -> list[np.ndarray]:
    """The qpos columns of each agent's joints."""
    width = {
        mujoco.mjtJoint.mjJNT_FREE: 7,
        mujoco.mjtJoint.mjJNT_BALL: 4,
        mujoco.mjtJoint.mjJNT_SLIDE: 1,
        mujoco.mjtJoint.mjJNT_HINGE: 1,
    }
    columns: list[list[int]] = [[] for _ in agents]
    for j in range(model.njnt):
        body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.jnt_bodyid[j]) or ""
        for a, agent in enumerate(agents):
            if body.startswith(f"{agent}/"):
                adr = int(model.jnt_qposadr[j])
                columns[a].extend(range(adr, adr + width[mujoco.mjtJoint(model.jnt_type[j])]))
    return [np.array(c, dtype=np.int64) for c in columns]


def teleports(points: np.ndarray, floor: float = 0.5, factor: float = 4.0) -> np.ndarray:
    """(T - 1, A) the steps in which an agent jumped instead of moving (a room robot that left
    the game is parked outside): farther than ``floor`` m and ``factor`` times its typical
    (median moving) step. Such steps are held, never interpolated, so nobody flies through a
    wall on video."""
    step = np.linalg.norm(np.diff(points[..., :2], axis=0), axis=-1)  # (T - 1, A)
    moving = np.where(step > 1e-6, step, np.nan)
    with np.errstate(all="ignore"):
        typical = np.nanmedian(moving, axis=0) if len(step) else np.zeros(points.shape[1])
    typical = np.nan_to_num(typical, nan=0.0)
    return (step > floor) & (step > factor * typical[None])


def resample(
    times: np.ndarray, values: np.ndarray, fps: float, hold: np.ndarray | None = None
) -> np.ndarray:
    """Per-step values (T, ...) on a video clock at ``fps`` (:func:`clock`): linear between
    recorded frames, except in the steps and columns where ``hold`` (T - 1, columns) is true,
    which keep the earlier value until the later frame's time."""
    return resample_at(times, values, np.arange(0.0, times[-1] + 1e-9, 1.0 / fps), hold)


def resample_at(
    times: np.ndarray, values: np.ndarray, clock: np.ndarray, hold: np.ndarray | None = None
) -> np.ndarray:
    """:func:`resample` onto the given ``clock`` (s); times after the last frame hold it."""
    flat = values.reshape(len(times), -1)
    if len(times) == 1:
        return np.repeat(flat, len(clock), axis=0).reshape(len(clock), *values.shape[1:])
    t = np.clip(clock, times[0], times[-1])
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    frac = ((t - times[k]) / (times[k + 1] - times[k]))[:, None]
    frac = np.where(t[:, None] >= times[-1], 1.0, frac)
    if hold is not None:
        frac = np.where(hold[k] & (frac < 1.0), 0.0, frac)
    out = flat[k] + frac * (flat[k + 1] - flat[k])
    return out.reshape(len(clock), *values.shape[1:])


def state_at(times: np.ndarray, clock: np.ndarray) -> np.ndarray:
    """The recorded frame in force at each clock time (the last one at or before it)."""
    return np.clip(np.searchsorted(times, clock + 1e-9, side="right") - 1, 0, len(times) - 1)


# --- the following camera ----------------------------------------------------------------------
def _smooth(values: np.ndarray, width: int) -> np.ndarray:
    """Centred moving mean along axis 0 with the ends held (the camera must not jitter)."""
    if width <= 1 or len(values) < 2:
        return values
    pad = width // 2
    padded = np.concatenate([np.repeat(values[:1], pad, 0), values, np.repeat(values[-1:], pad, 0)])
    kernel = np.ones(width) / width
    columns = [np.convolve(padded[:, j], kernel, mode="valid") for j in range(values.shape[1])]
    return np.stack([c[: len(values)] for c in columns], axis=1)


#: where the following camera keeps what it frames, in normalised frame coordinates: clear of
#: the HUD's boxes at the top and of the verdict banner at the bottom
FIT_X, FIT_Y = (-0.9, 0.9), (-0.62, 0.66)


def _free_axes(azimuth: float, elevation: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Forward, up and right of MuJoCo's free camera at these angles (degrees)."""
    az, el = np.radians(azimuth), np.radians(elevation)
    forward = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    up = np.array([-np.sin(el) * np.cos(az), -np.sin(el) * np.sin(az), np.cos(el)])
    return forward, up, np.cross(forward, up)


def _fit(points: np.ndarray, axes, tans, min_distance: float) -> tuple[np.ndarray, np.ndarray]:
    """Look-at points (N, 3) and distances (N,) that put each frame's points (N, k, 3) inside
    FIT_X x FIT_Y: a bisection on the distance, then the look-at point moved to centre them,
    for all frames at once."""
    forward, up, right = axes
    ground_ahead = forward[:2] / max(np.linalg.norm(forward[:2]), 1e-9)
    lookat = np.zeros((len(points), 3))
    lookat[:, :2] = (points[..., :2].min(axis=1) + points[..., :2].max(axis=1)) / 2.0

    def ndc(distance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        v = points - (lookat - distance[:, None] * forward)[:, None, :]
        depth = np.maximum(v @ forward, 1e-6)
        return (v @ right) / depth / tans[0], (v @ up) / depth / tans[1]

    distance = np.full(len(points), float(min_distance))
    for _ in range(4):
        lo, hi = np.full(len(points), 1e-2), np.full(len(points), 1e5)
        for _ in range(40):  # the smallest distance at which everything fits
            mid = np.sqrt(lo * hi)
            x, y = ndc(mid)
            inside = ((x >= FIT_X[0]) & (x <= FIT_X[1]) & (y >= FIT_Y[0]) & (y <= FIT_Y[1])).all(1)
            hi, lo = np.where(inside, mid, hi), np.where(inside, lo, mid)
        distance = np.maximum(hi, min_distance)
        x, y = ndc(distance)
        dx = (x.min(axis=1) + x.max(axis=1) - sum(FIT_X)) / 2.0
        dy = (y.min(axis=1) + y.max(axis=1) - sum(FIT_Y)) / 2.0
        lookat[:, :2] += right[:2] * (dx * distance * tans[0])[:, None]
        shift = dy * distance * tans[1] / max(abs(forward[2]), 0.2)
        lookat[:, :2] += ground_ahead * shift[:, None]
    return lookat, distance


def long_axis(points: np.ndarray) -> float:
    """The azimuth (degrees) at which the principal axis of ``points`` (k, 3) on the ground
    runs across the frame, the camera looking north rather than south."""
    xy = points[np.isfinite(points).all(axis=1), :2]
    xy = xy - xy.mean(axis=0)
    _, vectors = np.linalg.eigh(xy.T @ xy)
    right = vectors[:, -1]  # the direction of the largest spread
    forward = np.array([-right[1], right[0]])  # right = forward x up, on the ground
    if forward[1] < 0 or (forward[1] == 0 and forward[0] < 0):
        forward = -forward
    return float(np.degrees(np.arctan2(forward[1], forward[0])))


def follow_cameras(
    points: np.ndarray,
    landmarks: Sequence[Mark],
    framing: Framing,
    fovy: float,
    aspect: float,
    fps: float,
    fixed: bool = False,
) -> list[mujoco.MjvCamera]:
    """One free camera per frame that keeps the agents (points (N, A, 3)) and the landmarks
    within ``framing.reach`` of them in view (projected, so the perspective is exact), with
    ``framing.margin`` metres round them, smoothed over about a second; ``fixed``: one camera
    for the whole game that frames everything any frame would."""
    marks = np.array([m.pos for m in landmarks]) if landmarks else np.empty((0, 3))
    elevation = -abs(framing.elevation)
    azimuth = framing.azimuth
    if azimuth is None:
        azimuth = long_axis(np.concatenate([points.reshape(-1, 3), marks]))
    axes = _free_axes(azimuth, elevation)
    tan_v = np.tan(np.radians(fovy) / 2.0)
    tans = (tan_v * aspect, tan_v)
    ring = framing.margin * np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 0]])
    framed = []
    for frame in points:
        seen = frame[np.isfinite(frame).all(axis=1)]
        if len(marks):
            near = np.linalg.norm(marks[:, None, :2] - seen[None, :, :2], axis=-1).min(axis=1)
            reached = marks[near <= framing.reach]
            ground = reached.copy()
            ground[:, 2] = 0.0
            seen = np.concatenate([seen, reached, ground])
        framed.append((seen[:, None, :] + ring[None]).reshape(-1, 3))
    if fixed:
        framed = [np.concatenate(framed)]
    width = max(len(f) for f in framed)  # repeat a frame's last point up to a common count
    stacked = np.stack([np.concatenate([f, np.repeat(f[-1:], width - len(f), 0)]) for f in framed])
    lookat, distance = _fit(stacked, axes, tans, framing.min_distance)
    targets = np.concatenate([lookat, distance[:, None]], axis=1)
    if fixed:
        targets = np.repeat(targets, len(points), axis=0)
    targets = _smooth(targets, max(1, round(fps)))
    out = []
    for x, y, z, distance in targets:
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = (x, y, z)
        cam.distance = distance
        cam.azimuth = azimuth
        cam.elevation = elevation
        out.append(cam)
    return out


# --- rendering ---------------------------------------------------------------------------------
def video_clock(panels: Sequence[Panel], fps: float, hold: float, speed: float = 1.0) -> np.ndarray:
    """The game time (s) of each video frame, one clock for every panel: to the end of the
    longest game, then ``hold`` seconds of video; ``speed`` game seconds per video second."""
    end = max(p.end for p in panels)
    return np.arange(0.0, end + hold * speed + 1e-9, speed / fps)


def _trail_geoms(
    scene: mujoco.MjvScene, path: np.ndarray, breaks: np.ndarray, colour, width: float
) -> None:
    """Add a path (K, 3) as capsule segments to ``scene`` (skipping ``breaks`` (K - 1,))."""
    rgba = np.array([*colour[:3], 0.75], dtype=np.float32)
    for k in range(len(path) - 1):
        if breaks[k] or scene.ngeom >= scene.maxgeom:
            continue
        a, b = path[k], path[k + 1]
        if np.linalg.norm(b - a) < 1e-6:
            continue
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(
            geom, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.zeros(9), rgba
        )
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, width, a, b)
        scene.ngeom += 1


def _trails(scene: mujoco.MjvScene, p: _Prepared, k: int) -> None:
    """Each agent's path so far (its recorded frames, then where it is now) on the floor."""
    last = int(p.frame[k])
    width = max(0.02, 0.003 * float(p.panel.model.stat.extent))
    for a in range(len(p.panel.agents)):
        path = np.concatenate([p.recorded[: last + 1, a], p.points[k : k + 1, a]])
        path[:, 2] = 0.02
        breaks = np.concatenate([p.jumps[:last, a], p.jumps[last : last + 1, a]])
        if len(breaks) < len(path) - 1:
            breaks = np.concatenate([breaks, np.zeros(len(path) - 1 - len(breaks), dtype=bool)])
        _trail_geoms(scene, path, breaks, AGENT_COLORS[a % len(AGENT_COLORS)], width)


@dataclass
class _Prepared:
    """A panel laid onto the video clock."""

    panel: Panel
    qpos: np.ndarray  # (N, nq)
    points: np.ndarray  # (N, A, 3) agent anchors
    recorded: np.ndarray  # (T, A, 3) agent anchors at the recorded frames (the trails)
    jumps: np.ndarray  # (T - 1, A) teleports between recorded frames
    frame: np.ndarray  # (N,) recorded frame in force
    radius: list[float]
    camera: list[mujoco.MjvCamera] | None


def _prepare(panel: Panel, clock: np.ndarray, camera: str, size: tuple[int, int]) -> _Prepared:
    model = panel.model
    check_camera(model, camera)
    recorded = anchors(model, panel.qpos, panel.agents)
    jump = teleports(recorded)
    columns = _agent_columns(model, panel.agents)
    hold = np.zeros((max(len(panel.times) - 1, 0), model.nq), dtype=bool)
    for a, cols in enumerate(columns):
        hold[:, cols] |= jump[:, a : a + 1]
    qpos = resample_at(panel.times, panel.qpos, clock, hold)
    points = anchors(model, qpos, panel.agents)
    frame = state_at(panel.times, clock)
    follow = None
    if camera in (FOLLOW, FRAME):
        landmarks = panel.caption.landmarks
        aspect = size[0] / size[1]
        fps = 1.0 / (clock[1] - clock[0]) if len(clock) > 1 else 30.0  # frames per game second
        fovy = model.vis.global_.fovy
        fixed = camera == FRAME
        follow = follow_cameras(points, landmarks, panel.framing, fovy, aspect, fps, fixed)
    radius = [_agent_radius(model, a) for a in panel.agents]
    return _Prepared(panel, qpos, points, recorded, jump, frame, radius, follow)


def _colour(index: int) -> tuple[float, float, float]:
    r, g, b, _ = AGENT_COLORS[index % len(AGENT_COLORS)]
    return (r, g, b)


def _frame_hud(p: _Prepared, k: int, t: float, speed: float = 1.0) -> FrameHUD:
    panel = p.panel
    caption = panel.caption
    row = caption.states[min(int(p.frame[k]), len(caption.states) - 1)]
    agents = [
        AgentHUD(
            name,
            _colour(a),
            p.points[k, a],
            p.radius[a],
            row[a],
        )
        for a, name in enumerate(panel.agents)
    ]
    marks = list(caption.landmarks) + [m for when, m in caption.events if when <= t + 1e-9]
    ended = t >= panel.end - 1e-9  # its game is over: the verdict stays up from here
    return FrameHUD(
        title=panel.title,
        subtitle=panel.subtitle,
        time=min(t, panel.end),
        agents=agents,
        marks=marks,
        banner=caption.verdict if ended else None,
        tags_show_state=panel.tags_show_state,
        speed=speed,
    )


def frames(
    panels: Sequence[Panel],
    size: tuple[int, int] = (1280, 720),
    fps: int = 30,
    camera: str = "angled",
    hud: bool = True,
    trails: bool = False,
    hold: float = 1.5,
    regions: list | None = None,
    pick: Sequence[int] | None = None,
    speed: float = 1.0,
) -> Iterator[np.ndarray]:
    """Frames (H, W * len(panels), 3) uint8 of the panels side by side on one clock.

    Each panel shows its game until it ends, then holds its last state with its verdict; the
    video runs ``hold`` seconds past the longest game. With ``regions`` a list, the HUD's boxes
    of each frame are appended to it (one list per frame, x offset by the panel), for tests;
    ``pick`` renders only those frames of the clock (key frames, previews); ``speed`` plays
    the games faster (2: two game seconds per video second), the HUD's clock in game time.
    """
    width, height = size
    check_size(width, height)
    if not 0.1 <= speed <= 20.0:
        raise AltruismError(f"speed {speed:g} is out of range (0.1..20)")
    clock = video_clock(panels, fps, hold, speed)
    prepared = [_prepare(p, clock, camera, size) for p in panels]
    option = mujoco.MjvOption()
    option.sitegroup[:] = 0  # spawn and rule sites are bookkeeping, not scenery
    contact_option = mujoco.MjvOption()
    contact_option.sitegroup[:] = 0
    contact_option.flags[mujoco.mjtVisFlag.mjVIS_CONTACTPOINT] = True
    contact_option.flags[mujoco.mjtVisFlag.mjVIS_CONTACTFORCE] = True
    renderers = []
    try:
        for p in prepared:
            model = p.panel.model
            model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
            model.vis.global_.offheight = max(model.vis.global_.offheight, height)
            renderers.append(offscreen_renderer(model, height, width))
        datas = [mujoco.MjData(p.panel.model) for p in prepared]
        chosen = range(len(clock)) if pick is None else [k % len(clock) for k in pick]
        for k in chosen:
            t = clock[k]
            images: list[np.ndarray] = []
            boxes: list[tuple[int, int, int, int]] = []
            for i, (p, renderer, data) in enumerate(zip(prepared, renderers, datas, strict=True)):
                data.qpos[:] = p.qpos[k]
                mujoco.mj_forward(p.panel.model, data)
                view_camera = p.camera[k] if p.camera is not None else camera
                shown = contact_option if p.panel.show_contacts else option
                renderer.update_scene(data, camera=view_camera, scene_option=shown)
                if trails:
                    _trails(renderer.scene, p, k)
                image = renderer.render()
                if hud:
                    view = View.of(renderer.scene, width, height)
                    image, drawn = draw(image, view, _frame_hud(p, k, float(t), speed))
                    shift = i * width
                    boxes.extend((x0 + shift, y0, x1 + shift, y1) for x0, y0, x1, y1 in drawn)
                images.append(image)
            if regions is not None:
                regions.append(boxes)
            if len(images) == 1:
                yield images[0]
                continue
            joined = np.concatenate(images, axis=1)
            for i in range(1, len(images)):  # a light seam between panels, in both HUD modes
                joined[:, i * width - 1 : i * width + 1] = SEAM
            yield joined
    finally:
        for renderer in renderers:
            renderer.close()


# --- writing -----------------------------------------------------------------------------------
def key_frames(images: Sequence[np.ndarray], gap: int = 8) -> np.ndarray:
    """Frames laid out for a page: side-by-side panels one under the other, single panels
    two to a row, with white gaps, at full resolution (the HUD stays readable)."""
    height, width = images[0].shape[:2]
    columns = 1 if width > 2 * height else min(2, len(images))
    rows = -(-len(images) // columns)
    sheet = np.full(
        (rows * height + (rows - 1) * gap, columns * width + (columns - 1) * gap, 3),
        255,
        dtype=np.uint8,
    )
    for i, image in enumerate(images):
        r, c = divmod(i, columns)
        y, x = r * (height + gap), c * (width + gap)
        sheet[y : y + height, x : x + width] = image
    return sheet


def gif_palette(
    images: Sequence[Any], colours: int = 64, keep: Sequence[Sequence[int]] = ()
) -> list[Any]:
    """RGB images in one shared palette, without dithering: what stays still in the scene then
    keeps its indices from frame to frame, which GIF's frame differencing turns into small
    files. The palette is the first, middle and last frames' (so the verdict's colours are in
    it) plus the ``keep`` colours exactly (the agents' and the HUD's, which cover too few
    pixels to win entries of their own)."""
    from PIL import Image

    picks = [images[0], images[len(images) // 2], images[-1]]
    sheet = Image.new("RGB", (sum(i.width for i in picks), max(i.height for i in picks)))
    x = 0
    for image in picks:
        sheet.paste(image, (x, 0))
        x += image.width
    scene = sheet.quantize(colors=colours - len(keep), method=Image.Quantize.MEDIANCUT)
    entries = list(scene.getpalette() or [])[: 3 * (colours - len(keep))]
    entries += [int(c) for colour in keep for c in colour[:3]]
    palette = Image.new("P", (1, 1))
    palette.putpalette(entries + [0] * (768 - len(entries)))
    return [i.quantize(palette=palette, dither=Image.Dither.NONE) for i in images]


def mp4_writer(path: Path, fps: int) -> Any:
    """An imageio writer of H.264 in yuv420p (even sides; ``+faststart`` for browsers)."""
    import imageio.v2 as imageio

    return imageio.get_writer(
        path,
        fps=fps,
        codec="libx264",
        pixelformat="yuv420p",
        quality=None,
        macro_block_size=2,
        ffmpeg_log_level="error",
        output_params=["-crf", "20", "-preset", "medium", "-movflags", "+faststart"],
    )


def _tmp(path: Path) -> Path:
    return path.with_name(f".{path.stem}.tmp{path.suffix}")


@dataclass
class Written:
    """What :func:`write` wrote, and the frame count of the MP4."""

    mp4: Path | None
    gif: Path | None
    strip: Path | None
    frames: int


def write(
    stream: Iterable[np.ndarray],
    mp4: str | Path | None,
    fps: int,
    gif: str | Path | None = None,
    gif_width: int = 480,
    gif_fps: int = 10,
    strip: str | Path | None = None,
    strip_times: Sequence[float] = (),
) -> Written:
    """Stream frames into the MP4 and, in the same pass, a GIF (``gif_width`` px wide at
    ``gif_fps``, palette per frame: small enough for a README) and a PNG strip of the frames
    at ``strip_times`` (s). Each file appears only when complete (temp file, then rename)."""
    from PIL import Image

    paths = {k: Path(v) for k, v in (("mp4", mp4), ("gif", gif), ("strip", strip)) if v}
    for p in paths.values():
        p.parent.mkdir(parents=True, exist_ok=True)
    writer = mp4_writer(_tmp(paths["mp4"]), fps) if "mp4" in paths else None
    gif_frames: list = []
    strip_frames: list[np.ndarray] = []
    wanted = sorted(round(t * fps) for t in strip_times)
    every = max(1, round(fps / gif_fps))
    count = 0
    last = None
    try:
        for k, frame in enumerate(stream):
            if writer is not None:
                writer.append_data(frame)
            if "gif" in paths and k % every == 0:
                image = Image.fromarray(frame)
                h = max(2, round(frame.shape[0] * gif_width / frame.shape[1]))
                small = image.resize((gif_width, h), Image.Resampling.LANCZOS)
                gif_frames.append(small)
            if k in wanted:
                strip_frames.append(frame)
            last = frame
            count += 1
    finally:
        if writer is not None:
            writer.close()
        close = getattr(stream, "close", None)
        if close is not None:
            close()  # a generator of frames closes its renderers now, not at exit
    if "mp4" in paths:
        _tmp(paths["mp4"]).replace(paths["mp4"])
    if "gif" in paths and gif_frames:
        tmp = _tmp(paths["gif"])
        indexed = gif_palette(gif_frames, keep=GIF_COLOURS)
        indexed[0].save(
            tmp,
            format="GIF",
            save_all=True,
            append_images=indexed[1:],
            duration=round(1000 * every / fps),
            loop=0,
            optimize=True,
        )
        tmp.replace(paths["gif"])
    if "strip" in paths and last is not None:
        while len(strip_frames) < len(wanted):
            strip_frames.append(last)  # a time past the end shows the last frame
        tmp = _tmp(paths["strip"])
        Image.fromarray(key_frames(strip_frames or [last])).save(tmp, format="PNG")
        tmp.replace(paths["strip"])
    return Written(paths.get("mp4"), paths.get("gif"), paths.get("strip"), count)
