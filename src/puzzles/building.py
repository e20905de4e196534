r"""Building a pymunk space's bodies and shapes from a :class:`~puzzles.spec.PuzzleSpec`.

Objects are created and added to the space in the spec's order with the reference engine's
masses, moments and shapes (virtual-tools-backbone, pymunk 6.4.0); the order matters, as the
space's shape order affects the simulation. Polygons and balls are built
from recipes (vertices, mass, moment, centre, material) computed once per spec object while it
lives (a puzzle builds a world from the same spec for every rollout); the other kinds directly.
The placed tool or disc is built here too (:meth:`WorldBuilder.add_rigid_parts`,
:meth:`WorldBuilder.add_disc`); whether a placement is legal is :mod:`puzzles.world`'s.

Chipmunk aborts the interpreter on a body whose mass or moment is not positive and finite;
the spec's bounds keep them finite, and every body's mass and moment is checked here before it
reaches Chipmunk (:class:`~puzzles.spec.PuzzleFormatError` naming the object otherwise).
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Sequence
from dataclasses import dataclass

import pymunk as pm
from pymunk._chipmunk import lib as _cp

from puzzles import geometry
from puzzles.spec import PuzzleFormatError, PuzzleSpec

__all__ = ["COLTYPE_BLOCKED", "COLTYPE_PLACED", "COLTYPE_SENSOR", "COLTYPE_SOLID", "Entity",
           "WorldBuilder"]

COLTYPE_SOLID = 100
"""The collision type of the scene's solid shapes."""
COLTYPE_SENSOR = 101
"""The collision type of goal regions (goals' and containers' sensors)."""
COLTYPE_PLACED = 102
"""The collision type of the placed tool's or disc's shapes."""
COLTYPE_BLOCKED = 103
"""The collision type of the zones where nothing may be placed (sensors)."""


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
    # What pymunk's property setters call, without their Python layers (a world is built for
    # every rollout).
    handle = shape._shape
    _cp.cpShapeSetFriction(handle, friction)
    _cp.cpShapeSetElasticity(handle, elasticity)
    _cp.cpShapeSetCollisionType(handle, coltype)
    shape.name = name
    return shape


def _sensor(body: pm.Body, vertices, name: str, coltype: int) -> pm.Shape:
    shape = pm.Poly(body, [tuple(v) for v in vertices])
    shape.sensor = True
    shape.collision_type = coltype
    shape.name = name
    return shape


def _mass_error(puzzle: str, name: str, what: str) -> PuzzleFormatError:
    return PuzzleFormatError(f"puzzle {puzzle!r}: object {name!r} {what}; give it a density "
                             "and size whose mass and moment are positive finite numbers")


def _checked_body(puzzle: str, name: str, mass: float, moment: float) -> pm.Body:
    r"""A dynamic pymunk body, once its mass and moment are known to be positive and finite
    (Chipmunk aborts the interpreter otherwise).

    Raises:
        PuzzleFormatError: they are not (names the puzzle and the object).
    """
    _check_mass(puzzle, name, mass, moment)
    return pm.Body(mass, moment)


def _check_mass(puzzle: str, name: str, mass: float, moment: float) -> None:
    r"""Raise :class:`~puzzles.spec.PuzzleFormatError` (naming the puzzle and the object) unless
    the mass and moment are positive and finite."""
    for what, value in (("mass", mass), ("moment of inertia", moment)):
        if not (0 < value < math.inf):
            raise _mass_error(puzzle, name, f"has {what} {value!r}")


def _is_static(puzzle: str, name: str, density: float, mass: float) -> bool:
    r"""Whether an object is static: its mass is 0, and so is its density (a positive density
    whose mass rounds to 0 would silently pin the object in place).

    Raises:
        PuzzleFormatError: a positive density gives a mass of 0.
    """
    if mass != 0:
        return False
    if density != 0:
        raise _mass_error(puzzle, name, f"of density {density!r} has mass 0")
    return True


def _material(spec: PuzzleSpec, obj) -> tuple[float, float, float]:
    r"""``(density, friction, elasticity)`` of ``obj``: its own, else the world's defaults
    (density 0 for a static object)."""
    d = spec.world.defaults
    density = (obj.density if obj.density is not None else d.density) if obj.dynamic else 0.0
    friction = obj.friction if obj.friction is not None else d.friction
    elasticity = obj.elasticity if obj.elasticity is not None else d.elasticity
    return density, friction, elasticity


# ---- recipes: what building a polygon or ball takes that depends on the spec alone ---------
_RECIPES: dict[int, tuple[weakref.ReferenceType, tuple]] = {}


