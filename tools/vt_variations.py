r"""Puzzle variations: the reference templates, and a seeded generator of new scenes.

Build-time tooling, not part of the installed package: it made the 207 variations shipped in
``puzzles/families/vt/levels/variations/`` (``tools/build_library.py``), which load like any
other level. Run from a source checkout (``tools/`` on the path, as ``pytest`` puts it).

**Templates.** The virtual-tools-backbone ships 207 variation templates
(``trials/Original/<Level>/templates/*.json``). A template maps object names to
``{"prev": box, "new": box}`` with boxes ``[xmin, xmax, ymin, ymax]``, plus optional
``"links": {obj1: {obj2: [dx, dy]}}``. :func:`build_variation` builds a variation exactly as the
reference generator (``gen_puzzle_from_limits``) does, so that the result is the reference-built
level to the last bit:

1. Each listed object is mapped from its ``prev`` box onto its ``new`` box: polygon, goal,
   container and compound coordinates get an independent x and y scale plus a translation; a ball
   takes the centre of the new box and half its width as radius. The coordinates mapped are the
   ones the reference reads back from its built world: a polygon's or goal's vertices in the order
   the physics engine stores them, reversed (this may differ from the file's order); a
   compound's polygons in world coordinates; a static container's points, and a dynamic
   container's points relative to its centroid (the frame its templates' ``prev`` boxes are
   written in; we use whichever of the two frames ``prev`` matches best).
2. The world is rebuilt. Link sources are ordered by the integer-truncated boxes of the mapped
   scene (top edge descending, then left edge ascending, a stable sort). For each link, in that
   order, ``obj2`` is translated so that ``obj2.xmin - obj1.xmax == dx`` and
   ``obj2.ymin - obj1.ymax == dy``, measured on integer-truncated boxes (Python ``int``) of the
   current scene, which is rebuilt after every link.

Objects that are not listed keep their coordinates. Unlike the reference, which silently skips
template entries naming no object of the level (five templates of Towers_A/Towers_B name
``GoalBlockHigh``/``GoalBlockLow`` where the level has ``BallGoalBlockHigh``/``BallGoalBlockLow``),
:func:`build_variation` raises :class:`TemplateError` unless ``unknown_objects="ignore"``;
:func:`build_reference_variations` ignores them, as the reference did, and so reproduces its
levels for those templates. Further deviations, none of which any reference template
exercises: a link that moves a dynamic container translates its absolute points (the reference
would add the offset to its centroid-relative points); goals and segments have a link box (the
reference has none for them and fails); a segment's end points are mapped (its width kept; the
reference does not handle segments).

**Generator.** :func:`generate_variations` perturbs the sizes and positions of an original
level's objects at random (seeded), through the same builder, and keeps a scene only if it has
no new initial overlaps, is not solved without a tool, and some tool placement among a seeded
random sample solves it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from puzzles import geometry
from puzzles.actions import Action
from puzzles.families.vt.format import load_vt_level
from puzzles.puzzle import Puzzle
from puzzles.spec import (
    PuzzleFormatError,
    PuzzleSpec,
    SceneObject,
    parse_spec,
    read_json,
    save_spec,
)
from puzzles.world import Simulation

Point = tuple[float, float]
Box = tuple[float, float, float, float]  # xmin, xmax, ymin, ymax (the templates' order)

__all__ = [
    "Template",
    "TemplateError",
    "build_reference_variations",
    "build_variation",
    "find_solution",
    "find_solutions",
    "generate_variations",
    "initial_overlaps",
    "is_wall",
    "load_template",
    "parse_template",
    "random_template",
    "reference_base_level",
    "reference_templates",
    "scene_rejection",
    "variation_name",
]


class TemplateError(PuzzleFormatError):
    """A variation template that is malformed or does not fit its base level."""


# ---- templates ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Template:
    r"""A validated variation template.

    Attributes:
        boxes: object name -> ``(prev, new)`` boxes, in template order.
        links: ``(obj1, obj2, (dx, dy))`` in template order.
        ignored: template entries naming objects the base level does not have (only with
            ``unknown_objects="ignore"``).
        source: where the template came from (used in error messages).
    """

    boxes: dict[str, tuple[Box, Box]]
    links: list[tuple[str, str, Point]] = field(default_factory=list)
    ignored: list[str] = field(default_factory=list)
    source: str = "<template>"


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _parse_box(value: Any, source: str, path: str) -> Box:
    if not (isinstance(value, (list, tuple)) and len(value) == 4
            and all(_is_number(v) for v in value)):
        raise TemplateError(f"{source}: field '{path}' must be [xmin, xmax, ymin, ymax] "
                            f"(4 finite numbers), got {value!r}")
    x0, x1, y0, y1 = value
    if not (x1 > x0 and y1 > y0):
        raise TemplateError(f"{source}: field '{path}' is an empty or inverted box "
                            f"(needs xmin < xmax and ymin < ymax), got {list(value)!r}")
    return (x0, x1, y0, y1)


def parse_template(template: Any, base: PuzzleSpec, source: str = "<template>",
                   unknown_objects: Literal["error", "ignore"] = "error") -> Template:
    r"""Validate a template against its base level.

    Args:
        template: the template dictionary (as read from its JSON file).
        base: the level the template applies to.
        source: name of the template (a file path) for error messages.
        unknown_objects: ``"error"`` to reject entries naming objects the level lacks,
            ``"ignore"`` to skip them as the reference generator does.

    Returns:
        The parsed :class:`Template`.

    Raises:
        TemplateError: naming ``source`` and the offending field.
    """
    if unknown_objects not in ("error", "ignore"):
        raise ValueError(f"unknown_objects must be 'error' or 'ignore', got {unknown_objects!r}")
    if not isinstance(template, dict):
        raise TemplateError(f"{source}: a template must be a JSON object, "
                            f"got {type(template).__name__}")
    kinds = {o.name: o.kind for o in base.objects}
    ignored: list[str] = []

    def known(name: str, path: str) -> bool:
        if name in kinds:
            return True
        if unknown_objects == "ignore":
            ignored.append(name)
            return False
        raise TemplateError(f"{source}: field '{path}': level {base.name!r} has no object "
                            f"{name!r}; its objects are {sorted(kinds)}")

    boxes: dict[str, tuple[Box, Box]] = {}
    links: list[tuple[str, str, Point]] = []
    for name, entry in template.items():
        if name == "links":
            continue
        if not isinstance(entry, dict):
            raise TemplateError(f"{source}: field '{name}' must be an object with 'prev' and "
                                f"'new' boxes, got {entry!r}")
        extra = sorted(set(entry) - {"prev", "new"})
        if extra:
            raise TemplateError(f"{source}: field '{name}' has unknown keys {extra} "
                                "(expected 'prev' and 'new')")
        for key in ("prev", "new"):
            if key not in entry:
                raise TemplateError(f"{source}: missing field '{name}.{key}'")
        prev = _parse_box(entry["prev"], source, f"{name}.prev")
        new = _parse_box(entry["new"], source, f"{name}.new")
        if known(name, name):
            boxes[name] = (prev, new)
    raw_links = template.get("links", {})
    if not isinstance(raw_links, dict):
        raise TemplateError(f"{source}: field 'links' must be an object "
                            f"{{obj1: {{obj2: [dx, dy]}}}}, got {raw_links!r}")
    for obj1, targets in raw_links.items():
        if not isinstance(targets, dict):
            raise TemplateError(f"{source}: field 'links.{obj1}' must be an object "
                                f"{{obj2: [dx, dy]}}, got {targets!r}")
        for obj2, offset in targets.items():
            path = f"links.{obj1}.{obj2}"
            if not (isinstance(offset, (list, tuple)) and len(offset) == 2
                    and all(_is_number(v) for v in offset)):
                raise TemplateError(f"{source}: field '{path}' must be [dx, dy] "
                                    f"(2 finite numbers), got {offset!r}")
            if obj1 == obj2:
                raise TemplateError(f"{source}: field '{path}' links an object to itself")
            if known(obj1, f"links.{obj1}") and known(obj2, path):
                links.append((obj1, obj2, (offset[0], offset[1])))
    return Template(boxes, links, sorted(set(ignored)), source)


def load_template(path: str | Path) -> dict:
    """Read a template file (errors name the file)."""
    return read_json(path)


# ---- reading geometry back as the reference does --------------------------------------------


def _reversed_stored(shape, offset: Point | None = None) -> list[Point]:
    """A polygon shape's vertices as the engine stores them (its convex hull), reversed."""
    verts = shape.get_vertices()
    if offset is not None:
        verts = [v + offset for v in verts]
    return [(v.x, v.y) for v in reversed(verts)]


