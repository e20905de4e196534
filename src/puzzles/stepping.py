"""The clock-step loop: running a prepared world (tool already placed) into a
:class:`~puzzles.rollout.Rollout`.

Every clock step advances the world (:meth:`~puzzles.world.Simulation.step`), records the body
states, and ends the run at the win, at the time limit, once every body sleeps, or once a
:class:`~puzzles.rollout.SettleRule` says the bodies have settled. The loop and the per-step body
reads run in C (``puzzles._native._body_states``) where that was built, the world allows it and
the native switch (:func:`puzzles._native.prefer_native`) does not turn them off; else in
Python. The rollouts are the same either way (tested).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from pymunk._chipmunk import lib as _cp

from puzzles._native import chipmunk_function, enabled, load, void_pointer
from puzzles.goals import NOT_IN, PolledTouching
from puzzles.rollout import SOLVED, UNSOLVED, Rollout, SettleRule
from puzzles.spec import ANY
from puzzles.world import Simulation

__all__ = ["simulate"]

_compiled = load("_body_states")  # without it, pymunk's calls give the same values


class _Bodies:
    r"""Chipmunk bodies read at every clock step: their states (position, angle, velocity) and
    whether all are still. Read in C (``puzzles._native._body_states``) where that was built and
    preferred (the ``"body_reads"`` path of :func:`puzzles._native.prefer_native`), else through
    pymunk's per-body calls; the values are the same doubles either way."""

    def __init__(self, bodies: list, compiled: bool | None = None):
        self.bodies = bodies
        self.compiled = (_compiled is not None and enabled("body_reads")) if compiled is None \
            else compiled
        if self.compiled:
            if _compiled is None:
                raise RuntimeError("the compiled body reads (puzzles._native._body_states) were "
                                   "not built; reinstall the package with a C compiler")
            self._c_bodies = _compiled.ffi.new("void *[]",
                                               [void_pointer(_compiled, b) for b in bodies])

    def states(self, out: np.ndarray) -> None:
        r"""Write the ``n x 5`` states ``(x, y, angle, vx, vy)`` into the C-contiguous
        float64 row ``out``."""
        if self.compiled:
            _compiled.lib.read_states(_READER, len(self.bodies), self._c_bodies,
                                      _compiled.ffi.from_buffer("double[]", out))
            return
        for i, b in enumerate(self.bodies):
            p, v = _cp.cpBodyGetPosition(b), _cp.cpBodyGetVelocity(b)
            out[i] = (p.x, p.y, _cp.cpBodyGetAngle(b), v.x, v.y)

    def still(self, rule: SettleRule) -> bool:
        r"""Whether every body is below the rule's speeds."""
        v2, w = rule.speed ** 2, rule.angular_speed
        if self.compiled:
            return bool(_compiled.lib.all_still(_READER, len(self.bodies), self._c_bodies, v2, w))
        for b in self.bodies:
            v = _cp.cpBodyGetVelocity(b)
            if v.x * v.x + v.y * v.y >= v2 or abs(_cp.cpBodyGetAngularVelocity(b)) >= w:
                return False
        return True


if _compiled is not None:
    _STEP = chipmunk_function(_compiled, "cpSpaceStep")
    _IS_SLEEPING = chipmunk_function(_compiled, "cpBodyIsSleeping")
    _SET_ANGULAR_VELOCITY = chipmunk_function(_compiled, "cpBodySetAngularVelocity")
    _READER = _compiled.ffi.new("body_reader *", {
        name: chipmunk_function(_compiled, fn) for name, fn in (
            ("position", "cpBodyGetPosition"), ("velocity", "cpBodyGetVelocity"),
            ("angle", "cpBodyGetAngle"), ("angular_velocity", "cpBodyGetAngularVelocity"))})

# The loop as this rollout.py drives it (a module built from an older _body_states.c lacks it).
_LOOP_BUILT = (_compiled is not None and hasattr(_compiled.lib, "run_loop")
               and "polled" in dict(_compiled.ffi.typeof("rollout_loop").fields))