def _recipes(spec: PuzzleSpec) -> tuple:
    r"""The recipes of ``spec``'s objects (:func:`_recipe`), computed once per spec object while
    it lives: a puzzle builds a world from the same spec for every rollout. They depend on the
    spec alone (the physics' polygon radius is applied when building)."""
    key = id(spec)
    entry = _RECIPES.get(key)
    if entry is not None and entry[0]() is spec:
        return entry[1]
    recipes = tuple(_recipe(spec, obj) for obj in spec.objects)
    _RECIPES[key] = (weakref.ref(spec, lambda _, key=key: _RECIPES.pop(key, None)), recipes)
    return recipes


def _recipe(spec: PuzzleSpec, obj) -> tuple | None:
    r"""What building a polygon or ball takes that depends on the spec alone (``None`` for
    other kinds). Raises as building would (:class:`~puzzles.spec.PuzzleFormatError`)."""
    if obj.kind == "poly":
        return _poly_recipe(spec.name, obj, *_material(spec, obj))
    if obj.kind == "ball":
        return _ball_recipe(spec.name, obj, *_material(spec, obj))
    return None


def _poly_recipe(puzzle: str, obj, density, friction, elasticity) -> tuple:
    r"""``(vertices, mass, moment, centre, friction, elasticity)``: world vertices and
    ``None`` for mass, moment and centre when static, else vertices about the centroid."""
    verts = [(float(x), float(y)) for x, y in obj.vertices]
    mass = density * geometry.area(verts)
    if _is_static(puzzle, obj.name, density, mass):
        return verts, None, None, None, friction, elasticity
    cx, cy = geometry.centroid(verts)
    local = [(x - cx, y - cy) for x, y in verts]
    moment = pm.moment_for_poly(mass, local)
    _check_mass(puzzle, obj.name, mass, moment)  # Chipmunk would abort on them
    return local, mass, moment, (cx, cy), friction, elasticity


def _ball_recipe(puzzle: str, obj, density, friction, elasticity) -> tuple:
    r"""``(radius, centre, mass, moment, friction, elasticity)``, ``None`` for mass and
    moment when static."""
    r = float(obj.radius)
    mass = density * math.pi * r * r
    centre = tuple(obj.center)
    if _is_static(puzzle, obj.name, density, mass):
        return r, centre, None, None, friction, elasticity
    moment = pm.moment_for_circle(mass, 0, r)
    _check_mass(puzzle, obj.name, mass, moment)  # Chipmunk would abort on them
    return r, centre, mass, moment, friction, elasticity