def _container_relative(points: Sequence[Point]) -> list[Point]:
    cx, cy = geometry.centroid(points)
    return [(float(x) - cx, float(y) - cy) for x, y in points]


class _Scene:
    """A spec with its built world, answering the reference's geometry queries."""

    def __init__(self, spec: PuzzleSpec):
        self.spec = spec
        self.sim = Simulation(spec)

    def read_back(self, name: str) -> SceneObject:
        r"""The object with its geometry as the reference reads it back from the built world:
        a polygon's or goal's stored vertices reversed, a dynamic compound's parts in world
        coordinates, anything else the file's coordinates as floats."""
        o = self.spec.object(name)
        e = self.sim.entities[name]
        if o.kind == "goal":
            return o.model_copy(update={"vertices": _reversed_stored(e.sensor)})
        if o.kind == "poly":
            pos = None if e.body is None else e.body.position
            return o.model_copy(update={"vertices": _reversed_stored(e.shapes[0], pos)})
        if o.kind == "compound" and e.body is not None:
            return o.model_copy(update={"polygons": o.world_parts()})
        return o.mapped(lambda x, y: (float(x), float(y)))

    def link_box(self, name: str) -> tuple[int, int, int, int]:
        """The reference's ``get_area_around_object(margin=0)``: int-truncated box."""
        o = self.read_back(name)
        if o.kind == "container":  # the walls' stored vertices, thickness included
            e = self.sim.entities[name]
            pos = None if e.body is None else e.body.position
            box = geometry.bounds([p for s in e.shapes for p in _reversed_stored(s, pos)])
        elif o.kind == "segment":
            r = o.width / 2
            x0, x1, y0, y1 = o.bounds()
            box = (x0 - r, x1 + r, y0 - r, y1 + r)
        else:
            box = o.bounds()
        return tuple(int(v) for v in box)


