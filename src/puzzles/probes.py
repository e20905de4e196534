r"""Shape queries of a world's space, and the placement probes built on them.

A placement is legal only where the placed shapes overlap nothing (:mod:`puzzles.world`'s
``place_tool`` and ``place_disc``); the noisy scenes ask which solids an object touches
(:meth:`~puzzles.world.Simulation.touching`). Both are Chipmunk shape queries. Where
``puzzles._native._shape_query`` was built (and the ``"shape_query"`` path of
:func:`puzzles._native.prefer_native` is on) the hits are counted or listed in C; else through
pymunk's :meth:`~pymunk.Space.shape_query`, which builds a Python contact set per hit. The
answers are the same (tested).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

import pymunk as pm
from pymunk._chipmunk import ffi as _cp_ffi
from pymunk._chipmunk import lib as _cp

from puzzles._native import chipmunk_function, enabled, load, void_pointer
from puzzles.physics import Physics

__all__ = ["COLTYPE_CHECKER", "DiscProbe", "SolidQuery", "ToolProbe"]

_compiled_query = load("_shape_query")  # without it, pymunk's shape_query gives the same answers

COLTYPE_CHECKER = 104
"""The collision type of the probes' sensor shapes."""


class _ProbedWorld(Protocol):
    r"""What a probe reads off a world (a :class:`~puzzles.world.Simulation`): its space and
    the physics whose placement rule says what blocks a placement."""

    space: pm.Space
    physics: Physics


def _native_queries() -> bool:
    return _compiled_query is not None and enabled("shape_query")


class SolidQuery:
    r"""The names of the objects whose solid (non-sensor) shapes a query shape overlaps or
    touches, in one space.

    A Chipmunk shape query, i.e. only shapes whose boxes meet are tested: ``shapes_collide``
    on its own also reports distance-0 contacts between distant polygons whose edges lie on
    one line (e.g. two blocks 30 px apart whose top edges are level).
    """

    def __init__(self, space: pm.Space):
        self.space = space
        self._hits: _SolidHits | None = None

    def names(self, shapes: Sequence[pm.Shape], exclude: str) -> frozenset[str]:
        r"""Names of the objects (other than ``exclude``) that any of ``shapes`` touches."""
        found = set()
        if _native_queries():
            if self._hits is None:
                self._hits = _SolidHits(self.space)
            for shape in shapes:
                found.update(o.name for o in self._hits(shape)
                             if o is not None and o.name != exclude)
            return frozenset(found)
        for shape in shapes:
            for info in self.space.shape_query(shape):
                other = info.shape
                if other is not None and not other.sensor and other.name != exclude:
                    found.add(other.name)
        return frozenset(found)


class _SolidHits:
    r"""The solid (non-sensor) shapes of a space that a query shape touches: Chipmunk's shape
    query, listed in C (``puzzles._native._shape_query``) instead of through pymunk's
    :meth:`~pymunk.Space.shape_query`, which builds a Python contact set per hit."""

    def __init__(self, space: pm.Space):
        self.space = space
        self._space = void_pointer(_compiled_query, space._space)
        self._out = _compiled_query.ffi.new("void *[]", 64)
        # Shapes by Chipmunk address. The map holds the shapes, so while an address is in it no
        # other shape can be given that address.
        self._by_address: dict[int, pm.Shape] = {}

    def _shape(self, pointer: Any) -> pm.Shape | None:
        address = int(_compiled_query.ffi.cast("uintptr_t", pointer))
        if address not in self._by_address:  # added since the map was made: map them again
            self._by_address.update((int(_cp_ffi.cast("uintptr_t", s._shape)), s)
                                    for s in self.space.shapes)
        return self._by_address.get(address)

    def __call__(self, shape: pm.Shape) -> list[pm.Shape | None]:
        query = _compiled_query.lib.shape_query_solids
        args = (_QUERY_FN, _SENSOR_FN, self._space, void_pointer(_compiled_query, shape._shape))
        n = query(*args, self._out, len(self._out))
        if n > len(self._out):
            self._out = _compiled_query.ffi.new("void *[]", n)
            n = query(*args, self._out, n)
        return [self._shape(self._out[i]) for i in range(n)]


