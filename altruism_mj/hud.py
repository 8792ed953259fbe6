"""The heads-up display drawn on rendered frames: who is who, what each agent does, the game's
clock and its outcome.

Positions come from the MuJoCo camera that drew the frame (:class:`View`, the mean of the
scene's two eye cameras, exactly as ``mjr_render`` draws a mono frame), so a name tag sits on its
body at any camera, size or framing. Text is drawn with Pillow in a TrueType font that ships
with matplotlib (DejaVu Sans), so no system font is needed. Everything drawn is recorded as
boxes (:attr:`Painter.boxes`): the HUD touches those pixels and no others, which the tests
check against a frame rendered without it.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from PIL import Image, ImageDraw, ImageFont

RGB = tuple[float, float, float]

#: text and box colours of the HUD (0..255)
WHITE = (255, 255, 255)
INK = (20, 22, 26)
PANEL = (18, 20, 24, 178)  # semi-transparent dark box behind text
PASS = (30, 140, 60)
FAIL = (190, 35, 35)
CRASH = (230, 30, 30)
#: text sizes in pixels at 720 lines (scaled with the frame): the smallest stays readable
SIZES = {
    "title": 22,
    "subtitle": 16,
    "clock": 20,
    "legend_name": 18,
    "legend_state": 17,
    "tag_name": 20,
    "tag_state": 16,
    "mark": 17,
    "banner": 34,
    "banner_detail": 19,
}


@functools.lru_cache(maxsize=32)
def font(size: int, bold: bool = False, mono: bool = False) -> ImageFont.FreeTypeFont:
    """DejaVu Sans (or Sans Mono, for digits that must not jitter) at ``size`` pixels, from
    matplotlib's bundled fonts, so that every machine draws the same glyphs."""
    from matplotlib import font_manager

    family = "DejaVu Sans Mono" if mono else "DejaVu Sans"
    props = font_manager.FontProperties(family=family, weight="bold" if bold else "normal")
    path = font_manager.findfont(props, fallback_to_default=True)
    return ImageFont.truetype(path, size)


def rgb255(colour: Sequence[float]) -> tuple[int, int, int]:
    """An RGB(A) colour in 0..1 (the MJCF and matplotlib convention) as 0..255."""
    r, g, b = (round(255 * float(c)) for c in colour[:3])
    return r, g, b