def _box_map(prev: Box, new: Box) -> Callable[[float, float], Point]:
    """The map of box ``prev`` onto box ``new`` (independent x and y scales)."""
    ox0, ox1, oy0, oy1 = prev
    nx0, nx1, ny0, ny1 = new
    ow, oh, nw, nh = ox1 - ox0, oy1 - oy0, nx1 - nx0, ny1 - ny0
    return lambda x, y: ((x - ox0) / ow * nw + nx0, (y - oy0) / oh * nh + ny0)


def _box_distance(a: Box, b: Sequence[float]) -> float:
    return max(abs(u - v) for u, v in zip(a, b, strict=True))


def _mapped(scene: _Scene, name: str, prev: Box, new: Box) -> SceneObject:
    """The object mapped from box ``prev`` onto box ``new`` (step 1 of the module docstring)."""
    o = scene.read_back(name)
    if o.kind == "ball":
        nx0, nx1, ny0, ny1 = new
        return o.model_copy(update={"center": ((nx0 + nx1) / 2, (ny0 + ny1) / 2),
                                    "radius": (nx1 - nx0) / 2})
    if o.kind == "container" and o.dynamic:
        # the reference's templates give dynamic containers' boxes in this frame
        rel = _container_relative(o.points)
        if _box_distance(prev, geometry.bounds(rel)) < _box_distance(prev, o.bounds()):
            o = o.model_copy(update={"points": rel})
    return o.mapped(_box_map(prev, new))


def _replace(spec: PuzzleSpec, obj: SceneObject) -> PuzzleSpec:
    objects = [obj if o.name == obj.name else o for o in spec.objects]
    return spec.model_copy(update={"objects": objects})


