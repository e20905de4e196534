"""A pymunk world built from a :class:`~puzzles.spec.PuzzleSpec`, stepped as the reference engine.

This module reproduces the physics of the virtual-tools-backbone engine (pymunk 6.4.0):
objects are created and added to the space in the same order and with the same masses, moments
and shapes; the clock advances 0.1 s per step while the physics runs ``floor(0.1 / substep)``
substeps plus the reference's remainder substep (11 substeps of 0.01 s); goal timers use the
float-accumulated clock; the legality check steps the space by 1e-6 s per tool part.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import pymunk as pm
from pymunk._chipmunk import lib as _cp

from puzzles import geometry
from puzzles.goals import GoalTracker, make_tracker
from puzzles.spec import PuzzleSpec

COLTYPE_SOLID = 100
COLTYPE_SENSOR = 101
COLTYPE_PLACED = 102
COLTYPE_BLOCKED = 103
COLTYPE_CHECKER = 104

TOOL_NAME = "PLACED"
SLEEP_TIME_THRESHOLD = 5.0
PLACEMENT_CHECK_STEP = 1e-6


@dataclass
class Entity:
    """The pymunk side of one scene object."""

    name: str
    kind: str
    body: pm.Body | None  # None for static objects
    shapes: list[pm.Shape]
    sensor: pm.Shape | None = None  # goal region of goals and containers

    @property
    def dynamic(self) -> bool:
        return self.body is not None

    def position(self) -> tuple[float, float]:
        return tuple(self.body.position)

    def contains(self, point: Sequence[float]) -> bool:
        """Whether ``point`` lies strictly inside the goal region."""
        return self.sensor.point_query(tuple(point)).distance < 0

    def local_points(self) -> tuple[list[tuple[float, float]], list[float]]:
        """Body-frame points of the solid shapes with the radius padding each one.

        Polygon vertices pad by 0; circle centres and segment ends pad by their radius. The
        object's box at any pose is the box of the transformed points grown by their pads.
        """
        points, pads = [], []
        for s in self.shapes:
            if isinstance(s, pm.Circle):
                pts, r = [s.offset], s.radius
            elif isinstance(s, pm.Segment):
                pts, r = [s.a, s.b], s.radius
            else:
                pts, r = s.get_vertices(), s.radius
            points += [tuple(p) for p in pts]
            pads += [r] * len(pts)
        return points, pads

    def bounding_box(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the object's solid shapes (as of the last step)."""
        boxes = [s.bb for s in self.shapes]
        return (
            min(b.left for b in boxes),
            min(b.bottom for b in boxes),
            max(b.right for b in boxes),
            max(b.top for b in boxes),
        )


def _shape_common(
    shape: pm.Shape, name: str, friction: float, elasticity: float, coltype: int = COLTYPE_SOLID
) -> pm.Shape:
    shape.friction = friction
    shape.elasticity = elasticity
    shape.collision_type = coltype
    shape.name = name
    return shape


def _sensor(body: pm.Body, vertices, name: str, coltype: int) -> pm.Shape:
    shape = pm.Poly(body, [tuple(v) for v in vertices])
    shape.sensor = True
    shape.collision_type = coltype
    shape.name = name
    return shape


