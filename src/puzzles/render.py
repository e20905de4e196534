r"""Pictures of puzzles as their games show them (Virtual Tools, PHYRE), drawn with Pillow.

:func:`draw_scene` draws the world (optionally with objects moved to given poses and a placed
tool), :func:`draw_tools` the tool panel, :func:`render_puzzle` both side by side and
:func:`render_rollout` an animated GIF of a rollout (optionally with the tool panel). The world
is ``y`` up; images are ``y`` down, so a world point ``(x, y)`` lands on pixel
``(x * scale, (height - y) * scale)``.

Colours are colour words looked up in a *palette*, any other colour name Pillow knows, or
RGB(A) tuples; ``"none"`` is not drawn (:mod:`puzzles.colors`). The palette is the puzzle's
family's (:func:`palette_of`): Virtual Tools' words are the pygame colours the reference engine
draws with (:data:`~puzzles.colors.VT_COLORS`: ``"green"`` is ``(0, 255, 0)``, ``"grey"`` is
``(190, 190, 190)``), a PHYRE task's are PHYRE's own
(:data:`~puzzles.families.phyre.PHYRE_COLORS`, those of ``phyre.vis``). A placed tool is drawn
blue; a placed disc (a PHYRE ball, :attr:`Placement.radius <puzzles.actions.Placement.radius>`
set) is drawn as a circle in the palette's red.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from puzzles import geometry
from puzzles.actions import Action, Placement
from puzzles.colors import RGBA, VT_COLORS, Palette, to_rgba
from puzzles.physics import Physics
from puzzles.puzzle import Puzzle
from puzzles.rollout import Rollout
from puzzles.spec import PuzzleSpec
from puzzles.world import Simulation

Pose = tuple[float, float, float]
ToolArg = tuple[Any, float, float] | tuple[Any, float, float, float] | Placement
BACKGROUND = (255, 255, 255)
TOOL_COLOR = "blue"
DISC_COLOR = "red"  # a placed disc, in the palette's red
REGION_ALPHA = 0.6  # goal regions and container insides
ZONE_COLOR = (211, 211, 211, 150)  # no-placement zones: light grey, translucent


def palette_of(puzzle: Puzzle | PuzzleSpec) -> Palette:
    r"""The colour words of a puzzle's family (:attr:`Family.palette
    <puzzles.families.base.Family.palette>`); :data:`~puzzles.colors.VT_COLORS` for a spec or
    a puzzle of no family (a level file)."""
    family = getattr(puzzle, "family", None)
    return VT_COLORS if family is None else family.palette


def _lighter(c: RGBA) -> RGBA:
    """The reference engine's ball 'window' colour: 60 % of the way to white."""
    return (*(int((3 * v + 510) / 5) for v in c[:3]), c[3])


@dataclass
class _Item:
    """One drawable shape in body-local coordinates of the object ``owner`` (None: static)."""

    owner: str | None
    kind: str  # "poly", "circle" or "segment"
    geom: Any  # poly: n x 2 array; circle: (centre, radius); segment: (a, b, radius)
    fill: RGBA
    window: bool = False  # draw the ball's rotation marker


class _SceneGeometry:
    r"""The puzzle's shapes, prepared once, drawable at any poses.

    Dynamic objects' shapes are kept in body-local coordinates (taken from a fresh
    :class:`~puzzles.world.Simulation`, so the body origins are the engine's); at pose
    ``(x, y, angle)`` a local vertex ``v`` is drawn at ``R(angle) v + (x, y)``.
    """

    def __init__(self, spec: PuzzleSpec, physics: Physics | None = None, tool_parts=None,
                 tool_at=None, tool_color=TOOL_COLOR, palette=None, tool_radius=None):
        self.spec = spec
        palette = VT_COLORS if palette is None else palette

        def rgba(color, alpha=1.0):
            return to_rgba(color, alpha, palette)

        self.width, self.height = spec.world.width, spec.world.height
        sim = Simulation(spec, physics)
        self.tool_name = sim.physics.placement.name  # the pose key of the placed tool
        self.rest: dict[str, Pose] = {}  # initial pose of each dynamic object
        self.regions: list[_Item] = []  # drawn first: goals and container insides
        self.solids: list[_Item] = []
        for obj in spec.objects:
            ent = sim.entities[obj.name]
            owner = obj.name if ent.dynamic else None
            origin = np.zeros(2)
            if ent.dynamic:
                origin = np.array(ent.body.position, dtype=float)
                self.rest[obj.name] = (*origin, float(ent.body.angle))
            if obj.kind == "goal":
                fill = rgba(obj.color, REGION_ALPHA)
                if fill:
                    self.regions.append(_Item(None, "poly", np.array(obj.vertices, float), fill))
                continue
            if obj.kind == "container":
                fill = rgba(obj.inner_color, REGION_ALPHA)
                if fill and len(obj.points) >= 3:
                    pts = np.array(obj.points, dtype=float) - origin
                    self.regions.append(_Item(owner, "poly", pts, fill))
            fill = rgba(obj.color)
            if fill is None:
                continue
            for shape in ent.shapes:
                item = self._shape_item(shape, owner, fill, obj.kind == "ball")
                if owner is not None or self._visible(item):
                    self.solids.append(item)
        self.zones = [(np.array(z.vertices, float),
                       rgba(z.color, 0.6) if z.color not in ("grey", "gray") else ZONE_COLOR)
                      for z in spec.zones]
        self.tool_item: list[_Item] = []
        if tool_radius is not None:  # a disc centred on the placement point
            x, y = tool_at
            self.rest[self.tool_name] = (float(x), float(y), 0.0)
            fill = rgba(DISC_COLOR if tool_color == TOOL_COLOR else tool_color)
            self.tool_item.append(_Item(self.tool_name, "circle",
                                        (np.zeros(2), float(tool_radius)), fill, True))
        elif tool_parts is not None:
            x, y = tool_at
            rigid = geometry.rigid_parts([geometry.translate(p, x, y) for p in tool_parts])
            self.rest[self.tool_name] = (*rigid.centre, 0.0)
            fill = rgba(tool_color)
            for part in rigid.parts:
                self.tool_item.append(_Item(self.tool_name, "poly", np.array(part, float), fill))

    def _visible(self, item: _Item) -> bool:
        r"""Whether a static item reaches into the world: PHYRE's walls lie just outside it,
        and drawn they would leave a pixel line along two of the edges."""
        if item.kind == "poly":
            lo, hi = item.geom.min(axis=0), item.geom.max(axis=0)
        elif item.kind == "circle":
            (centre, r) = item.geom
            lo, hi = centre - r, centre + r
        else:
            a, b, r = item.geom
            lo, hi = np.minimum(a, b) - r, np.maximum(a, b) + r
        return bool(lo[0] < self.width and hi[0] > 0 and lo[1] < self.height and hi[1] > 0)

    @staticmethod
    def _shape_item(shape, owner: str | None, fill: RGBA, ball: bool) -> _Item:
        if hasattr(shape, "get_vertices"):
            verts = np.array([tuple(v) for v in shape.get_vertices()], dtype=float)
            return _Item(owner, "poly", verts, fill)
        if hasattr(shape, "offset"):  # pymunk Circle
            return _Item(owner, "circle", (np.array(shape.offset, float), shape.radius), fill, ball)
        return _Item(owner, "segment",
                     (np.array(shape.a, float), np.array(shape.b, float), shape.radius), fill)

    def draw(self, poses: Mapping[str, Sequence[float]] | None = None, scale: float = 1.0,
             supersample: int = 1, tool_pose: Pose | None = None) -> Image.Image:
        r"""Draw the scene with dynamic objects at ``poses`` (name -> ``(x, y, angle)``)."""
        poses = dict(poses or {})
        if tool_pose is not None and self.tool_name not in poses:
            poses[self.tool_name] = tool_pose
        s = scale * supersample
        size = (max(1, round(self.width * s)), max(1, round(self.height * s)))
        img = Image.new("RGB", size, BACKGROUND)
        draw = ImageDraw.Draw(img, "RGBA")
        h = self.height

        def transform(owner: str | None):
            if owner is None:
                rot, pos = np.eye(2), np.zeros(2)
            else:
                x, y, a = poses.get(owner, self.rest[owner])
                c, sn = math.cos(a), math.sin(a)
                rot, pos = np.array([[c, -sn], [sn, c]]), np.array([x, y], dtype=float)

            def to_px(pts: np.ndarray) -> np.ndarray:
                w = np.atleast_2d(pts) @ rot.T + pos
                return np.column_stack([w[:, 0] * s, (h - w[:, 1]) * s])

            return to_px, rot

        for vertices, fill in self.zones:
            to_px, _ = transform(None)
            if fill:
                draw.polygon([tuple(p) for p in to_px(vertices)], fill=fill)
        for item in [*self.regions, *self.solids, *self.tool_item]:
            if item.owner is not None and item.owner not in self.rest:
                continue
            to_px, rot = transform(item.owner)
            _draw_item(draw, item, to_px, rot, s)
        return img


def _draw_item(draw: ImageDraw.ImageDraw, item: _Item, to_px, rot: np.ndarray, s: float) -> None:
    if item.kind == "poly":
        draw.polygon([tuple(p) for p in to_px(item.geom)], fill=item.fill)
    elif item.kind == "circle":
        centre, r = item.geom
        (cx, cy), = to_px(centre)
        rp = r * s
        draw.ellipse([cx - rp, cy - rp, cx + rp, cy + rp], fill=item.fill)
        if item.window:  # a short lighter line off the centre shows the ball's rotation
            ends = to_px(centre + np.array([[0.3 * r, 0.0], [0.75 * r, 0.0]]) @ rot.T)
            draw.line([tuple(p) for p in ends], fill=_lighter(item.fill),
                      width=max(1, round(3 * s)))
    else:
        a, b, r = item.geom
        (ax, ay), (bx, by) = to_px(np.array([a, b]))
        rp = r * s
        d = np.array([bx - ax, by - ay])
        n = np.array([-d[1], d[0]]) / (np.hypot(*d) or 1.0) * rp
        quad = [(ax + n[0], ay + n[1]), (bx + n[0], by + n[1]),
                (bx - n[0], by - n[1]), (ax - n[0], ay - n[1])]
        draw.polygon(quad, fill=item.fill)
        for x, y in ((ax, ay), (bx, by)):
            draw.ellipse([x - rp, y - rp, x + rp, y + rp], fill=item.fill)


def _tool_parts(spec: PuzzleSpec, tool: Any) -> list[list[tuple[float, float]]]:
    if isinstance(tool, str):
        if tool not in spec.tools:
            raise KeyError(f"puzzle {spec.name!r} has no tool {tool!r}; tools are "
                           f"{spec.tool_names}")
        return spec.tools[tool]
    return tool


def _finish(img: Image.Image, supersample: int, size: tuple[int, int]) -> Image.Image:
    return img if supersample == 1 else img.resize(size, Image.Resampling.LANCZOS)


def _spec_of(puzzle: Puzzle | PuzzleSpec) -> PuzzleSpec:
    return puzzle.spec if isinstance(puzzle, Puzzle) else puzzle


def _physics_of(puzzle: Puzzle | PuzzleSpec) -> Physics | None:
    """The puzzle's physics (a spec's own, if it states one)."""
    return puzzle.physics


def draw_scene(spec: Puzzle | PuzzleSpec, poses: Mapping[str, Sequence[float]] | None = None,
               tool: ToolArg | None = None, scale: float = 1.0,
               antialias: int = 2, palette: Palette | None = None) -> Image.Image:
    r"""Draw the world as the game shows it.

    White background; no-placement zones light grey and translucent; goal regions and container
    insides in their colour (green), translucent, behind everything else; then every object in
    its colour (static ones are black in the levels), container walls in the container's colour,
    and the placed tool in blue (a placed disc: a red circle). Placement hints are not drawn.

    Args:
        spec: the puzzle (a spec or a :class:`~puzzles.puzzle.Puzzle`).
        poses: optional map from dynamic object name to its body pose ``(x, y, angle)``: world
            position of the body (the polygon's area centroid, the compound's area-weighted
            centroid, the ball's centre, the container's point centroid, the segment's
            midpoint) and angle in radians, counter-clockwise. Objects not named stay where the
            puzzle puts them. The placed body's name (``physics.placement.name``, ``"PLACED"``
            in Virtual Tools) poses the tool (its body position being the area-weighted
            centroid of its placed parts, as in a rollout).
        tool: optional placed tool ``(parts, x, y)`` or ``(parts, x, y, angle)``: ``parts`` a
            tool name or a list of convex polygons relative to the placement point ``(x, y)``;
            ``angle`` rotates it about the placement point (ignored if ``poses`` poses the
            placed body); or a :class:`~puzzles.actions.Placement` (what an action space's
            ``placement`` gives: a disc when its ``radius`` is set). The tool is drawn even
            where placing it would be illegal.
        scale: pixels per world unit.
        antialias: supersampling factor (1 for hard edges and exact colours).
        palette: the colour words (default the puzzle's family's, :func:`palette_of`).

    Returns:
        An RGB image of ``round(width * scale) x round(height * scale)`` pixels.
    """
    palette = palette_of(spec) if palette is None else palette
    spec, physics = _spec_of(spec), _physics_of(spec)
    tool_pose = None
    if tool is None:
        scene = _SceneGeometry(spec, physics, palette=palette)
    elif isinstance(tool, Placement):
        scene = _SceneGeometry(spec, physics, tool.parts, (float(tool.x), float(tool.y)),
                               palette=palette, tool_radius=tool.radius)
    else:
        parts, x, y, *rest = tool
        scene = _SceneGeometry(spec, physics, _tool_parts(spec, parts), (float(x), float(y)),
                               palette=palette)
        if rest and rest[0]:
            a = float(rest[0])
            cx, cy, _ = scene.rest[scene.tool_name]
            c, sn = math.cos(a), math.sin(a)
            dx, dy = cx - x, cy - y
            tool_pose = (x + c * dx - sn * dy, y + sn * dx + c * dy, a)
    size = (max(1, round(spec.world.width * scale)), max(1, round(spec.world.height * scale)))
    return _finish(scene.draw(poses, scale, antialias, tool_pose), antialias, size)


def _font(size: int) -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    try:
        return ImageFont.load_default(size=size)
    except (TypeError, OSError):  # Pillow without FreeType: the fixed bitmap font
        return ImageFont.load_default()


def draw_tools(spec: Puzzle | PuzzleSpec, size: int = 150, same_scale: bool = True,
               vertical: bool = True, gap: int = 8, color: Any = TOOL_COLOR,
               antialias: int = 2) -> Image.Image:
    r"""The tool panel: each tool centred in its own square box, with its name, in blue.

    Args:
        spec: the puzzle.
        size: side of each box, pixels.
        same_scale: draw all tools at one scale (the largest that fits every tool), so their
            relative sizes show as in the game; otherwise each tool is scaled to fill its box.
        vertical: stack the boxes top to bottom (else left to right).
        gap: pixels between boxes.
        color: the tools' colour.
        antialias: supersampling factor.

    Returns:
        An RGB image of ``size x (k * size + (k - 1) * gap)`` pixels for ``k`` tools
        (transposed if not ``vertical``).
    """
    spec = _spec_of(spec)
    names = spec.tool_names
    k = len(names)
    ss = antialias
    box = size * ss
    label_h = max(10, size // 9) * ss
    margin = max(4, size // 12) * ss
    inner = box - 2 * margin - label_h
    fill = to_rgba(color)
    extents = {}
    for name in names:
        pts = np.array([v for part in spec.tools[name] for v in part], dtype=float)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        extents[name] = (lo, hi, inner / max(float((hi - lo).max()), 1e-9))
    common = min(e[2] for e in extents.values())
    long_side = k * box + (k - 1) * gap * ss
    img = Image.new("RGB", (box, long_side) if vertical else (long_side, box), BACKGROUND)
    draw = ImageDraw.Draw(img, "RGBA")
    font = _font(int(label_h * 0.9))
    for i, name in enumerate(names):
        ox, oy = (0, i * (box + gap * ss)) if vertical else (i * (box + gap * ss), 0)
        draw.rectangle([ox, oy, ox + box - 1, oy + box - 1], outline=(128, 128, 128),
                       width=max(1, ss))
        draw.text((ox + margin // 2, oy + margin // 3), name, fill=(60, 60, 60), font=font)
        lo, hi, own = extents[name]
        sc = common if same_scale else own
        mid = (lo + hi) / 2
        cx, cy = ox + box / 2, oy + label_h + margin + inner / 2
        for part in spec.tools[name]:
            p = (np.array(part, dtype=float) - mid) * sc
            draw.polygon([(cx + x, cy - y) for x, y in p], fill=fill)
    final = (box // ss, long_side // ss) if vertical else (long_side // ss, box // ss)
    return _finish(img, ss, final)


def render_puzzle(puzzle: Puzzle | PuzzleSpec, path: str | Path | None = None,
                  scale: float = 1.0, tool_size: int | None = None, action: Any = None,
                  antialias: int = 2, palette: Palette | None = None) -> Image.Image:
    r"""The scene with the tool panel to its right, as the game presents a level (a puzzle
    without tools, such as a PHYRE task: the scene alone).

    Args:
        puzzle: the puzzle (a :class:`~puzzles.puzzle.Puzzle` or a spec).
        path: if given, the image is written there, in the format of its extension
            (:func:`image_format`: ``.png``, ``.jpg``, ...; PNG without one).
        scale: pixels per world unit of the scene.
        tool_size: side of each tool box (default: the three boxes span the scene's height).
        action: optionally draw what this action places, legal or not: an action of the
            puzzle's space for a :class:`~puzzles.puzzle.Puzzle` (a PHYRE ball ``(x, y, r)``),
            a tool placement ``(tool, x, y)`` or :class:`~puzzles.actions.Action` for a spec.
        antialias: supersampling factor.
        palette: the colour words (default the puzzle's family's, :func:`palette_of`).

    Returns:
        An RGB image ``W x H`` with ``H`` the scene's height and ``W`` the scene's width plus
        the panel's (if the puzzle has tools).

    Raises:
        ValueError: ``path`` has an extension Pillow cannot write (before anything is drawn).
    """
    spec = _spec_of(puzzle)
    fmt = None if path is None else image_format(path)  # a bad extension fails before drawing
    tool = _placement(puzzle, action)
    scene = draw_scene(puzzle, tool=tool, scale=scale, antialias=antialias, palette=palette)
    out = _ToolPanel(spec, scene.height, scale, tool_size, antialias).beside(scene) \
        if spec.tools else scene
    if path is not None:
        out.save(Path(path), format=fmt)
    return out


class _ToolPanel:
    r"""The tool panel sized for a scene ``height`` pixels high (the three boxes span it unless
    ``tool_size`` is given), pasted to the right of scenes."""

    def __init__(self, spec: PuzzleSpec, height: int, scale: float, tool_size: int | None,
                 antialias: int):
        k = max(len(spec.tools), 3)
        self.gap = max(4, round(10 * scale))
        if tool_size is None:
            tool_size = int(min(200 * scale, (height - (k - 1) * self.gap) / k))
        self.image = draw_tools(spec, size=tool_size, gap=self.gap, antialias=antialias)

    def beside(self, scene: Image.Image) -> Image.Image:
        panel = self.image
        out = Image.new("RGB", (scene.width + self.gap + panel.width,
                                max(scene.height, panel.height)), BACKGROUND)
        out.paste(scene, (0, 0))
        out.paste(panel, (scene.width + self.gap, 0))
        return out


IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".gif", ".bmp", ".tiff", ".webp")
"""The usual image extensions (any other that Pillow can write works too)."""


def image_format(path: str | Path) -> str:
    r"""The Pillow format an image file is written in, by its extension (none: PNG).

    Raises:
        ValueError: an extension Pillow cannot write, named with the file.
    """
    suffix = Path(path).suffix.lower()
    if not suffix:
        return "PNG"
    fmt = Image.registered_extensions().get(suffix)
    if fmt is None or fmt not in Image.SAVE:
        raise ValueError(f"{path}: cannot write an image with extension {suffix!r}; use "
                         f"{', '.join(IMAGE_EXTENSIONS)}")
    return fmt


GIF_SIZE = 300
"""Pixels on the longer side of a GIF's frames by default."""


def frame_every(puzzle: Puzzle | PuzzleSpec, per_second: float = 10.0) -> int:
    r"""Every how many recorded steps a frame is kept for about ``per_second`` frames per
    clock second (1 for Virtual Tools' 0.1 s clock step, 6 for PHYRE's 1/60 s; 1 for a spec
    without physics)."""
    physics = _physics_of(puzzle)
    if physics is None:
        return 1
    return max(1, round(1.0 / (per_second * physics.clock_step)))


def _placement(puzzle: Puzzle | PuzzleSpec, action: Any) -> Placement | None:
    """What ``action`` places, by the puzzle's action space (a bare spec: a tool placement)."""
    if action is None:
        return None
    if isinstance(puzzle, Puzzle):
        space = puzzle.action_space
        return space.placement(space.check(action))
    a = Action.coerce(action)
    return Placement(puzzle.tools[a.tool], a.x, a.y)


def rollout_frames(puzzle: Puzzle | PuzzleSpec, rollout: Rollout, scale: float = 0.5,
                   every: int | None = 1, label: bool = True, antialias: int = 1,
                   tools: bool = False, palette: Palette | None = None) -> list[Image.Image]:
    r"""The frames of a rollout: the scene at each recorded (``every``-th, and the last) step.

    Args:
        puzzle: the puzzle that produced ``rollout``.
        rollout: a recorded rollout (``positions`` ``T x n x 2``, ``angles`` ``T x n`` for its
            ``names``, the placed body :attr:`~puzzles.rollout.Rollout.placed` last). An
            illegal or unrecorded rollout gives one frame: the initial scene (with the
            attempted tool, for an illegal one).
        scale: pixels per world unit.
        every: keep every ``every``-th step (``None``: :func:`frame_every`, about ten frames
            per clock second).
        label: write the clock time (and the outcome on the last frame) in the corner.
        antialias: supersampling factor.
        tools: draw the tool panel to the right of the scene, as :func:`render_puzzle` does
            (nothing for a puzzle without tools).
        palette: the colour words (default the puzzle's family's, :func:`palette_of`).

    Returns:
        The RGB frames.
    """
    palette = palette_of(puzzle) if palette is None else palette
    spec, physics = _spec_of(puzzle), _physics_of(puzzle)
    every = frame_every(puzzle) if every is None else every
    placed = _placement(puzzle, rollout.action)
    if placed is not None and math.isfinite(placed.x) and math.isfinite(placed.y):
        scene = _SceneGeometry(spec, physics, placed.parts, (placed.x, placed.y),
                               palette=palette, tool_radius=placed.radius)
    else:
        scene = _SceneGeometry(spec, physics, palette=palette)
    size = (max(1, round(spec.world.width * scale)), max(1, round(spec.world.height * scale)))
    font = _font(max(10, round(size[1] / 25)))  # 12 px on a 300 px frame
    steps = len(rollout.times)
    idx = list(range(0, steps, max(1, every)))
    if steps and idx[-1] != steps - 1:
        idx.append(steps - 1)
    panel = _ToolPanel(spec, size[1], scale, None, antialias) if tools and spec.tools else None
    frames = []
    for i in idx or [None]:
        if i is None:
            poses, text = {}, f"{rollout.status}"
        else:
            poses = {n: (*rollout.positions[i, j], rollout.angles[i, j])
                     for j, n in enumerate(rollout.names)}
            text = f"t = {rollout.times[i]:.1f} s"
            if i == steps - 1:
                text += f"  {rollout.status}"
        img = _finish(scene.draw(poses, scale, antialias), antialias, size)
        if label:
            ImageDraw.Draw(img).text((4, 2), text, fill=(90, 90, 90), font=font)
        frames.append(img if panel is None else panel.beside(img))
    return frames


def render_rollout(puzzle: Puzzle | PuzzleSpec, rollout: Rollout, path: str | Path,
                   fps: float = 20, every: int | None = None, scale: float | None = None,
                   label: bool = True, tools: bool = False,
                   palette: Palette | None = None) -> Path:
    r"""Write an animated GIF of a rollout (see :func:`rollout_frames`).

    Args:
        puzzle: the puzzle that produced ``rollout``.
        rollout: the rollout, run with ``record=True``.
        path: where to write the GIF.
        fps: frames per second of playback.
        every: keep every ``every``-th recorded step (default :func:`frame_every`: about ten
            frames per clock second; Virtual Tools' clock records 10 steps per second, so
            every one, PHYRE's 60, so every sixth).
        scale: pixels per world unit (default: frames 300 px on their longer side; Virtual
            Tools' 600 x 600 worlds at 0.5).
        label: write the clock time in the corner.
        tools: draw the tool panel beside the scene (frames then wider than 300 px).
        palette: the colour words (default the puzzle's family's, :func:`palette_of`).

    Returns:
        The path written.
    """
    if scale is None:
        spec = _spec_of(puzzle)
        scale = GIF_SIZE / max(spec.world.width, spec.world.height)
    frames = rollout_frames(puzzle, rollout, scale=scale, every=every, label=label, tools=tools,
                            palette=palette)
    palette = frames[0].quantize(colors=32, method=Image.Quantize.MEDIANCUT)
    paletted = [f.quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
    path = Path(path)
    paletted[0].save(path, format="GIF", save_all=True, append_images=paletted[1:],
                     duration=max(1, round(1000 / fps)), loop=0, optimize=False)
    return path