# The touch goal's contact callbacks in C (likewise missing from an older build).
_TOUCH_BUILT = _LOOP_BUILT and hasattr(_compiled.lib, "touch_install")
if _TOUCH_BUILT:
    _TOUCH_FUNCTIONS = {name: chipmunk_function(_compiled, fn) for name, fn in (
        ("arbiter_shapes", "cpArbiterGetShapes"), ("shape_body", "cpShapeGetBody"),
        ("point_set", "cpArbiterGetContactPointSet"),
        ("velocity_at", "cpBodyGetVelocityAtWorldPoint"), ("normal", "cpArbiterGetNormal"),
        ("set_restitution", "cpArbiterSetRestitution"))}


class _Recorder:
    """Reads body states every clock step into a growing ``T x n x 5`` array and its ``T``
    times (room for ``rows`` at first); boxes are derived afterwards with numpy."""

    def __init__(self, sim: Simulation, compiled: bool | None = None, rows: int = 64):
        self.entities = sim.dynamic_entities()
        self.bodies = _Bodies([e.body._body for e in self.entities], compiled)  # Chipmunk handles
        self.names = [e.name for e in self.entities]
        self.count = 0
        self.times = np.empty(rows)
        self.data = np.empty((rows, len(self.entities), 5))

    def grow(self) -> None:
        """Double the room for rows."""
        self.data = np.concatenate([self.data, np.empty_like(self.data)])
        self.times = np.concatenate([self.times, np.empty_like(self.times)])

    def _next_row(self, t: float) -> np.ndarray:
        i = self.count
        if i == len(self.data):
            self.grow()
        self.times[i] = t
        self.count += 1
        return self.data[i]

    def record(self, t: float) -> None:
        self.bodies.states(self._next_row(t))

    def repeat_last(self, t: float) -> None:
        previous = self.data[self.count - 1]
        self._next_row(t)[:] = previous

    def fill(self, rollout: Rollout) -> Rollout:
        data = self.data[:self.count].copy()
        rollout.names = self.names
        rollout.times = self.times[:self.count].copy()
        rollout.positions = data[:, :, 0:2]
        rollout.angles = data[:, :, 2]
        rollout.velocities = data[:, :, 3:5]
        rollout._boxes_later(self.entities, data)
        return rollout


@dataclass
class _Progress:
    """Where a run's loop stands between clock steps."""

    t: float = 0.0  # the rollout's clock
    frozen: bool = False  # asleep, or settled: the bodies never move again
    still_since: float | None = None  # the start of the current still streak


def simulate(
    sim: Simulation,
    max_time: float,
    action: Any = None,
    record: bool = True,
    stop_when_asleep: bool = True,
    settle: SettleRule | None = None,
) -> Rollout:
    """Run a prepared simulation (tool already placed) to the win or ``max_time``.

    The clock-step loop runs in C (``puzzles._native._body_states``) where that was built, is
    preferred (the ``"rollout_loop"`` path of :func:`puzzles._native.prefer_native`) and the
    world allows it (its goal tracker is one the C loop knows); else in Python. The rollouts are
    the same either way (tested).

    Raises:
        ValueError: ``max_time`` is not a finite number (the run would never end).
    """
    if not math.isfinite(max_time):
        raise ValueError(f"simulate: max_time must be a finite number of seconds, got {max_time!r}")
    # Room for a run to its time limit (the clock's rounding may need one row more: it grows).
    rec = _Recorder(sim, rows=int(min(max(max_time / sim.clock_step, 0.0), 4096.0)) + 2) \
        if record else None
    if rec:
        rec.record(0.0)
    bodies = rec.bodies if rec else _Bodies([e.body._body for e in sim.dynamic_entities()])
    progress = _Progress()
    loop = _compiled_loop if _loop_in_c(sim, bodies) else _python_loop
    loop(sim, max_time, rec, bodies, progress, stop_when_asleep, settle)
    tracker = sim.tracker
    held = tracker.longest * sim.clock_step if isinstance(tracker, PolledTouching) else 0.0
    out = Rollout(action, SOLVED if sim.won() else UNSOLVED, time=progress.t, placed=sim.placed,
                  goal_held=held)
    return rec.fill(out) if rec else out