def build_variation(base: PuzzleSpec, template: dict | Template, name: str,
                    source: str = "<template>",
                    unknown_objects: Literal["error", "ignore"] = "error") -> PuzzleSpec:
    r"""Build a variation of ``base`` from a template, as the reference generator does.

    Args:
        base: the original level.
        template: the template dictionary (or an already parsed :class:`Template`).
        name: name of the new puzzle.
        source: name of the template for error messages (e.g. its file path).
        unknown_objects: what to do with template entries naming objects ``base`` lacks:
            ``"error"`` (default) or ``"ignore"`` (the reference generator's behaviour).

    Returns:
        The variation: ``base`` with the listed objects mapped onto their new boxes and the
        linked objects moved to their offsets (tools, zones, goal and description unchanged).

    Raises:
        TemplateError: if the template is malformed, names unknown objects, or yields an
            invalid puzzle; the message names ``source`` and the field.
    """
    t = template if isinstance(template, Template) else parse_template(
        template, base, source, unknown_objects)
    source = t.source
    spec = base.model_copy(update={"name": name})
    scene = _Scene(spec)
    for obj, (prev, new) in t.boxes.items():
        spec = _replace(spec, _mapped(scene, obj, prev, new))
    scene = _Scene(spec)
    if t.links:
        sources = list(dict.fromkeys(obj1 for obj1, _, _ in t.links))
        first = {o: scene.link_box(o) for o in sources}
        sources.sort(key=lambda o: first[o][3], reverse=True)
        sources.sort(key=lambda o: first[o][0])
        for obj1 in sources:
            for src, obj2, (dx, dy) in t.links:
                if src != obj1:
                    continue
                b1, b2 = scene.link_box(obj1), scene.link_box(obj2)
                shift_x, shift_y = dx - (b2[0] - b1[1]), dy - (b2[2] - b1[3])
                spec = _replace(spec, scene.read_back(obj2).translated(shift_x, shift_y))
                scene = _Scene(spec)
    try:
        return parse_spec(spec.model_dump(), source=f"{source} (variation {name!r})")
    except PuzzleFormatError as err:
        raise TemplateError(str(err)) from None


# ---- the reference's 207 variations ---------------------------------------------------------


def _reference_levels(ref: Path) -> Path:
    return Path(ref) / "virtual-tools-backbone" / "virtualtools" / "trials" / "Original"


def reference_base_level(ref: Path, level: str) -> PuzzleSpec:
    """An original level from the reference data (Launch_B: the corrected copy)."""
    path = _reference_levels(ref) / f"{level}.json"
    if level == "Launch_B":
        path = Path(ref) / "vt-outcomes" / "Launch_B.corrected.json"
    return load_vt_level(path, name=level)


def reference_templates(ref: Path) -> list[tuple[str, Path]]:
    """``(level, template path)`` for every reference template, by level then file name."""
    from puzzles.families.vt.library import ORIGINAL_LEVELS

    out = []
    for level in sorted(ORIGINAL_LEVELS):
        for path in sorted((_reference_levels(ref) / level / "templates").glob("*.json")):
            out.append((level, path))
    return out


def variation_name(level: str, template_path: str | Path) -> str:
    """The library name of a reference variation: ``<Level>_<template stem>``."""
    return f"{level}_{Path(template_path).stem}"


def build_reference_variations(ref: Path, out_dir: Path) -> list[str]:
    r"""Build every reference template's variation and save it in the project's format.

    Template entries naming objects a level lacks are skipped, as the reference generator
    skips them (see the module docstring).

    Args:
        ref: the reference data directory (``shared/reference``).
        out_dir: where to write ``<Level>_<template-stem>.json``; created if needed. Stale
            ``*.json`` files there that are not rebuilt are removed.

    Returns:
        The names of the variations written, sorted.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    bases: dict[str, PuzzleSpec] = {}
    names = []
    for level, path in reference_templates(ref):
        if level not in bases:
            bases[level] = reference_base_level(ref, level)
        name = variation_name(level, path)
        spec = build_variation(bases[level], load_template(path), name, source=str(path),
                               unknown_objects="ignore")
        save_spec(spec, out_dir / f"{name}.json")
        names.append(name)
    for stale in set(p.stem for p in out_dir.glob("*.json")) - set(names):
        (out_dir / f"{stale}.json").unlink()
    return sorted(names)


# ---- the generator --------------------------------------------------------------------------


def is_wall(obj: Any) -> bool:
    """Whether an object is one of a level's border walls (Virtual Tools names them ``_...``)."""
    return obj.name.startswith("_")


