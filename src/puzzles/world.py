"""A pymunk world built from a :class:`~puzzles.spec.PuzzleSpec` and run by a
:class:`~puzzles.physics.Physics`: its state, placing a tool, stepping and querying.

The space's bodies and shapes are built by :class:`~puzzles.building.WorldBuilder` (in the
spec's order, with the reference engine's masses, moments and shapes); each clock step advances
the float-accumulated clock by ``physics.clock_step`` and runs the substeps of
``physics.substep_rule``; goal timers read that clock; a placement is checked as
``physics.placement`` says (with Virtual Tools' rule the space is stepped by a hair before each
part's overlap test, as the reference does). The overlap tests and the touching query are the
shape queries of :mod:`puzzles.probes`; the loop that runs a built world into a rollout is
:func:`puzzles.stepping.simulate`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import pymunk as pm
from pymunk._chipmunk import ffi as _cp_ffi
from pymunk._chipmunk import lib as _cp

from puzzles import geometry
from puzzles.actions import Placement
from puzzles.building import (
    COLTYPE_PLACED,
    COLTYPE_SENSOR,
    COLTYPE_SOLID,
    Entity,
    WorldBuilder,
)
from puzzles.goals import GoalTracker, make_tracker
from puzzles.physics import Physics
from puzzles.probes import COLTYPE_CHECKER, DiscProbe, SolidQuery, ToolProbe, _ShapeHits
from puzzles.spec import MAX_COORDINATE, PuzzleSpec, within_bounds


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
        for setting in ("iterations", "collision_slop", "collision_bias"):
            value = getattr(solver, setting)
            if value is not None:  # None keeps Chipmunk's default, bit for bit
                setattr(self.space, setting, value)
        self._static = self.space.static_body
        self._builder = WorldBuilder(self.space, self.spec, solver.polygon_radius)
        self._builder.add_objects(self.entities)
        self._builder.add_zones()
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
        self.entities[rule.name] = self._builder.add_rigid_parts(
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
        self.entities[rule.name] = self._builder.add_disc(
            rule.name, radius, x, y, d.density, d.friction, d.elasticity, COLTYPE_PLACED
        )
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