def _ends(sim: Simulation, p: _Progress, max_time: float, bodies: _Bodies,
          settle: SettleRule | None) -> bool:
    """The settle rule after a clock step, then whether the run ends there."""
    if settle is not None and not p.frozen:
        if sim.tracker.time_in() == NOT_IN and bodies.still(settle):
            p.still_since = p.t if p.still_since is None else p.still_since
            p.frozen = p.t - p.still_since >= settle.duration - 1e-9
        else:
            p.still_since = None
    return sim.won() or p.t >= max_time


def _python_loop(sim: Simulation, max_time: float, rec: _Recorder | None, bodies: _Bodies,
                 p: _Progress, stop_when_asleep: bool, settle: SettleRule | None) -> None:
    while True:
        if p.frozen:
            sim.idle_step()  # only the clock runs
        else:
            sim.step()
        p.t += sim.clock_step
        if rec:
            rec.repeat_last(p.t) if p.frozen else rec.record(p.t)
        p.frozen = p.frozen or (stop_when_asleep and sim.all_asleep())
        if _ends(sim, p, max_time, bodies, settle):
            return


def _loop_in_c(sim: Simulation, bodies: _Bodies) -> bool:
    r"""Whether :func:`_compiled_loop` can run this world: built, preferred, and a world whose
    clock step is :meth:`Simulation.step`'s (Chipmunk's substeps, each followed by the angular
    damping) and whose goal is polled, if at all, by :class:`~puzzles.goals.PolledTouching`."""
    tracker = sim.tracker
    return (bodies.compiled and enabled("rollout_loop") and _LOOP_BUILT
            and (not tracker.polled or type(tracker) is PolledTouching)
            and type(sim).step is Simulation.step and type(sim).idle_step is Simulation.idle_step
            and type(sim)._damp_rotation is Simulation._damp_rotation)


_LOOP_DONE, _LOOP_EVENT, _LOOP_FULL, _LOOP_POLL = 0, 1, 2, 3
# A ball-ball gap this near a polled goal's tolerance is left to Python's math.hypot, which can
# differ from C's hypot in the last bit (px; many orders of magnitude above such a difference).
_GAP_MARGIN = 1e-9


def _compiled_loop(sim: Simulation, max_time: float, rec: _Recorder | None, bodies: _Bodies,
                   p: _Progress, stop_when_asleep: bool, settle: SettleRule | None) -> None:
    r""":func:`_python_loop` in C. The goal timers stay in Python: a clock step in which a goal
    callback fired ends in Python (:func:`_ends`, with the timers as the callbacks left them).
    A polled touch goal's streak is kept in C (the contact callbacks write its contact count to
    the loop) and written back to the tracker whenever the C loop returns."""
    ffi, lib = _compiled.ffi, _compiled.lib
    s = ffi.new("rollout_loop *")
    substeps = ffi.new("double[]", list(sim.substeps))
    s.space, s.space_step, s.is_sleeping = (void_pointer(_compiled, sim.space._space),
                                            _STEP, _IS_SLEEPING)
    s.substeps, s.n_substeps = substeps, len(sim.substeps)
    s.bodies, s.n_bodies = bodies._c_bodies, len(bodies.bodies)
    s.clock_step, s.max_time, s.goal_duration = sim.clock_step, max_time, sim.tracker.duration
    s.stop_when_asleep, s.settle = bool(stop_when_asleep), settle is not None
    if settle is not None:
        s.speed2, s.angular = settle.speed ** 2, settle.angular_speed
        s.settle_limit = settle.duration - 1e-9
    s.damping, s.set_angular_velocity = sim.physics.solver.angular_damping or 0.0, \
        _SET_ANGULAR_VELOCITY
    tracker = sim.tracker
    polled = s.polled = tracker.polled
    if polled:
        s.steps, s.tolerance, s.gap_margin = tracker.steps, tracker.tolerance, _GAP_MARGIN
        balls = getattr(tracker.gap, "balls", None)
        if balls is not None:
            (a, s.gap_ra), (b, s.gap_rb) = balls
            s.gap_a, s.gap_b = void_pointer(_compiled, a), void_pointer(_compiled, b)
    s.sim_time = sim.time
    sim._loop = s
    touch = _touch_in_c(sim, s)  # the goal's contact callbacks in C while the loop runs
    if touch is not None:
        lib.touch_install(touch[0])
    try:
        while True:
            _to_c(s, p, sim)
            buffers = _point_at(s, rec)  # kept alive through the call
            code = lib.run_loop(s, _READER)
            del buffers
            sim.time, p.t, p.frozen = s.sim_time, s.t, bool(s.frozen)
            p.still_since = s.still_since if s.still else None
            if polled:
                tracker.streak, tracker.longest, tracker.t_in = s.streak, s.longest, s.time_in
                tracker.contacts = s.contacts
            if rec:
                rec.count = s.count
            if code == _LOOP_FULL:
                rec.grow()
            elif code == _LOOP_POLL:  # the rest of the clock step in C, after Python's poll
                tracker.poll()
                s.resume = 1
            elif code == _LOOP_DONE or _ends(sim, p, max_time, bodies, settle):
                return
    finally:
        if touch is not None:
            lib.touch_restore(touch[0])
        sim._loop = None


