"""A pymunk world built from a :class:`~puzzles.spec.PuzzleSpec` and run by a
:class:`~puzzles.physics.Physics`.

Objects are created and added to the space in the spec's order with the reference engine's
masses, moments and shapes (virtual-tools-backbone, pymunk 6.4.0); each clock step advances the
float-accumulated clock by ``physics.clock_step`` and runs the substeps of
``physics.substep_rule``; goal timers read that clock; a placement is checked as
``physics.placement`` says (with Virtual Tools' rule the space is stepped by a hair before each
part's overlap test, as the reference does). The overlap tests and the touching query are the
shape queries of :mod:`puzzles.probes`; the loop that runs a built world into a rollout is
:func:`puzzles.stepping.simulate`.

Chipmunk aborts the interpreter on a body whose mass or moment is not positive and finite;
the spec's bounds keep them finite, and every body's mass and moment is checked here before it
reaches Chipmunk (:class:`~puzzles.spec.PuzzleFormatError` naming the object otherwise).
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import pymunk as pm
from pymunk._chipmunk import ffi as _cp_ffi
from pymunk._chipmunk import lib as _cp

from puzzles import geometry
from puzzles.actions import Placement
from puzzles.goals import GoalTracker, make_tracker
from puzzles.physics import Physics
from puzzles.probes import COLTYPE_CHECKER, DiscProbe, SolidQuery, ToolProbe, _ShapeHits
from puzzles.spec import MAX_COORDINATE, PuzzleFormatError, PuzzleSpec, within_bounds

COLTYPE_SOLID = 100
COLTYPE_SENSOR = 101
COLTYPE_PLACED = 102
COLTYPE_BLOCKED = 103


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


_RECIPES: dict[int, tuple[weakref.ReferenceType, tuple]] = {}


def _recipes(sim: Simulation) -> tuple:
    r"""The recipes of ``sim.spec``'s objects (:meth:`Simulation._recipe`), computed once per
    spec object while it lives: a puzzle builds a world from the same spec for every rollout.
    They depend on the spec alone (the physics' polygon radius is applied when building)."""
    spec = sim.spec
    key = id(spec)
    entry = _RECIPES.get(key)
    if entry is not None and entry[0]() is spec:
        return entry[1]
    recipes = tuple(sim._recipe(obj) for obj in spec.objects)
    _RECIPES[key] = (weakref.ref(spec, lambda _, key=key: _RECIPES.pop(key, None)), recipes)
    return recipes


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


def resolve_physics(spec: PuzzleSpec, physics: Physics | None) -> Physics:
    r"""``physics``, else the spec's own.

    Raises:
        ValueError: neither is given (names the puzzle and the remedy).
    """
    physics = physics if physics is not None else spec.physics
    if physics is None:
        raise ValueError(f"puzzle {spec.name!r} states no physics: give it a 'physics' section "
                         "or pass physics=... (Virtual Tools: "
                         "puzzles.families.vt.physics.VT_PHYSICS)")
    if not isinstance(physics, Physics):
        raise ValueError(f"physics must be a puzzles.physics.Physics, got {physics!r}")
    return physics


@dataclass
class Simulation:
    r"""A live world: the pymunk space, its entities, the goal tracker and the clock.

    Args:
        spec: the puzzle.
        physics: the run rules; default the spec's own (``spec.physics``).

    Raises:
        ValueError: no physics is given and the spec has none.
    """

    spec: PuzzleSpec
    physics: Physics | None = None
    space: pm.Space = field(init=False)
    entities: dict[str, Entity] = field(init=False, default_factory=dict)
    tracker: GoalTracker = field(init=False)
    time: float = field(init=False, default=0.0)
    placed: str | None = field(init=False, default=None)
    _handles: tuple | None = field(init=False, default=None, repr=False)
    # The compiled rollout loop stepping this world, if one is (``puzzles.rollout``): while it
    # runs it holds the clock (``sim_time``), and the goal callbacks set its ``events``.
    _loop: Any = field(init=False, default=None, repr=False)
    # A touch goal's contact callbacks as installed, for the compiled loop to stand in for:
    # (touch_begin, touch_end, collision type pairs, restitution threshold or None).
    _touch: tuple | None = field(init=False, default=None, repr=False)

    def __post_init__(self) -> None:
        self.physics = resolve_physics(self.spec, self.physics)
        w = self.spec.world
        self.clock_step = self.physics.clock_step
        self.space = pm.Space()
        self.space.gravity = (0, -w.gravity)
        self.space.sleep_time_threshold = self.physics.sleep_threshold
        solver = self.physics.solver
        self._poly_radius = solver.polygon_radius
        for setting in ("iterations", "collision_slop", "collision_bias"):
            value = getattr(solver, setting)
            if value is not None:  # None keeps Chipmunk's default, bit for bit
                setattr(self.space, setting, value)
        self._static = self.space.static_body
        self._add_objects()
        for zone in self.spec.zones:
            self.space.add(_sensor(self._static, zone.vertices, zone.name, COLTYPE_BLOCKED))
        self.tracker = make_tracker(self.spec.goal, self._clock, self._centre_inside,
                                    self.clock_step, self._ball_gap)
        self._install_handlers()
        self.substeps = self.physics.substeps(w.substep)  # physics steps (s) per clock step

    def _ball_gap(self, a: str, b: str) -> Callable[[], float] | None:
        """A function giving the gap (px) between two objects that are single balls centred
        on their bodies (None for any other pair)."""
        ents = [self.entities.get(a), self.entities.get(b)]
        if any(e is None or len(e.shapes) != 1 for e in ents):
            return None
        shapes = [e.shapes[0] for e in ents]
        if not all(isinstance(s, pm.Circle) and s.offset == (0, 0) for s in shapes):
            return None
        (ba, ra), (bb, rb) = ((s.body._body, s.radius) for s in shapes)
        if ba == self._static._body or bb == self._static._body:
            return None  # a static ball's centre is its offset, not its body's position

        def gap() -> float:
            pa, pb = _cp.cpBodyGetPosition(ba), _cp.cpBodyGetPosition(bb)
            return math.hypot(pa.x - pb.x, pa.y - pb.y) - ra - rb

        gap.balls = ((ba, ra), (bb, rb))  # for the compiled rollout loop's own gap test
        return gap

    def _clock(self) -> float:
        """The clock the goal timers read (the compiled rollout loop's while it runs)."""
        return self.time if self._loop is None else self._loop.sim_time

    def _goal_event(self) -> None:
        """Tell a running compiled rollout loop that a goal timer may have changed."""
        if self._loop is not None:
            self._loop.events = 1

    def _contact_event(self) -> None:
        """Tell a running compiled rollout loop that a contact began or ended: a goal timer
        may have changed, and a polled goal's contact count (which the loop reads) did."""
        loop = self._loop
        if loop is not None:
            loop.events = 1
            if loop.polled:
                loop.contacts = self.tracker.contacts

    def _centre_inside(self, solid: str, region: str) -> bool:
        return self.entities[region].contains(self.entities[solid].position())

    # ---- building -------------------------------------------------------------------------
    def _material(self, obj) -> tuple[float, float, float]:
        d = self.spec.world.defaults
        density = (obj.density if obj.density is not None else d.density) if obj.dynamic else 0.0
        friction = obj.friction if obj.friction is not None else d.friction
        elasticity = obj.elasticity if obj.elasticity is not None else d.elasticity
        return density, friction, elasticity

    def _body(self, name: str, mass: float, moment: float) -> pm.Body:
        return _checked_body(self.spec.name, name, mass, moment)

    def _add_object(self, obj) -> Entity:
        r"""Add an object of a kind without a recipe (goals, segments, compounds, ...)."""
        if obj.kind == "goal":
            sensor = _sensor(self._static, obj.vertices, obj.name, COLTYPE_SENSOR)
            self.space.add(sensor)
            return Entity(obj.name, "goal", None, [], sensor)
        return getattr(self, f"_add_{obj.kind}")(obj, *self._material(obj))

    def _add_objects(self) -> None:
        r"""Add the spec's objects in order: polygons and balls from their recipes (cached per
        spec, see :func:`_recipes`), the other kinds directly."""
        for obj, recipe in zip(self.spec.objects, _recipes(self), strict=True):
            if recipe is None:
                entity = self._add_object(obj)
            elif obj.kind == "poly":
                entity = self._make_poly(obj.name, recipe)
            else:
                entity = self._make_ball(obj.name, recipe)
            self.entities[obj.name] = entity

    def _recipe(self, obj) -> tuple | None:
        r"""What building a polygon or ball takes that depends on the spec alone (``None`` for
        other kinds). Raises as building would (:class:`~puzzles.spec.PuzzleFormatError`)."""
        if obj.kind == "poly":
            return self._poly_recipe(obj, *self._material(obj))
        if obj.kind == "ball":
            return self._ball_recipe(obj, *self._material(obj))
        return None

    def _poly_recipe(self, obj, density, friction, elasticity) -> tuple:
        r"""``(vertices, mass, moment, centre, friction, elasticity)``: world vertices and
        ``None`` for mass, moment and centre when static, else vertices about the centroid."""
        verts = [(float(x), float(y)) for x, y in obj.vertices]
        mass = density * geometry.area(verts)
        if _is_static(self.spec.name, obj.name, density, mass):
            return verts, None, None, None, friction, elasticity
        cx, cy = geometry.centroid(verts)
        local = [(x - cx, y - cy) for x, y in verts]
        moment = pm.moment_for_poly(mass, local)
        _check_mass(self.spec.name, obj.name, mass, moment)  # Chipmunk would abort on them
        return local, mass, moment, (cx, cy), friction, elasticity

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

    def _ball_recipe(self, obj, density, friction, elasticity) -> tuple:
        r"""``(radius, centre, mass, moment, friction, elasticity)``, ``None`` for mass and
        moment when static."""
        r = float(obj.radius)
        mass = density * math.pi * r * r
        centre = tuple(obj.center)
        if _is_static(self.spec.name, obj.name, density, mass):
            return r, centre, None, None, friction, elasticity
        moment = pm.moment_for_circle(mass, 0, r)
        _check_mass(self.spec.name, obj.name, mass, moment)  # Chipmunk would abort on them
        return r, centre, mass, moment, friction, elasticity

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
        return self._add_rigid_parts(obj.name, obj.polygons, density, friction, elasticity)

    def _add_rigid_parts(
        self, name, polygons, density, friction, elasticity, coltype=COLTYPE_SOLID
    ) -> Entity:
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

    def _install_handlers(self) -> None:
        def begin(arb, space, data):
            a, b = arb.shapes
            self.tracker.region_enter(a.name, b.name)
            self._goal_event()
            return True

        def separate(arb, space, data):
            a, b = arb.shapes
            self.tracker.region_leave(a.name, b.name)
            self._goal_event()

        for solid in (COLTYPE_SOLID, COLTYPE_PLACED):
            h = self.space.add_collision_handler(solid, COLTYPE_SENSOR)
            h.begin, h.separate = begin, separate
        threshold = self.physics.solver.restitution_threshold
        bounce = self._install_restitution_threshold(threshold) if threshold else None
        if not self.tracker.needs_contacts:
            return
        shapes = _ArbiterShapes()

        def touch_begin(arb, space, data):
            a, b = shapes(arb)
            self.tracker.contact_begin(a.name, b.name)
            self._contact_event()
            return bounce(arb._arbiter, a, b) if bounce else True

        def touch_end(arb, space, data):
            a, b = shapes(arb)
            self.tracker.contact_end(a.name, b.name)
            self._contact_event()

        pairs = tuple((solid, COLTYPE_SOLID) for solid in (COLTYPE_SOLID, COLTYPE_PLACED))
        for pair in pairs:
            h = self.space.add_collision_handler(*pair)
            h.begin, h.separate = touch_begin, touch_end
        self._touch = (touch_begin, touch_end, pairs, threshold if bounce else None)

    def _install_restitution_threshold(self, threshold: float) -> Callable[..., bool]:
        """A ``begin`` callback that makes contacts starting slower than ``threshold`` px/s
        inelastic (Box2D's velocity threshold; Chipmunk bounces at any speed).

        Returns the test itself, ``bounce(arbiter, a, b)`` (the Chipmunk arbiter and its two
        pymunk shapes), for a touch goal's ``begin`` to call. It makes Chipmunk's calls
        directly, with the arithmetic of pymunk's ``Vec2d`` (``v.dot(n)``), so the rollouts
        are those of ``arb.contact_point_set`` and ``velocity_at_world_point``, bit for bit:
        the callback runs at every new contact.
        """
        point_set, velocity = _cp.cpArbiterGetContactPointSet, _cp.cpBodyGetVelocityAtWorldPoint
        normal, set_restitution = _cp.cpArbiterGetNormal, _cp.cpArbiterSetRestitution

        def bounce(arbiter, a: pm.Shape, b: pm.Shape) -> bool:
            points = point_set(arbiter)
            if points.count:
                p = points.points[0].pointA
                va, vb, n = velocity(a.body._body, p), velocity(b.body._body, p), normal(arbiter)
                if -((vb.x - va.x) * n.x + (vb.y - va.y) * n.y) < threshold:
                    set_restitution(arbiter, 0.0)
            return True

        shapes = _ArbiterShapes()

        def begin(arb, space, data):
            return bounce(arb._arbiter, *shapes(arb))

        for solid in (COLTYPE_SOLID, COLTYPE_PLACED):
            self.space.add_collision_handler(solid, COLTYPE_SOLID).begin = begin
        return bounce

    # ---- placing a tool -------------------------------------------------------------------
    def overlaps(self, vertices: Sequence[Sequence[float]], step: bool = True) -> bool:
        r"""Whether a convex polygon (world coordinates) overlaps any shape (sensors included
        unless the placement rule says they do not block).

        With ``step``, first steps the space by the placement rule's ``check_step``, as the
        reference engine's check does.
        """
        rule = self.physics.placement
        probe = pm.Poly(pm.Body(1, 1), [tuple(v) for v in vertices])
        probe.collision_type = COLTYPE_CHECKER
        probe.sensor = True
        if step:  # Chipmunk's step, as in step(): pymunk's wrapper adds only bookkeeping
            _cp.cpSpaceStep(self.space._space, rule.check_step)
        return _ShapeHits(self.space, [probe], not rule.sensors_block)()

    def probe(self, parts: Sequence[Sequence[Sequence[float]]]) -> ToolProbe:
        """A reusable overlap check of a tool's parts (relative to its placement point)."""
        return ToolProbe(self, parts)

    def place_tool(self, parts: Sequence[Sequence[Sequence[float]]], x: float, y: float) -> bool:
        r"""Place a tool (convex parts relative to the placement point) if legal.

        Legal as the physics' placement rule says (inside the world, overlapping nothing), and
        only strictly within ``MAX_COORDINATE`` of the origin (:func:`~puzzles.spec.within_bounds`:
        not NaN, not infinite, not so far out that the body's mass is lost to rounding).

        Returns:
            Whether the placement was legal; only then is the tool added, as a dynamic compound
            with the world's default material, named ``physics.placement.name``
            (:attr:`placed`).
        """
        rule = self.physics.placement
        w = self.spec.world
        if not within_bounds(x, y) or (rule.inside_world and not w.contains(x, y)):
            return False
        placed = [geometry.translate(p, x, y) for p in parts]
        if any(self.overlaps(p) for p in placed):
            return False
        d = w.defaults
        self.entities[rule.name] = self._add_rigid_parts(
            rule.name, placed, d.density, d.friction, d.elasticity, COLTYPE_PLACED
        )
        self.placed = rule.name
        return True

    def place(self, placement: Placement) -> bool:
        r"""Place what an action space's :class:`~puzzles.actions.Placement` says: a disc
        when it has a ``radius`` (:meth:`place_disc`), else its parts (:meth:`place_tool`)."""
        if placement.radius is not None:
            return self.place_disc(placement.radius, placement.x, placement.y)
        return self.place_tool(placement.parts, placement.x, placement.y)

    def place_disc(self, radius: float, x: float, y: float) -> bool:
        r"""Place a dynamic disc of ``radius`` centred on ``(x, y)`` if legal, by the rule of
        :meth:`place_tool` (its centre inside the world, overlapping nothing), with the world's
        default material, named ``physics.placement.name``. Returns whether it was placed."""
        rule = self.physics.placement
        w = self.spec.world
        if not (within_bounds(x, y) and math.isfinite(radius) and 0 < radius < MAX_COORDINATE):
            return False
        if rule.inside_world and not w.contains(x, y):
            return False
        self.space.step(rule.check_step)
        if DiscProbe(self).overlaps(x, y, radius):
            return False
        d = w.defaults
        mass = d.density * math.pi * radius * radius
        body = _checked_body(self.spec.name, rule.name, mass,
                             pm.moment_for_circle(mass, 0, radius))
        shape = _shape_common(pm.Circle(body, radius), rule.name, d.friction, d.elasticity,
                              COLTYPE_PLACED)
        body.position = (x, y)
        self.space.add(body, shape)
        self.entities[rule.name] = Entity(rule.name, "ball", body, [shape])
        self.placed = rule.name
        return True

    # ---- running --------------------------------------------------------------------------
    def step(self) -> None:
        """Advance the clock by one step and the physics by its substeps.

        Calls Chipmunk's step directly: pymunk's wrapper only adds the bookkeeping for shapes
        added or removed inside callbacks, which no callback here does.
        """
        self.time += self.clock_step
        space = self.space._space
        damping = self.physics.solver.angular_damping
        for dt in self.substeps:
            _cp.cpSpaceStep(space, dt)
            if damping:
                self._damp_rotation(1.0 / (1.0 + dt * damping))
        if self.tracker.polled:
            self.tracker.poll()

    def idle_step(self) -> None:
        """Advance the clock by one step without physics (every body is asleep or settled)."""
        self.time += self.clock_step
        if self.tracker.polled:
            self.tracker.poll()

    def _damp_rotation(self, factor: float) -> None:
        """Scale every awake dynamic body's angular velocity by ``factor`` (Box2D's damping;
        setting a sleeping body's velocity would wake it)."""
        for b in self._chipmunk_bodies():
            w = _cp.cpBodyGetAngularVelocity(b)
            if w and not _cp.cpBodyIsSleeping(b):
                _cp.cpBodySetAngularVelocity(b, factor * w)

    def _chipmunk_bodies(self) -> list:
        """The dynamic bodies' Chipmunk handles (cached; rebuilt once a body is placed)."""
        if self._handles is None or len(self._handles[0]) != len(self.entities):
            entities = list(self.entities)
            self._handles = (entities, [e.body._body for e in self.dynamic_entities()])
        return self._handles[1]

    def won(self) -> bool:
        return self.tracker.won(self.time)

    def dynamic_entities(self) -> list[Entity]:
        """Dynamic objects in puzzle order, then the tool if placed."""
        return [e for e in self.entities.values() if e.dynamic]

    def all_asleep(self) -> bool:
        return all(_cp.cpBodyIsSleeping(b) for b in self._chipmunk_bodies())

    @cached_property
    def _solid_query(self) -> SolidQuery:
        return SolidQuery(self.space)

    def touching(self, name: str) -> frozenset[str]:
        """Names of the objects whose solid shapes overlap or touch those of ``name``
        (:class:`~puzzles.probes.SolidQuery`)."""
        return self._solid_query.names(self.entities[name].shapes, name)


class _ArbiterShapes:
    r"""An arbiter's two shapes, as pymunk's ``Arbiter.shapes`` gives them, with the two
    output pointers made once rather than at every call (one per world: a world's callbacks run
    one at a time, in the thread stepping it)."""

    def __init__(self) -> None:
        self._a, self._b = _cp_ffi.new("cpShape *[1]"), _cp_ffi.new("cpShape *[1]")

    def __call__(self, arb: pm.Arbiter) -> tuple[pm.Shape, pm.Shape]:
        _cp.cpArbiterGetShapes(arb._arbiter, self._a, self._b)
        get = arb._space._get_shape
        return get(self._a[0]), get(self._b[0])