def _overlapping(sim: Simulation, tolerance: float, only: str | None = None
                 ) -> set[frozenset[str]]:
    ents = [e for e in sim.entities.values() if e.shapes]
    boxes = {}
    for e in ents:  # cache_bb: a new body's shapes have stale boxes until the first step
        bbs = [s.cache_bb() for s in e.shapes]
        boxes[e.name] = (min(b.left for b in bbs), min(b.bottom for b in bbs),
                         max(b.right for b in bbs), max(b.top for b in bbs))
    firsts = [e for e in ents if e.name == only] if only is not None else ents
    pairs: set[frozenset[str]] = set()
    for i, a in enumerate(firsts):
        for b in ents if only is not None else ents[i + 1:]:
            if b is a:
                continue
            (ax0, ay0, ax1, ay1), (bx0, by0, bx1, by1) = boxes[a.name], boxes[b.name]
            if ax0 > bx1 or bx0 > ax1 or ay0 > by1 or by0 > ay1:
                continue
            if any(_penetration(sa, sb) > tolerance for sa in a.shapes for sb in b.shapes):
                pairs.add(frozenset((a.name, b.name)))
    return pairs


def _penetration(a: Any, b: Any) -> float:
    """How deep two shapes overlap (px; 0 if apart or touching).

    Both argument orders are asked: pymunk 6.4 reports a polygon-circle contact's depth with
    a positive distance when the polygon comes first.
    """
    depths = [-p.distance for s, t in ((a, b), (b, a)) for p in s.shapes_collide(t).points]
    return max(depths, default=0.0)


def initial_overlaps(spec: PuzzleSpec, tolerance: float = 0.5) -> set[frozenset[str]]:
    r"""Pairs of objects whose solid shapes overlap in the built world, before any step.

    Args:
        spec: the puzzle.
        tolerance: penetration depth (px) up to which shapes merely touch.

    Returns:
        The overlapping pairs, as ``frozenset({a, b})``. Goal regions (sensors) never overlap.
    """
    return _overlapping(Simulation(spec), tolerance)


def _hint_boxes(spec: PuzzleSpec) -> list[Box]:
    return [geometry.bounds(h) for h in spec.placement_hints]


def _random_position(rng: np.random.Generator, spec: PuzzleSpec) -> Point:
    hints = _hint_boxes(spec)
    if hints:
        areas = np.array([(b[1] - b[0]) * (b[3] - b[2]) for b in hints], dtype=float)
        x0, x1, y0, y1 = hints[int(rng.choice(len(hints), p=areas / areas.sum()))]
    else:
        x0, x1, y0, y1 = 0.0, spec.world.width, 0.0, spec.world.height
    return (round(float(rng.uniform(x0, x1)), 2), round(float(rng.uniform(y0, y1)), 2))


def find_solutions(spec: PuzzleSpec, checks: int, rng: np.random.Generator,
                   candidate_actions: Sequence[Any] = (), limit: int = 1,
                   max_draws_per_check: int = 50) -> list[Action]:
    r"""Look for solving tool placements: the given candidates first, then random legal ones.

    Args:
        spec: the puzzle.
        checks: ``K``, the number of random legal placements tried; the tools take turns
            (placement ``k`` uses tool ``k mod 3``).
        rng: source of the random positions (uniform in the placement hints if the level has
            them, else in the whole world; rounded to 0.01 px).
        candidate_actions: actions tried first (e.g. known solutions of the base level);
            those naming tools the puzzle lacks are skipped.
        limit: stop after this many solutions.
        max_draws_per_check: illegal draws allowed per check before moving on to the next.

    Returns:
        Up to ``limit`` solving actions, in the order found.
    """
    puzzle = Puzzle(spec)
    found: list[Action] = []
    for a in candidate_actions:
        a = Action.coerce(a)
        if a.tool in spec.tools and puzzle.run(a, record=False).solved:
            found.append(a)
            if len(found) >= limit:
                return found
    tools = spec.tool_names
    for k in range(checks):
        tool = tools[k % len(tools)]
        for _ in range(max_draws_per_check):
            a = Action(tool, *_random_position(rng, spec))
            r = puzzle.run(a, record=False)
            if r.legal:
                if r.solved:
                    found.append(a)
                    if len(found) >= limit:
                        return found
                break
    return found