@dataclass
class Simulation:
    r"""A live world: the pymunk space, its entities, the goal tracker and the clock.

    Args:
        spec: the puzzle.
        clock_step: seconds of clock per :meth:`step` (0.1 in Virtual Tools).
    """

    spec: PuzzleSpec
    clock_step: float = 0.1
    space: pm.Space = field(init=False)
    entities: dict[str, Entity] = field(init=False, default_factory=dict)
    tracker: GoalTracker = field(init=False)
    time: float = field(init=False, default=0.0)

    def __post_init__(self) -> None:
        w = self.spec.world
        self.space = pm.Space()
        self.space.gravity = (0, -w.gravity)
        self.space.sleep_time_threshold = SLEEP_TIME_THRESHOLD
        self._static = self.space.static_body
        for obj in self.spec.objects:
            self.entities[obj.name] = self._add_object(obj)
        for zone in self.spec.zones:
            self.space.add(_sensor(self._static, zone.vertices, zone.name, COLTYPE_BLOCKED))
        self.tracker = make_tracker(self.spec.goal, self)
        self._install_handlers()
        n_sub = int(math.floor(self.clock_step / w.substep))
        remainder = w.substep % self.clock_step
        self.substeps = [w.substep] * n_sub  # physics steps (s) per clock step
        if remainder / w.substep > 0.01:
            self.substeps.append(remainder)

    # ---- building -------------------------------------------------------------------------
    def _material(self, obj) -> tuple[float, float, float]:
        d = self.spec.world.defaults
        density = (obj.density if obj.density is not None else d.density) if obj.dynamic else 0.0
        friction = obj.friction if obj.friction is not None else d.friction
        elasticity = obj.elasticity if obj.elasticity is not None else d.elasticity
        return density, friction, elasticity

    def _add_object(self, obj) -> Entity:
        if obj.kind == "goal":
            sensor = _sensor(self._static, obj.vertices, obj.name, COLTYPE_SENSOR)
            self.space.add(sensor)
            return Entity(obj.name, "goal", None, [], sensor)
        density, friction, elasticity = self._material(obj)
        builder = {
            "poly": self._add_poly,
            "ball": self._add_ball,
            "segment": self._add_segment,
            "compound": self._add_compound,
            "container": self._add_container,
        }[obj.kind]
        return builder(obj, density, friction, elasticity)

    def _add_poly(self, obj, density, friction, elasticity, coltype=COLTYPE_SOLID) -> Entity:
        verts = [(float(x), float(y)) for x, y in obj.vertices]
        mass = density * geometry.area(verts)
        if mass == 0:
            shape = _shape_common(
                pm.Poly(self._static, verts), obj.name, friction, elasticity, coltype
            )
            self.space.add(shape)
            return Entity(obj.name, "poly", None, [shape])
        cx, cy = geometry.centroid(verts)
        local = [(x - cx, y - cy) for x, y in verts]
        body = pm.Body(mass, pm.moment_for_poly(mass, local))
        shape = _shape_common(pm.Poly(body, local), obj.name, friction, elasticity, coltype)
        body.position = (cx, cy)
        self.space.add(body, shape)
        return Entity(obj.name, "poly", body, [shape])

    def _add_ball(self, obj, density, friction, elasticity) -> Entity:
        r = float(obj.radius)
        mass = density * math.pi * r * r
        if mass == 0:
            shape = _shape_common(
                pm.Circle(self._static, r, tuple(obj.center)), obj.name, friction, elasticity
            )
            self.space.add(shape)
            return Entity(obj.name, "ball", None, [shape])
        body = pm.Body(mass, pm.moment_for_circle(mass, 0, r))
        shape = _shape_common(pm.Circle(body, r, (0, 0)), obj.name, friction, elasticity)
        body.position = tuple(obj.center)
        self.space.add(body, shape)
        return Entity(obj.name, "ball", body, [shape])

    def _add_segment(self, obj, density, friction, elasticity) -> Entity:
        r = obj.width / 2
        (ax, ay), (bx, by) = obj.a, obj.b
        length = math.hypot(bx - ax, by - ay)
        mass = density * r * (math.pi * r + 2 * length)
        if mass == 0:
            shape = _shape_common(
                pm.Segment(self._static, obj.a, obj.b, r), obj.name, friction, elasticity
            )
            self.space.add(shape)
            return Entity(obj.name, "segment", None, [shape])
        mx, my = (ax + bx) / 2.0, (ay + by) / 2.0
        v1, v2 = (ax - mx, ay - my), (bx - mx, by - my)
        body = pm.Body(mass, pm.moment_for_segment(mass, v1, v2, 0))
        shape = _shape_common(pm.Segment(body, v1, v2, r), obj.name, friction, elasticity)
        body.position = (mx, my)
        self.space.add(body, shape)
        return Entity(obj.name, "segment", body, [shape])

    def _add_compound(self, obj, density, friction, elasticity) -> Entity:
        return self._add_rigid_parts(obj.name, obj.polygons, density, friction, elasticity)

    def _add_rigid_parts(
        self, name, polygons, density, friction, elasticity, coltype=COLTYPE_SOLID
    ) -> Entity:
        polys = [[(float(x), float(y)) for x, y in p] for p in polygons]
        if density == 0:
            shapes = []
            for verts in polys:
                shape = _shape_common(
                    pm.Poly(self._static, verts), name, friction, elasticity, coltype
                )
                self.space.add(shape)
                shapes.append(shape)
            return Entity(name, "compound", None, shapes)
        cents = [geometry.centroid(v) for v in polys]
        locals_ = [[(x - c[0], y - c[1]) for x, y in v] for v, c in zip(polys, cents)]
        areas = [geometry.signed_area(v) for v in locals_]
        total = sum(areas)
        gx = sum(c[0] * a for c, a in zip(cents, areas)) / total
        gy = sum(c[1] * a for c, a in zip(cents, areas)) / total
        moment = 0.0
        parts = []
        for c, a, verts in zip(cents, areas, locals_):
            off = (c[0] - gx, c[1] - gy)
            moment += pm.moment_for_poly(density * a, verts, off)
            parts.append([(x + off[0], y + off[1]) for x, y in verts])
        body = pm.Body(total * density, moment)
        self.space.add(body)
        shapes = []
        for verts in parts:
            shape = _shape_common(pm.Poly(body, verts), name, friction, elasticity, coltype)
            self.space.add(shape)
            shapes.append(shape)
        body.position = (gx, gy)
        return Entity(name, "compound", body, shapes)

    def _add_container(self, obj, density, friction, elasticity) -> Entity:
        r = obj.wall_width / 2
        pts = [(float(x), float(y)) for x, y in obj.points]
        cx, cy = geometry.centroid(pts)
        if density != 0:
            pts = [(x - cx, y - cy) for x, y in pts]
        area = math.pi * r * r
        moment = 0.0
        for (x1, y1), (x2, y2) in zip(pts, pts[1:]):
            larea = 2 * r * math.hypot(x2 - x1, y2 - y1)
            area += larea
            moment += pm.moment_for_segment(larea * density, (x1, y1), (x2, y2), 0)
        body = None
        if density * area != 0:
            body = pm.Body(density * area, moment)
            self.space.add(body)
        owner = body or self._static
        shapes = []
        for quad in geometry.thick_polyline(pts, r):
            shape = _shape_common(pm.Poly(owner, quad), obj.name, friction, elasticity)
            self.space.add(shape)
            shapes.append(shape)
        sensor = _sensor(owner, pts, obj.name, COLTYPE_SENSOR)
        self.space.add(sensor)
        if body is not None:
            body.position = (cx, cy)
        return Entity(obj.name, "container", body, shapes, sensor)

    def _install_handlers(self) -> None:
        def begin(arb, space, data):
            a, b = arb.shapes
            self.tracker.region_enter(a.name, b.name)
            return True

        def separate(arb, space, data):
            a, b = arb.shapes
            self.tracker.region_leave(a.name, b.name)

        for solid in (COLTYPE_SOLID, COLTYPE_PLACED):
            h = self.space.add_collision_handler(solid, COLTYPE_SENSOR)
            h.begin, h.separate = begin, separate
        if not self.tracker.needs_contacts:
            return

        def touch_begin(arb, space, data):
            a, b = arb.shapes
            self.tracker.contact_begin(a.name, b.name)
            return True

        def touch_end(arb, space, data):
            a, b = arb.shapes
            self.tracker.contact_end(a.name, b.name)

        for solid in (COLTYPE_SOLID, COLTYPE_PLACED):
            h = self.space.add_collision_handler(solid, COLTYPE_SOLID)
            h.begin, h.separate = touch_begin, touch_end

    # ---- placing a tool -------------------------------------------------------------------
    def overlaps(self, vertices: Sequence[Sequence[float]], step: bool = True) -> bool:
        """Whether a convex polygon (world coordinates) overlaps any shape, sensors included.

        With ``step``, steps the space by 1e-6 s first, as the reference engine's check does.
        """
        probe = pm.Poly(pm.Body(1, 1), [tuple(v) for v in vertices])
        probe.collision_type = COLTYPE_CHECKER
        probe.sensor = True
        if step:
            self.space.step(PLACEMENT_CHECK_STEP)
        return len(self.space.shape_query(probe)) > 0

    def probe(self, parts: Sequence[Sequence[Sequence[float]]]) -> ToolProbe:
        """A reusable overlap check of a tool's parts (relative to its placement point)."""
        return ToolProbe(self, parts)

    def place_tool(self, parts: Sequence[Sequence[Sequence[float]]], x: float, y: float) -> bool:
        """Place a tool (convex parts relative to the placement point) if legal.

        Returns:
            Whether the placement was legal; only then is the tool added, as a dynamic compound
            with the world's default material.
        """
        w = self.spec.world
        if not (0 < x < w.width and 0 < y < w.height):
            return False
        placed = [geometry.translate(p, x, y) for p in parts]
        if any(self.overlaps(p) for p in placed):
            return False
        d = w.defaults
        self.entities[TOOL_NAME] = self._add_rigid_parts(
            TOOL_NAME, placed, d.density, d.friction, d.elasticity, COLTYPE_PLACED
        )
        return True

    # ---- running --------------------------------------------------------------------------
    def step(self) -> None:
        """Advance the clock by one step and the physics by its substeps.

        Calls Chipmunk's step directly: pymunk's wrapper only adds the bookkeeping for shapes
        added or removed inside callbacks, which no callback here does.
        """
        self.time += self.clock_step
        space = self.space._space
        for dt in self.substeps:
            _cp.cpSpaceStep(space, dt)

    def won(self) -> bool:
        return self.tracker.won(self.time)

    def dynamic_entities(self) -> list[Entity]:
        """Dynamic objects in puzzle order, then the tool if placed."""
        return [e for e in self.entities.values() if e.dynamic]

    def all_asleep(self) -> bool:
        return all(e.body.is_sleeping for e in self.dynamic_entities())

    def touching(self, name: str) -> frozenset[str]:
        """Names of the objects whose solid shapes overlap or touch those of ``name``.

        A Chipmunk shape query, i.e. only shapes whose boxes meet are tested: ``shapes_collide``
        on its own also reports distance-0 contacts between distant polygons whose edges lie on
        one line (e.g. Towers_A's ``BallGoalBlockHigh`` and ``RegBlockLL``, 30 px apart).
        """
        found = set()
        for shape in self.entities[name].shapes:
            for info in self.space.shape_query(shape):
                other = info.shape
                if other is not None and not other.sensor and other.name != name:
                    found.add(other.name)
        return frozenset(found)


class ToolProbe:
    r"""Overlap checks of one tool at many placement points on an unchanging world.

    :meth:`Simulation.overlaps` builds a new pymunk shape for every query; a probe builds one
    sensor shape per part on a free body and only moves the body, which answers the same
    question several times faster (Chipmunk's shape query updates the shape from its body's
    transform; translating by ``(x, y)`` gives the same vertices as
    :func:`~puzzles.geometry.translate`).
    """

    def __init__(self, sim: Simulation, parts: Sequence[Sequence[Sequence[float]]]):
        self.space = sim.space
        self.body = pm.Body(1, 1)
        self.shapes = []
        for part in parts:
            shape = pm.Poly(self.body, [tuple(v) for v in part])
            shape.collision_type = COLTYPE_CHECKER
            shape.sensor = True
            self.shapes.append(shape)

    def overlaps(self, x: float, y: float) -> bool:
        """Whether the tool placed at ``(x, y)`` overlaps any shape, sensors included."""
        self.body.position = (x, y)
        return any(self.space.shape_query(s) for s in self.shapes)