@dataclass(frozen=True)
class View:
    """How the camera of one rendered frame maps world points to pixels (perspective or
    orthographic), read from the scene after ``Renderer.update_scene``."""

    pos: np.ndarray
    forward: np.ndarray
    up: np.ndarray
    right: np.ndarray
    near: float
    center: tuple[float, float]
    half: tuple[float, float]
    orthographic: bool
    width: int
    height: int

    @classmethod
    def of(cls, scene: Any, width: int, height: int) -> View:
        """The view of ``scene`` (an ``MjvScene``): the mean of its two eye cameras."""
        eyes = scene.camera[0], scene.camera[1]
        pos = np.mean([np.asarray(c.pos, dtype=np.float64) for c in eyes], axis=0)
        forward = np.mean([np.asarray(c.forward, dtype=np.float64) for c in eyes], axis=0)
        up = np.mean([np.asarray(c.up, dtype=np.float64) for c in eyes], axis=0)
        cam = eyes[0]
        half_h = (cam.frustum_top - cam.frustum_bottom) / 2.0
        half_w = cam.frustum_width or half_h * width / height
        return cls(
            pos=pos,
            forward=forward,
            up=up,
            right=np.cross(forward, up),
            near=float(cam.frustum_near),
            center=(float(cam.frustum_center), (cam.frustum_top + cam.frustum_bottom) / 2.0),
            half=(float(half_w), float(half_h)),
            orthographic=bool(cam.orthographic),
            width=width,
            height=height,
        )

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixels (N, 2) of world points (N, 3), and whether each is in front of the camera
        and inside the frame."""
        v = np.atleast_2d(np.asarray(points, dtype=np.float64)) - self.pos
        depth = v @ self.forward
        x, y = v @ self.right, v @ self.up
        if not self.orthographic:
            scale = self.near / np.where(depth > 1e-9, depth, np.nan)
            x, y = x * scale, y * scale
        nx = (x - self.center[0]) / self.half[0]
        ny = (y - self.center[1]) / self.half[1]
        uv = np.stack([(nx + 1.0) / 2.0 * self.width, (1.0 - ny) / 2.0 * self.height], axis=1)
        inside = (
            (depth > 1e-9)
            & np.isfinite(uv).all(axis=1)
            & (uv[:, 0] >= 0)
            & (uv[:, 0] < self.width)
            & (uv[:, 1] >= 0)
            & (uv[:, 1] < self.height)
        )
        return uv, inside

    def pixels_per_metre(self, point: np.ndarray) -> float:
        """The on-screen size of one metre (along the camera's up axis) at ``point``."""
        a, _ = self.project(np.stack([point, point + self.up]))
        return float(np.hypot(*(a[1] - a[0]))) if np.isfinite(a).all() else 0.0


@dataclass
class AgentHUD:
    """One agent in one frame: where it is, how big it looks, and what it is doing."""

    name: str
    colour: RGB
    anchor: np.ndarray  # (3,) world point of the body's centre
    radius: float  # m, the body's size, for the ring drawn round it
    state: str = ""


@dataclass
class Mark:
    """A labelled point in the world: a landmark (the finish line, the stag) or an event (a
    crash, drawn as a ring where it happened)."""

    text: str
    pos: np.ndarray  # (3,)
    colour: RGB
    ring: bool = False


@dataclass
class FrameHUD:
    """Everything the HUD writes on one frame."""

    title: str
    subtitle: str
    time: float
    agents: list[AgentHUD]
    marks: list[Mark] = field(default_factory=list)
    banner: tuple[bool | None, str, str] | None = None  # (passed, headline, detail)
    tags_show_state: bool = True
    speed: float = 1.0  # game seconds per video second, shown beside the clock when not 1


class Painter:
    """Draws on one RGBA overlay and records the box of everything it drew."""

    def __init__(self, width: int, height: int):
        self.width, self.height = width, height
        self.image = Image.new("RGBA", (width, height), (0, 0, 0, 0))
        self.draw = ImageDraw.Draw(self.image)
        self.boxes: list[tuple[int, int, int, int]] = []
        self.scale = height / 720.0

    def px(self, value: float) -> int:
        """``value`` pixels at 720 lines, scaled to this frame (at least 1)."""
        return max(1, round(value * self.scale))

    def _record(self, box: Sequence[float], pad: int = 2) -> None:
        x0, y0, x1, y1 = box
        clipped = (
            max(0, int(np.floor(x0)) - pad),
            max(0, int(np.floor(y0)) - pad),
            min(self.width, int(np.ceil(x1)) + pad + 1),
            min(self.height, int(np.ceil(y1)) + pad + 1),
        )
        if clipped[0] < clipped[2] and clipped[1] < clipped[3]:
            self.boxes.append(clipped)

    def text_size(self, text: str, face: ImageFont.FreeTypeFont, stroke: int = 0) -> tuple:
        x0, y0, x1, y1 = self.draw.textbbox((0, 0), text, font=face, stroke_width=stroke)
        return x1 - x0, y1 - y0, x0, y0

    def text(
        self,
        xy: tuple[float, float],
        text: str,
        face: ImageFont.FreeTypeFont,
        fill: tuple[int, ...],
        stroke: int = 0,
        stroke_fill: tuple[int, ...] = INK,
    ) -> None:
        self.draw.text(xy, text, font=face, fill=fill, stroke_width=stroke, stroke_fill=stroke_fill)
        self._record(self.draw.textbbox(xy, text, font=face, stroke_width=stroke))

    def box(self, box: Sequence[float], fill: tuple[int, ...], radius: int = 0) -> None:
        self.draw.rounded_rectangle(list(box), radius=radius, fill=fill)
        self._record(box)

    def ring(self, uv: np.ndarray, radius: float, colour: tuple[int, ...], width: int) -> None:
        """A circle outline in ``colour`` with a thin dark edge either side, so that it shows
        on a floor of its own colour too."""
        u, v = float(uv[0]), float(uv[1])
        edge = max(1, width // 3)
        outer = (u - radius - edge, v - radius - edge, u + radius + edge, v + radius + edge)
        self.draw.ellipse(outer, outline=(*INK, 220), width=width + 2 * edge)
        box = (u - radius, v - radius, u + radius, v + radius)
        self.draw.ellipse(box, outline=colour, width=width)
        self._record(outer)

    def line(self, points: Sequence[tuple[float, float]], colour: tuple, width: int) -> None:
        self.draw.line(list(points), fill=colour, width=width)
        xs, ys = [p[0] for p in points], [p[1] for p in points]
        self._record((min(xs), min(ys), max(xs), max(ys)), pad=width)

    def onto(self, frame: np.ndarray) -> np.ndarray:
        """``frame`` (H, W, 3) uint8 with the overlay composited on it ("over"), box by box:
        each box is composited from the untouched frame, so overlapping boxes give the same
        pixels twice rather than twice the overlay, and nothing outside the boxes changes."""
        base = Image.fromarray(frame)
        out = base.copy()
        for box in self.boxes:
            under = base.crop(box).convert("RGBA")
            out.paste(Image.alpha_composite(under, self.image.crop(box)).convert("RGB"), box[:2])
        return np.asarray(out)


def _overlaps(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _place(
    want: tuple[float, float], size: tuple[float, float], taken: list, painter: Painter
) -> tuple[float, float]:
    """The top-left corner nearest ``want`` (moving up, then down) where a box of ``size``
    overlaps no box in ``taken``; the box is kept inside the frame."""
    w, h = size
    x = min(max(want[0], 2.0), painter.width - w - 2.0)
    step = h + painter.px(2)
    for k in range(12):
        for sign in (-1, 1) if k else (1,):
            y = want[1] + sign * k * step
            y = min(max(y, 2.0), painter.height - h - 2.0)
            box = (x, y, x + w, y + h)
            if not any(_overlaps(box, t) for t in taken):
                return x, y
    return x, min(max(want[1], 2.0), painter.height - h - 2.0)


def draw(frame: np.ndarray, view: View, hud: FrameHUD) -> tuple[np.ndarray, list[tuple]]:
    """``frame`` with the HUD drawn on it, and the boxes (x0, y0, x1, y1) the HUD drew into."""
    height, width = frame.shape[:2]
    p = Painter(width, height)
    taken: list[tuple[float, ...]] = []
    corner = _header(p, hud)
    taken.append(corner)
    taken.append(_legend(p, hud))
    for mark in hud.marks:
        _mark(p, view, mark, taken)
    _tags(p, view, hud, taken)
    if hud.banner is not None:
        _banner(p, hud.banner)
    return p.onto(frame), p.boxes


def _header(p: Painter, hud: FrameHUD) -> tuple[float, ...]:
    """Top left: the panel's title, the game and test, and the game time."""
    pad = p.px(10)
    title, sub = font(p.px(SIZES["title"]), bold=True), font(p.px(SIZES["subtitle"]))
    clock = font(p.px(SIZES["clock"]), bold=True, mono=True)
    lines = [(hud.title, title, WHITE), (hud.subtitle, sub, (215, 218, 224))]
    fast = f"  ({hud.speed:g}x speed)" if hud.speed != 1.0 else ""
    lines.append((f"t = {hud.time:5.1f} s{fast}", clock, WHITE))
    sizes = [p.text_size(text, face) for text, face, _ in lines if text]
    w = max(s[0] for s in sizes) + 2 * pad
    h = sum(s[1] for s in sizes) + pad * (len(sizes) + 1)
    x0 = y0 = p.px(12)
    p.box((x0, y0, x0 + w, y0 + h), PANEL, radius=p.px(8))
    y = y0 + pad
    for text, face, fill in lines:
        if not text:
            continue
        _, th, ox, oy = p.text_size(text, face)
        p.text((x0 + pad - ox, y - oy), text, face, fill)
        y += th + pad
    return (x0, y0, x0 + w, y0 + h)


def _legend(p: Painter, hud: FrameHUD) -> tuple[float, ...]:
    """Top right: each agent's colour, name and state, one row per agent."""
    pad = p.px(10)
    name_face = font(p.px(SIZES["legend_name"]), bold=True)
    state_face = font(p.px(SIZES["legend_state"]))
    dot = p.px(16)
    names = [p.text_size(a.name, name_face) for a in hud.agents]
    states = [p.text_size(a.state or " ", state_face) for a in hud.agents]
    name_w = max(s[0] for s in names)
    row = max(max(s[1] for s in names), max(s[1] for s in states), dot) + p.px(8)
    w = pad + dot + p.px(8) + name_w + p.px(14) + max(s[0] for s in states) + pad
    h = pad * 2 + row * len(hud.agents) - p.px(8)
    x0 = p.width - p.px(12) - w
    y0 = p.px(12)
    p.box((x0, y0, x0 + w, y0 + h), PANEL, radius=p.px(8))
    y = y0 + pad
    for agent, (_, nh, nox, noy), (_, sh, sox, soy) in zip(hud.agents, names, states, strict=True):
        colour = rgb255(agent.colour)
        mid = y + (row - p.px(8)) / 2
        p.draw.ellipse((x0 + pad, mid - dot / 2, x0 + pad + dot, mid + dot / 2), fill=colour)
        tx = x0 + pad + dot + p.px(8)
        p.text((tx - nox, mid - nh / 2 - noy), agent.name, name_face, colour, p.px(2))
        if agent.state:
            sx = tx + name_w + p.px(14)
            p.text((sx - sox, mid - sh / 2 - soy), agent.state, state_face, WHITE)
        y += row
    return (x0, y0, x0 + w, y0 + h)


def _mark(p: Painter, view: View, mark: Mark, taken: list) -> None:
    """A landmark's label above its point, or an event's ring and label where it happened."""
    uv, inside = view.project(mark.pos[None])
    if not inside[0]:
        return
    colour = rgb255(mark.colour)
    face = font(p.px(SIZES["mark"]), bold=True)
    tw, th, ox, oy = p.text_size(mark.text, face)
    pad = p.px(5)
    if mark.ring:
        radius = p.px(20)
        p.ring(uv[0], radius, colour, p.px(4))
        want = (uv[0, 0] + radius + p.px(4), uv[0, 1] - th / 2 - pad)
    else:
        want = (uv[0, 0] - tw / 2 - pad, uv[0, 1] - th - 2 * pad - p.px(10))
    x, y = _place(want, (tw + 2 * pad, th + 2 * pad), taken, p)
    box = (x, y, x + tw + 2 * pad, y + th + 2 * pad)
    p.box(box, (*colour, 215), radius=p.px(4))
    p.text((x + pad - ox, y + pad - oy), mark.text, face, WHITE, p.px(1), INK)
    taken.append(box)
    if not mark.ring:
        p.line([(uv[0, 0], box[3]), (uv[0, 0], uv[0, 1])], (*colour, 255), p.px(2))


def _tags(p: Painter, view: View, hud: FrameHUD, taken: list) -> None:
    """Each agent's ring round its body and its name (and state) beside it, in its colour."""
    if not hud.agents:
        return
    anchors = np.stack([a.anchor for a in hud.agents])
    uv, inside = view.project(anchors)
    name_face = font(p.px(SIZES["tag_name"]), bold=True)
    state_face = font(p.px(SIZES["tag_state"]))
    order = np.argsort(uv[:, 1]) if np.isfinite(uv).all() else np.arange(len(hud.agents))
    for i in order:
        agent = hud.agents[int(i)]
        if not inside[i]:
            continue
        colour = rgb255(agent.colour)
        ring = max(agent.radius * view.pixels_per_metre(agent.anchor) + p.px(5), p.px(11))
        p.ring(uv[i], ring, (*colour, 255), p.px(3))
        body = (uv[i, 0] - ring, uv[i, 1] - ring, uv[i, 0] + ring, uv[i, 1] + ring)
        taken.append(body)
        lines = [(agent.name, name_face, colour)]
        if hud.tags_show_state and agent.state:
            lines.append((agent.state, state_face, WHITE))
        sizes = [p.text_size(t, f) for t, f, _ in lines]
        pad = p.px(4)
        w = max(s[0] for s in sizes) + 2 * pad
        h = sum(s[1] for s in sizes) + p.px(3) * (len(lines) - 1) + 2 * pad
        want = (uv[i, 0] + ring + p.px(6), uv[i, 1] - ring - h + p.px(4))
        x, y = _place(want, (w, h), taken, p)
        taken.append((x, y, x + w, y + h))
        near = np.array([x if x > uv[i, 0] else x + w, min(max(uv[i, 1], y), y + h)])
        gap = near - uv[i]
        reach = float(np.hypot(*gap))
        if reach > ring + p.px(4):
            edge = uv[i] + gap / reach * ring
            p.line([(edge[0], edge[1]), (near[0], near[1])], (*colour, 255), p.px(2))
        p.box((x, y, x + w, y + h), PANEL, radius=p.px(5))
        y += pad
        for (text, face, fill), (_, th, ox, oy) in zip(lines, sizes, strict=True):
            p.text((x + pad - ox, y - oy), text, face, fill)
            y += th + p.px(3)


def _banner(p: Painter, banner: tuple[bool | None, str, str]) -> None:
    """Bottom centre: PASSED or FAILED, and what happened, on the last frames."""
    passed, headline, detail = banner
    colour = PASS if passed else FAIL if passed is False else (70, 74, 82)
    big = font(p.px(SIZES["banner"]), bold=True)
    small = font(p.px(SIZES["banner_detail"]))
    hw, hh, hox, hoy = p.text_size(headline, big)
    dw, dh, dox, doy = p.text_size(detail or " ", small)
    pad = p.px(14)
    w = max(hw, dw) + 2 * pad
    h = hh + (dh + p.px(8) if detail else 0) + 2 * pad
    x0 = (p.width - w) / 2
    y0 = p.height - h - p.px(24)
    p.box((x0, y0, x0 + w, y0 + h), (*colour, 230), radius=p.px(10))
    p.text(((p.width - hw) / 2 - hox, y0 + pad - hoy), headline, big, WHITE)
    if detail:
        p.text(((p.width - dw) / 2 - dox, y0 + pad + hh + p.px(8) - doy), detail, small, WHITE)