def find_solution(spec: PuzzleSpec, checks: int, rng: np.random.Generator,
                  candidate_actions: Sequence[Any] = ()) -> Action | None:
    r"""The first solving placement :func:`find_solutions` finds, or ``None``."""
    found = find_solutions(spec, checks, rng, candidate_actions, limit=1)
    return found[0] if found else None


def scene_rejection(spec: PuzzleSpec, allowed_overlaps: set[frozenset[str]] = frozenset(),
                    overlap_tolerance: float = 0.5,
                    allow_static_overlaps: bool = False) -> str | None:
    r"""Why a scene is unfit before any search (``None`` if it is fit).

    Args:
        spec: the scene.
        allowed_overlaps: object pairs that may overlap (those already overlapping in the base
            level, e.g. a table sunk into the floor wall).
        overlap_tolerance: see :func:`initial_overlaps`.
        allow_static_overlaps: ignore overlaps between two static objects.

    Returns:
        ``"overlap: a/b"`` for a new initial overlap, ``"solved without a tool"`` if the
        no-action run wins, else ``None``.
    """
    new = initial_overlaps(spec, overlap_tolerance) - allowed_overlaps
    if allow_static_overlaps:
        dynamic = {o.name for o in spec.objects if getattr(o, "dynamic", False)}
        new = {pair for pair in new if pair & dynamic}
    new = sorted(sorted(p) for p in new)
    if new:
        return "overlap: " + ", ".join("/".join(p) for p in new)
    if Puzzle(spec).baseline.solved:
        return "solved without a tool"
    return None


def _place_axis(lo: float, hi: float, size: float, shift: float, limit: float, margin: float,
                anchor: bool) -> tuple[float, float]:
    """New ``(lo, hi)`` on one axis: scaled to ``size``, shifted, kept in ``[0, limit]``."""
    at_lo, at_hi = anchor and lo <= margin, anchor and hi >= limit - margin
    if at_lo and at_hi:
        return lo, hi
    if at_lo:
        return lo, lo + min(size, limit - margin - lo)
    if at_hi:
        return hi - min(size, hi - margin), hi
    size = min(size, limit - 2 * margin)
    centre = (lo + hi) / 2 + shift
    new_lo = min(max(centre - size / 2, margin), limit - margin - size)
    return new_lo, new_lo + size


def _random_box(obj: Any, rng: np.random.Generator, world: tuple[float, float],
                position_jitter: float, scale_jitter: float, anchor_edges: bool,
                margin: float) -> Box | None:
    x0, x1, y0, y1 = obj.bounds()
    if x1 - x0 <= 0 or y1 - y0 <= 0:  # a straight horizontal or vertical segment
        return None
    sx, sy = (1 + rng.uniform(-scale_jitter, scale_jitter, size=2)).tolist()
    dx, dy = rng.uniform(-position_jitter, position_jitter, size=2).tolist()
    if obj.kind == "ball":
        sy = sx
    nx = _place_axis(x0, x1, (x1 - x0) * sx, dx, world[0], margin, anchor_edges)
    ny = _place_axis(y0, y1, (y1 - y0) * sy, dy, world[1], margin, anchor_edges)
    if obj.kind == "ball":  # keep it round: the smaller side wins, centred in the box
        r = min(nx[1] - nx[0], ny[1] - ny[0]) / 2
        cx, cy = (nx[0] + nx[1]) / 2, (ny[0] + ny[1]) / 2
        nx, ny = (cx - r, cx + r), (cy - r, cy + r)
    return (nx[0], nx[1], ny[0], ny[1])