class WorldBuilder:
    r"""Adds a spec's objects, zones and placed bodies to a pymunk space.

    Static objects' shapes go on the space's static body; dynamic objects get their own body,
    positioned at their centre. Every polygon of the scene is rounded by ``polygon_radius``
    (containers' wall quads excepted, as in the reference engine).

    Args:
        space: the space to add to (its gravity and solver settings are the caller's).
        spec: the puzzle whose objects and zones are built; also names the puzzle in errors.
        polygon_radius: the skin (px) of the scene's polygons
            (:attr:`puzzles.physics.Solver.polygon_radius`).

    Raises:
        PuzzleFormatError: (from the ``add_`` methods) a dynamic body's mass or moment is not
            positive and finite, or a positive density gives a mass of 0 (names the object).
    """

    __slots__ = ("space", "spec", "_static", "_poly_radius")

    def __init__(self, space: pm.Space, spec: PuzzleSpec, polygon_radius: float):
        self.space = space
        self.spec = spec
        self._static = space.static_body
        self._poly_radius = polygon_radius

    def add_objects(self, entities: dict[str, Entity]) -> None:
        r"""Add the spec's objects in order into the space and ``entities`` (by name): polygons
        and balls from their recipes (cached per spec), the other kinds directly."""
        for obj, recipe in zip(self.spec.objects, _recipes(self.spec), strict=True):
            if recipe is None:
                entity = self._add_object(obj)
            elif obj.kind == "poly":
                entity = self._make_poly(obj.name, recipe)
            else:
                entity = self._make_ball(obj.name, recipe)
            entities[obj.name] = entity

    def add_zones(self) -> None:
        r"""Add the spec's no-placement zones, as static sensors (:data:`COLTYPE_BLOCKED`)."""
        for zone in self.spec.zones:
            self.space.add(_sensor(self._static, zone.vertices, zone.name, COLTYPE_BLOCKED))

    def add_rigid_parts(
        self, name, polygons, density, friction, elasticity, coltype=COLTYPE_SOLID
    ) -> Entity:
        r"""Add convex ``polygons`` (world coordinates) as one rigid object: static shapes when
        ``density`` is 0, else one body at the parts' centroid (``kind`` ``"compound"``)."""
        polys = [[(float(x), float(y)) for x, y in p] for p in polygons]
        if density == 0:
            shapes = []
            for verts in polys:
                shape = _shape_common(
                    pm.Poly(self._static, verts, radius=self._poly_radius), name, friction,
                    elasticity, coltype,
                )
                self.space.add(shape)
                shapes.append(shape)
            return Entity(name, "compound", None, shapes)
        rigid = geometry.rigid_parts(polys)
        moment = 0.0
        for a, verts, off in zip(rigid.areas, rigid.locals, rigid.offsets, strict=True):
            moment += pm.moment_for_poly(density * a, verts, off)
        body = self._body(name, sum(rigid.areas) * density, moment)
        self.space.add(body)
        shapes = []
        for verts in rigid.parts:
            shape = _shape_common(pm.Poly(body, verts, radius=self._poly_radius), name, friction,
                                  elasticity, coltype)
            self.space.add(shape)
            shapes.append(shape)
        body.position = rigid.centre
        return Entity(name, "compound", body, shapes)

    def add_disc(self, name, radius, x, y, density, friction, elasticity,
                 coltype=COLTYPE_SOLID) -> Entity:
        r"""Add a dynamic disc of ``radius`` centred on ``(x, y)`` (``kind`` ``"ball"``)."""
        mass = density * math.pi * radius * radius
        body = _checked_body(self.spec.name, name, mass, pm.moment_for_circle(mass, 0, radius))
        shape = _shape_common(pm.Circle(body, radius), name, friction, elasticity, coltype)
        body.position = (x, y)
        self.space.add(body, shape)
        return Entity(name, "ball", body, [shape])

    def _body(self, name: str, mass: float, moment: float) -> pm.Body:
        return _checked_body(self.spec.name, name, mass, moment)

    def _add_object(self, obj) -> Entity:
        r"""Add an object of a kind without a recipe (goals, segments, compounds, ...)."""
        if obj.kind == "goal":
            sensor = _sensor(self._static, obj.vertices, obj.name, COLTYPE_SENSOR)
            self.space.add(sensor)
            return Entity(obj.name, "goal", None, [], sensor)
        return getattr(self, f"_add_{obj.kind}")(obj, *_material(self.spec, obj))

    def _make_poly(self, name: str, recipe: tuple) -> Entity:
        verts, mass, moment, centre, friction, elasticity = recipe
        if mass is None:
            shape = _shape_common(pm.Poly(self._static, verts, radius=self._poly_radius), name,
                                  friction, elasticity)
            self.space.add(shape)
            return Entity(name, "poly", None, [shape])
        body = pm.Body(mass, moment)
        shape = _shape_common(pm.Poly(body, verts, radius=self._poly_radius), name, friction,
                              elasticity)
        _cp.cpBodySetPosition(body._body, centre)  # what pymunk's position setter calls
        self.space.add(body, shape)
        return Entity(name, "poly", body, [shape])

    def _make_ball(self, name: str, recipe: tuple) -> Entity:
        r, centre, mass, moment, friction, elasticity = recipe
        if mass is None:
            shape = _shape_common(pm.Circle(self._static, r, centre), name, friction, elasticity)
            self.space.add(shape)
            return Entity(name, "ball", None, [shape])
        body = pm.Body(mass, moment)
        shape = _shape_common(pm.Circle(body, r, (0, 0)), name, friction, elasticity)
        _cp.cpBodySetPosition(body._body, centre)  # what pymunk's position setter calls
        self.space.add(body, shape)
        return Entity(name, "ball", body, [shape])

    def _add_segment(self, obj, density, friction, elasticity) -> Entity:
        r = obj.width / 2
        (ax, ay), (bx, by) = obj.a, obj.b
        length = math.hypot(bx - ax, by - ay)
        mass = density * r * (math.pi * r + 2 * length)
        if _is_static(self.spec.name, obj.name, density, mass):
            shape = _shape_common(
                pm.Segment(self._static, obj.a, obj.b, r), obj.name, friction, elasticity
            )
            self.space.add(shape)
            return Entity(obj.name, "segment", None, [shape])
        mx, my = (ax + bx) / 2.0, (ay + by) / 2.0
        v1, v2 = (ax - mx, ay - my), (bx - mx, by - my)
        body = self._body(obj.name, mass, pm.moment_for_segment(mass, v1, v2, 0))
        shape = _shape_common(pm.Segment(body, v1, v2, r), obj.name, friction, elasticity)
        body.position = (mx, my)
        self.space.add(body, shape)
        return Entity(obj.name, "segment", body, [shape])

    def _add_compound(self, obj, density, friction, elasticity) -> Entity:
        return self.add_rigid_parts(obj.name, obj.polygons, density, friction, elasticity)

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
        if not _is_static(self.spec.name, obj.name, density, density * area):
            body = self._body(obj.name, density * area, moment)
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