class _ShapeHits:
    r"""Whether query shapes touch any shape of a space (sensors left out when
    ``solids_only``): Chipmunk's shape query, its hits counted in C
    (``puzzles._native._shape_query``) where that was built and preferred when the object is
    made, else through pymunk's :meth:`~pymunk.Space.shape_query`. The answers are the same
    (tested)."""

    def __init__(self, space: pm.Space, shapes: Sequence[pm.Shape], solids_only: bool,
                 compiled: bool | None = None):
        self.space, self.shapes, self.solids_only = space, list(shapes), solids_only
        self.compiled = _native_queries() if compiled is None else compiled
        if self.compiled:
            if _compiled_query is None:
                raise RuntimeError("the compiled shape query (puzzles._native._shape_query) was "
                                   "not built; reinstall the package with a C compiler")
            space_ptr = void_pointer(_compiled_query, space._space)
            self._args = [(_QUERY_FN, _SENSOR_FN, space_ptr,
                           void_pointer(_compiled_query, shape._shape), int(solids_only))
                          for shape in self.shapes]

    def __call__(self) -> bool:
        if self.compiled:
            hits = _compiled_query.lib.shape_query_hits
            for args in self._args:  # a loop, not any(): most tools have one part
                if hits(*args):
                    return True
            return False
        if self.solids_only:
            return any(not h.shape.sensor for s in self.shapes for h in self.space.shape_query(s))
        return any(self.space.shape_query(s) for s in self.shapes)


if _compiled_query is not None:
    _QUERY_FN = chipmunk_function(_compiled_query, "cpSpaceShapeQuery")
    _SENSOR_FN = chipmunk_function(_compiled_query, "cpShapeGetSensor")


class ToolProbe:
    r"""Overlap checks of one tool at many placement points on an unchanging world.

    :meth:`~puzzles.world.Simulation.overlaps` builds a new pymunk shape for every query; a probe
    builds one sensor shape per part on a free body and only moves the body, which answers the
    same question several times faster (Chipmunk's shape query updates the shape from its body's
    transform; translating by ``(x, y)`` gives the same vertices as
    :func:`~puzzles.geometry.translate`).
    """

    def __init__(self, sim: _ProbedWorld, parts: Sequence[Sequence[Sequence[float]]],
                 compiled: bool | None = None):
        self.space = sim.space
        self.body = pm.Body(1, 1)
        self.shapes = []
        for part in parts:
            shape = pm.Poly(self.body, [tuple(v) for v in part])
            shape.collision_type = COLTYPE_CHECKER
            shape.sensor = True
            self.shapes.append(shape)
        self._hits = _ShapeHits(self.space, self.shapes,
                                not sim.physics.placement.sensors_block, compiled)

    def overlaps(self, x: float, y: float) -> bool:
        r"""Whether the tool placed at ``(x, y)`` overlaps any shape (sensors included unless
        the placement rule says they do not block)."""
        # What pymunk's position setter calls, without its Python layers: the legality screen
        # asks this hundreds of thousands of times per benchmark.
        _cp.cpBodySetPosition(self.body._body, (x, y))
        return self._hits()


class DiscProbe:
    r"""Overlap checks of discs of any radius at many points on an unchanging world (one
    sensor circle on a free body, moved and resized per query)."""

    def __init__(self, sim: _ProbedWorld, compiled: bool | None = None):
        self.space = sim.space
        self.body = pm.Body(1, 1)
        self.shape = pm.Circle(self.body, 1.0)
        self.shape.collision_type = COLTYPE_CHECKER
        self.shape.sensor = True
        self.overlap = sim.physics.placement.disc_overlap
        self._hits = _ShapeHits(self.space, [self.shape],
                                not sim.physics.placement.sensors_block, compiled)

    def overlaps(self, x: float, y: float, radius: float) -> bool:
        r"""Whether a disc of ``radius`` centred on ``(x, y)`` overlaps any shape (sensors
        included unless the placement rule says they do not block)."""
        _cp.cpBodySetPosition(self.body._body, (x, y))  # as in ToolProbe.overlaps
        self.shape.unsafe_set_radius(max(radius - self.overlap, 1e-9))
        return self._hits()