def _bad_overlaps(spec: PuzzleSpec, name: str, allowed: set[frozenset[str]], tolerance: float,
                  allow_static_overlaps: bool) -> set[frozenset[str]]:
    bad = _overlapping(Simulation(spec), tolerance, only=name) - allowed
    if allow_static_overlaps:
        dynamic = {o.name for o in spec.objects if getattr(o, "dynamic", False)}
        bad = {pair for pair in bad if pair & dynamic}
    return bad


def random_template(base: PuzzleSpec, rng: np.random.Generator, objects: Sequence[str],
                    position_jitter: float = 40.0, scale_jitter: float = 0.25,
                    anchor_edges: bool = True, margin: float = 2.0, tries_per_object: int = 8,
                    overlap_tolerance: float = 0.5, allow_static_overlaps: bool = False,
                    allowed_overlaps: set[frozenset[str]] | None = None) -> dict:
    r"""A random template for ``base`` (the perturbation step of :func:`generate_variations`).

    The objects are visited in a random order. Each gets up to ``tries_per_object`` random new
    boxes (see :func:`generate_variations`); the first that creates no new overlap with the
    scene as changed so far is kept, and if none does the object stays as it is.

    Args:
        base: the level.
        rng: the random source.
        objects: names of the objects to perturb.
        position_jitter: largest shift of an object's box centre along each axis, px.
        scale_jitter: largest relative change of each side of an object's box.
        anchor_edges: keep box sides lying on the world's edges in place.
        margin: distance (px) kept from the world's edges by moved box sides.
        tries_per_object: random boxes tried per object.
        overlap_tolerance: penetration depth (px) counted as an overlap.
        allow_static_overlaps: let static objects overlap each other (they do not interact).
        allowed_overlaps: pairs that may overlap (default: those overlapping in ``base``).

    Returns:
        A template dictionary ``{name: {"prev": box, "new": box}}`` for :func:`build_variation`.
    """
    if allowed_overlaps is None:
        allowed_overlaps = initial_overlaps(base, overlap_tolerance)
    world = (base.world.width, base.world.height)
    scene = _Scene(base)
    current = {o.name: o for o in base.objects}
    template: dict[str, dict] = {}
    for k in rng.permutation(len(objects)).tolist():
        name = objects[k]
        obj = base.object(name)
        prev = obj.bounds()
        for _ in range(tries_per_object):
            new = _random_box(obj, rng, world, position_jitter, scale_jitter, anchor_edges,
                              margin)
            if new is None:
                break
            moved = _mapped(scene, name, prev, new)
            trial = base.model_copy(update={"objects": list({**current, name: moved}.values())})
            if not _bad_overlaps(trial, name, allowed_overlaps, overlap_tolerance,
                                 allow_static_overlaps):
                current[name] = moved
                template[name] = {"prev": list(prev), "new": list(new)}
                break
    return template