def _touch_in_c(sim: Simulation, s: Any) -> tuple | None:
    r"""The polled touch goal's contact callbacks in C (``touch_goal`` of
    ``puzzles._native._body_states``), counting into the loop state ``s``, with the arrays they
    read.

    ``None`` keeps Python's: not built, no touch callbacks (other goals), or the handlers'
    ``begin`` / ``separate`` are no longer the world's own (something replaced them). The
    goal's objects are given as their entities' solid shapes: the only shapes of their names
    that reach these handlers (sensors and zones have collision types of their own), which
    Python's callbacks match by name.
    """
    tracker, touch = sim.tracker, sim._touch
    if not (_TOUCH_BUILT and touch is not None and type(tracker) is PolledTouching):
        return None
    begin, end, pairs, threshold = touch
    handlers = [sim.space.add_collision_handler(*pair) for pair in pairs]
    if len(pairs) > 4 or any(h.begin is not begin or h.separate is not end for h in handlers):
        return None
    ffi = _compiled.ffi

    def named(name: str) -> Any:
        entity = sim.entities.get(name)
        shapes = entity.shapes if entity is not None else []
        return ffi.new("void *[]", [void_pointer(_compiled, shape._shape) for shape in shapes])

    shapes_a, shapes_b = named(tracker.a), named(tracker.b)
    g = ffi.new("touch_goal *", _TOUCH_FUNCTIONS)
    g.loop, g.any, g.threshold = s, tracker.b == ANY, threshold or 0.0
    g.shapes_a, g.n_a, g.shapes_b, g.n_b = shapes_a, len(shapes_a), shapes_b, len(shapes_b)
    g.n_handlers = len(pairs)
    for i, pair in enumerate(pairs):
        g.handlers[i] = void_pointer(_compiled,
                                     _cp.cpSpaceAddCollisionHandler(sim.space._space, *pair))
    return g, shapes_a, shapes_b


def _to_c(s: Any, p: _Progress, sim: Simulation) -> None:
    s.t, s.frozen, s.time_in = p.t, p.frozen, sim.tracker.time_in()
    s.still, s.still_since = p.still_since is not None, p.still_since or 0.0
    if s.polled:
        tracker = sim.tracker
        s.streak, s.longest, s.contacts = tracker.streak, tracker.longest, tracker.contacts


def _point_at(s: Any, rec: _Recorder | None) -> tuple:
    if rec is None:
        s.rows = s.times = _compiled.ffi.NULL
        return ()
    rows, times = (_compiled.ffi.from_buffer("double[]", a) for a in (rec.data, rec.times))
    s.rows, s.times, s.capacity, s.count = rows, times, len(rec.data), rec.count
    return rows, times