def generate_variations(base: PuzzleSpec, n: int, seed: int, *,
                        position_jitter: float = 40.0, scale_jitter: float = 0.25,
                        solvable_checks: int = 40, candidate_actions: Sequence[Any] = (),
                        base_solutions: int = 3, base_search: int = 200,
                        objects: Sequence[str] | None = None, anchor_edges: bool = True,
                        margin: float = 2.0, tries_per_object: int = 8,
                        overlap_tolerance: float = 0.5, allow_static_overlaps: bool = False,
                        max_attempts: int | None = None) -> list[PuzzleSpec]:
    r"""Seeded random variations of a level, for training.

    A candidate scene perturbs the selected objects one at a time, in a random order
    (:func:`random_template`): an object's bounding box gets each side scaled by a factor in
    ``[1 - scale_jitter, 1 + scale_jitter]`` (a ball one factor, staying round) and its centre
    shifted by up to ``position_jitter`` px along each axis, and is kept inside the world
    (``margin`` px from its edges). With ``anchor_edges``, a box side lying on the world's edge
    stays there (tables stay on the floor) and a box spanning the world along an axis keeps that
    axis. The object is mapped onto its new box as templates map objects
    (:func:`build_variation`). Up to ``tries_per_object`` boxes are drawn per object and the
    first that overlaps nothing new is kept (else the object is left unchanged). A candidate is
    then rejected if

    1. solid shapes of two objects overlap (deeper than ``overlap_tolerance``) and did not
       overlap in ``base`` (:func:`initial_overlaps`; static pairs are exempt with
       ``allow_static_overlaps``),
    2. the no-action run solves it (``Puzzle(spec).baseline.solved``), or
    3. no placement tried solves it: first ``candidate_actions``, then up to ``base_solutions``
       solutions of ``base`` itself (found once, among ``base_search`` seeded random legal
       placements), then ``solvable_checks`` seeded random legal placements, the tools taking
       turns (:func:`find_solutions`). This is a cheap filter: a rejected scene may still have
       rare solutions, and the accepted scenes lean towards the easier ones.

    Candidate ``j`` draws from ``numpy.random.default_rng([seed, j, 0])`` and its solvability
    search from ``default_rng([seed, j, 1])``; the search on ``base`` draws from
    ``default_rng([seed, 0, 2])``. The same arguments give the same puzzles.
    Each candidate costs a few ms to build and check, plus up to ``solvable_checks`` rollouts
    (2-20 ms each) if no placement solves it.

    Args:
        base: the level to vary.
        n: number of puzzles wanted.
        seed: the random seed.
        position_jitter: largest shift of an object's box centre along each axis, px.
        scale_jitter: largest relative change of each side of an object's box, in ``[0, 1)``.
        solvable_checks: ``K``, random legal placements tried per candidate.
        candidate_actions: placements tried first on every candidate (e.g. known solutions of
            the base level).
        base_solutions: solutions of ``base`` to look for and try on every candidate (0: none).
        base_search: random legal placements tried on ``base`` to find them.
        objects: names of the objects to perturb; default every object but the border walls
            (:func:`is_wall`).
        anchor_edges: keep box sides lying on the world's edges in place.
        margin: distance (px) kept from the world's edges by moved box sides.
        tries_per_object: random boxes tried per object before leaving it unchanged.
        overlap_tolerance: penetration depth (px) counted as an overlap.
        allow_static_overlaps: let static objects overlap each other (they do not interact).
        max_attempts: candidates tried before giving up (default ``50 * n + 50``).

    Returns:
        ``n`` puzzles named ``f"{base.name}_gen{seed}_{i}"``.

    Raises:
        RuntimeError: if ``max_attempts`` candidates do not give ``n`` puzzles.
        KeyError: if ``objects`` names an object ``base`` lacks.
    """
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}")
    if not 0 <= scale_jitter < 1:
        raise ValueError(f"scale_jitter must be in [0, 1), got {scale_jitter}")
    names = [o.name for o in base.objects if not is_wall(o)] if objects is None else list(objects)
    for name in names:
        base.object(name)
    allowed = initial_overlaps(base, overlap_tolerance)
    attempts = 50 * n + 50 if max_attempts is None else max_attempts
    tries = [Action.coerce(a) for a in candidate_actions]
    if base_solutions > 0 and n > 0:
        tries += find_solutions(base, base_search, np.random.default_rng([seed, 0, 2]),
                                limit=base_solutions)
    out: list[PuzzleSpec] = []
    for j in range(attempts):
        if len(out) == n:
            break
        template = random_template(
            base, np.random.default_rng([seed, j, 0]), names, position_jitter=position_jitter,
            scale_jitter=scale_jitter, anchor_edges=anchor_edges, margin=margin,
            tries_per_object=tries_per_object, overlap_tolerance=overlap_tolerance,
            allow_static_overlaps=allow_static_overlaps, allowed_overlaps=allowed)
        name = f"{base.name}_gen{seed}_{len(out)}"
        try:
            spec = build_variation(base, template, name, source=f"generated candidate {j}")
        except PuzzleFormatError:
            continue
        if scene_rejection(spec, allowed, overlap_tolerance, allow_static_overlaps) is not None:
            continue
        if find_solution(spec, solvable_checks, np.random.default_rng([seed, j, 1]),
                         tries) is None:
            continue
        out.append(spec)
    if len(out) < n:
        raise RuntimeError(f"generated only {len(out)} of {n} variations of {base.name!r} in "
                           f"{attempts} attempts; loosen the jitter or raise max_attempts")
    return out
