r"""A noisy "mental simulator": the SSUP noise model on top of the faithful engine.

The model follows the reference engine's ``noisify_world`` (virtual-tools-backbone,
``virtualtools/world/noisyworld.py``) and the defaults of SSUP (Allen et al. 2020, PNAS); the
code is our own. One noisy sample of a scene has two parts:

* a noisy :class:`~puzzles.spec.PuzzleSpec` (:func:`noisy_spec`), drawn once per sample:

  - **gravity** is multiplied by a normal factor around 1 (sd ``gravity``), truncated at 0;
  - **object properties**: each solid object's friction and elasticity, and each dynamic
    object's density, are multiplied by their own normal factor around 1, truncated at 0 (so
    they stay non-negative). Objects that use the world's material defaults get explicit noisy
    values; the defaults themselves (and so the placed tool's material) are left exact: the
    agent knows its own tool;
  - **static position noise**: the walls (:func:`border_walls`) never move. The other solid
    objects are grouped by contact in the true scene (connected components of the contact
    graph, walls left out). Every group that holds at least one static object is shifted as a
    whole by one offset drawn from an isotropic normal (sd ``position_static``), its dynamic
    members included (a ball resting on a table moves with the table, as in the reference). A
    static object touching only walls is a group by itself and moves (the walls do not). Groups
    of dynamic objects only get no static noise. Goal regions (``goal`` objects) stay where they
    are, as in the reference; a container's region moves with the container;
  - **moving position noise**: each dynamic object in turn (puzzle order) is displaced by an
    isotropic normal offset (sd ``position_moving``) from its position after the static noise,
    while every other dynamic object is held fixed (made static for the purpose). As in the
    reference, gravity is switched off and the space is stepped 10 times by 0.1 s so that
    overlaps are pushed apart; the draw is accepted if the object then touches exactly the
    objects it touched in the true scene, and redrawn otherwise, up to ``max_attempts`` times
    (the reference redraws all objects jointly up to 500 times and then gives up on all of
    them); if no draw is accepted, the object stays where it was. Contact is symmetric and each
    object is checked against the current positions of all the others, so with moving noise
    alone every object ends with exactly its true contacts. Objects wedged between neighbours
    (a block in a stack) can essentially never be accepted and keep their place. The accepted
    position *and* angle (the push-apart may rotate a body) are written back into the spec;
    objects start at rest, as in the original scene.

* **collision noise** (:func:`collision_noise`), an ``on_build`` hook for
  :meth:`~puzzles.puzzle.Puzzle.run`: a ``pre_solve`` callback on solid-solid and tool-solid
  contacts that, at every substep and for every contact pair, adds truncated normal noise (sd
  ``collision_elasticity``) to the arbiter's restitution (kept non-negative) and rotates the
  contact normal by a normal angle (sd ``collision_direction``; the reference wraps the angle
  to ``[0, 2 pi)``, which does not change the rotation). The normal is rotated through
  Chipmunk's contact-point-set API directly because pymunk 6.4's
  ``Arbiter.contact_point_set`` setter copies the first contact point onto all of them (the
  reference went through that setter; ``copy_first_point=True`` reproduces it).

Random numbers come from one :class:`numpy.random.Generator` per part. A
:class:`MentalSimulator` sample seeded ``s`` derives both generators from
``SeedSequence([seed, s])``: the same seed gives the same rollout, and the same noisy *scene*
for every action (common random numbers; the collision noise then follows each run's contacts).
With :meth:`NoiseParams.none` no random number is drawn, the spec is returned unchanged and no
handler is installed: the mental simulator is then exactly the true simulator.
"""

from __future__ import annotations

import contextlib
import functools
import math
import weakref
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
import pymunk as pm
from pymunk._chipmunk_cffi import ffi, lib

from puzzles.compiled import Preference, chipmunk_function, load, void_pointer
from puzzles.physics import Physics
from puzzles.puzzle import Puzzle
from puzzles.rollout import Rollout, SettleRule
from puzzles.spec import PuzzleSpec, SceneObject, parse_spec
from puzzles.world import COLTYPE_PLACED, COLTYPE_SOLID, Simulation

MAX_ATTEMPTS = 50
"""Default number of draws of moving-object noise per object before it is left in place."""

REDRAW = 0x5EED
"""Entropy marker of a redrawn sample (``condition_on_baseline``)."""

RESOLVE_STEPS = 10
RESOLVE_DT = 0.1


@dataclass(frozen=True)
class NoiseParams:
    r"""Noise levels of the mental simulator (SSUP defaults).

    Attributes:
        position_static: sd (px) of the offset of each group of static objects.
        position_moving: sd (px) of the offset of each dynamic object.
        collision_direction: sd (rad) of the rotation of contact normals.
        collision_elasticity: sd of the additive noise on a contact's restitution.
        gravity: sd of the multiplicative factor (around 1) on gravity. SSUP fitted 0.1 to 0.2
            depending on the model variant; 0.1 is the default here.
        density: sd of the multiplicative factor on each dynamic object's density.
        friction: sd of the multiplicative factor on each object's friction.
        elasticity: sd of the multiplicative factor on each object's elasticity.

    Raises:
        ValueError: a level that is negative, infinite, NaN or not a number (names the field).
    """

    position_static: float = 5.0
    position_moving: float = 5.0
    collision_direction: float = 0.2
    collision_elasticity: float = 0.2
    gravity: float = 0.1
    density: float = 0.1
    friction: float = 0.1
    elasticity: float = 0.1

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            ok = isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(
                value, bool)
            if not ok or not math.isfinite(value) or value < 0:
                raise ValueError(
                    f"NoiseParams.{f.name} must be a non-negative finite number, got {value!r}")
            object.__setattr__(self, f.name, float(value))

    @classmethod
    def none(cls) -> NoiseParams:
        """No noise at all: the mental simulator is then the true simulator."""
        return cls(**{f.name: 0.0 for f in fields(cls)})

    @property
    def scene_noise(self) -> bool:
        """Whether any noise applies to the scene itself (everything but collisions)."""
        return any((self.position_static, self.position_moving, self.gravity, self.density,
                    self.friction, self.elasticity))

    @property
    def collision_noise(self) -> bool:
        """Whether collisions are noisy."""
        return self.collision_direction > 0 or self.collision_elasticity > 0


# ---- random draws -------------------------------------------------------------------------
def _positive_factor(rng: np.random.Generator, sd: float) -> float:
    """``1 + sd * z`` with ``z`` standard normal, truncated to be non-negative (rejection)."""
    while True:
        f = 1.0 + sd * float(rng.standard_normal())
        if f >= 0:
            return f


_BLOCK = 4096
"""Normal draws per block: the compiled and Python callbacks must use the same size."""


def _normal_stream(rng: np.random.Generator, block: int = _BLOCK) -> Callable[[], float]:
    """Standard normal draws served from blocks (a scalar draw per contact would be slow)."""

    def draws():
        while True:
            yield from rng.standard_normal(block).tolist()

    return draws().__next__


_PRE_SOLVE = "cpBool(cpArbiter *, cpSpace *, cpDataPointer)"
"""Chipmunk's pre-solve callback type."""


# ---- contacts -----------------------------------------------------------------------------
@dataclass(frozen=True)
class SceneContacts:
    r"""Which solid objects of a scene touch, as computed by :func:`scene_contacts`.

    Attributes:
        solids: names of the solid (non-goal) objects, in puzzle order.
        dynamic: names of the dynamic objects (those with a body in the engine), in order.
        pairs: the touching pairs, each a frozenset of two names.
        walls: the world's border walls (:func:`border_walls`): never moved, never grouped.
    """

    solids: tuple[str, ...]
    dynamic: tuple[str, ...]
    pairs: frozenset[frozenset[str]]
    walls: frozenset[str] = frozenset()

    def of(self, name: str) -> frozenset[str]:
        """The objects touching ``name``."""
        return frozenset(n for p in self.pairs if name in p for n in p if n != name)


def border_walls(spec: PuzzleSpec) -> frozenset[str]:
    r"""The world's border walls: static solids that span the whole world along one axis and
    reach its edge along the other (a level's floor, ceiling and side walls)."""
    w, h = spec.world.width, spec.world.height
    walls = set()
    for o in spec.objects:
        if o.kind == "goal" or o.dynamic:
            continue
        x0, x1, y0, y1 = o.bounds()
        spans_x, spans_y = x0 <= 0 and x1 >= w, y0 <= 0 and y1 >= h
        if (spans_x and (y0 <= 0 or y1 >= h)) or (spans_y and (x0 <= 0 or x1 >= w)):
            walls.add(o.name)
    return frozenset(walls)


def _solid_names(spec: PuzzleSpec) -> list[str]:
    return [o.name for o in spec.objects if o.kind != "goal"]


def _fresh_simulation(spec: PuzzleSpec, physics: Physics | None = None) -> Simulation:
    """A simulation whose shape caches match the bodies (compounds and containers are
    positioned after their shapes are added, so their caches are stale until reindexed)."""
    sim = Simulation(spec, physics)
    for e in sim.dynamic_entities():
        sim.space.reindex_shapes_for_body(e.body)
    return sim


def scene_contacts(spec: PuzzleSpec, physics: Physics | None = None) -> SceneContacts:
    r"""The contact structure of a scene as specified (before any step).

    Two objects touch when their solid shapes overlap or touch
    (:meth:`~puzzles.world.Simulation.touching`).

    Args:
        spec: the scene.
        physics: the physics it is built under; default the spec's own.
    """
    sim = _fresh_simulation(spec, physics)
    solids = _solid_names(spec)
    everything = frozenset(solids)
    pairs = {frozenset((a, b)) for a in solids for b in sim.touching(a) & everything}
    dynamic = tuple(e.name for e in sim.dynamic_entities())
    return SceneContacts(tuple(solids), dynamic, frozenset(pairs), border_walls(spec))


def static_groups(contacts: SceneContacts) -> list[list[str]]:
    r"""The groups of objects that static position noise moves together.

    Connected components of the contact graph over the solid objects other than the walls;
    only components holding at least one static object are returned (members in puzzle order,
    groups in the order of their first member).
    """
    names = [n for n in contacts.solids if n not in contacts.walls]
    parent = {n: n for n in names}

    def root(n: str) -> str:
        while parent[n] != n:
            parent[n] = parent[parent[n]]
            n = parent[n]
        return n

    for pair in contacts.pairs:
        a, b = tuple(pair)
        if a in parent and b in parent:
            ra, rb = root(a), root(b)
            if ra != rb:
                parent[max(ra, rb, key=names.index)] = min(ra, rb, key=names.index)
    groups: dict[str, list[str]] = {}
    for n in names:
        groups.setdefault(root(n), []).append(n)
    dynamic = set(contacts.dynamic)
    return [g for g in groups.values() if any(n not in dynamic for n in g)]


# ---- moving objects -----------------------------------------------------------------------
def _rigid_move(obj: SceneObject, old: pm.Vec2d, new: pm.Vec2d, angle: float) -> SceneObject:
    """The object moved rigidly: its body position ``old`` goes to ``new``, rotated by
    ``angle``."""
    c, s = math.cos(angle), math.sin(angle)

    def f(x: float, y: float) -> tuple[float, float]:
        rx, ry = x - old.x, y - old.y
        return (new.x + c * rx - s * ry, new.y + s * rx + c * ry)

    return obj.mapped(f)


# ---- the noisy scene ----------------------------------------------------------------------
def _property_noise(spec: PuzzleSpec, objs: dict[str, SceneObject], params: NoiseParams,
                    rng: np.random.Generator) -> None:
    d = spec.world.defaults
    for o in spec.objects:
        if o.kind == "goal":
            continue
        update = {}
        if params.density > 0 and o.dynamic:
            update["density"] = (o.density if o.density is not None else d.density) * \
                _positive_factor(rng, params.density)
        if params.friction > 0:
            update["friction"] = (o.friction if o.friction is not None else d.friction) * \
                _positive_factor(rng, params.friction)
        if params.elasticity > 0:
            update["elasticity"] = (o.elasticity if o.elasticity is not None else d.elasticity) \
                * _positive_factor(rng, params.elasticity)
        objs[o.name] = o.model_copy(update=update)


def _static_noise(objs: dict[str, SceneObject], contacts: SceneContacts, sd: float,
                  rng: np.random.Generator) -> None:
    for group in static_groups(contacts):
        dx, dy = sd * rng.standard_normal(2)
        for name in group:
            objs[name] = objs[name].translated(float(dx), float(dy))


def _with_objects(spec: PuzzleSpec, objs: dict[str, SceneObject], source: str) -> PuzzleSpec:
    """``spec`` with its objects replaced by ``objs`` (by name), validated."""
    edited = spec.model_copy(update={"objects": [objs[o.name] for o in spec.objects]})
    return parse_spec(edited.model_dump(), source=source)


def _moving_noise(spec: PuzzleSpec, objs: dict[str, SceneObject], contacts: SceneContacts,
                  sd: float, rng: np.random.Generator, max_attempts: int,
                  physics: Physics | None) -> None:
    if not contacts.dynamic:
        return
    sim = _fresh_simulation(_with_objects(spec, objs, "noisy scene"), physics)
    sim.space.gravity = (0.0, 0.0)
    space = sim.space._space
    bodies = {n: sim.entities[n].body for n in contacts.dynamic}
    inertia = {n: (b.mass, b.moment) for n, b in bodies.items()}
    for b in bodies.values():
        b.body_type = pm.Body.STATIC  # obstacles that do not move (and cost nothing)
    for name in contacts.dynamic:
        body = bodies[name]
        body.body_type = pm.Body.DYNAMIC
        body.mass, body.moment = inertia[name]
        want = contacts.of(name)
        solids = frozenset(contacts.solids)
        p0, a0 = pm.Vec2d(*body.position), body.angle
        accepted = False
        for _ in range(max_attempts):
            dx, dy = sd * rng.standard_normal(2)
            body.position = (p0.x + float(dx), p0.y + float(dy))
            body.angle = a0
            body.velocity, body.angular_velocity = (0.0, 0.0), 0.0
            # Chipmunk's step: pymunk's wrapper only adds the bookkeeping of callbacks that add
            # or remove shapes, which this world has none of.
            for _ in range(RESOLVE_STEPS):
                lib.cpSpaceStep(space, RESOLVE_DT)
            if sim.touching(name) & solids == want:
                accepted = True
                break
        if accepted:
            objs[name] = _rigid_move(objs[name], p0, pm.Vec2d(*body.position), body.angle - a0)
        else:
            body.position, body.angle = p0, a0
        body.velocity, body.angular_velocity = (0.0, 0.0), 0.0
        body.body_type = pm.Body.STATIC
        sim.space.reindex_shapes_for_body(body)


def noisy_spec(spec: PuzzleSpec, params: NoiseParams, rng: np.random.Generator, *,
               contacts: SceneContacts | None = None,
               max_attempts: int = MAX_ATTEMPTS, physics: Physics | None = None) -> PuzzleSpec:
    r"""One perceptual and property noise sample of a scene (see the module docstring).

    Args:
        spec: the true scene.
        params: noise levels; only the scene fields are used here (collision noise is
            :func:`collision_noise`).
        rng: the random generator (advanced by the draws; nothing is drawn for zero levels).
        contacts: ``scene_contacts(spec)``, if already computed (it only depends on the spec).
        max_attempts: draws of moving-object noise per object before it is left in place.
        physics: the physics the scene is built under to resolve moving noise; default the
            spec's own.

    Returns:
        The noisy spec (``spec`` itself when ``params`` add no scene noise).
    """
    if not params.scene_noise:
        return spec
    if params.gravity > 0:
        g = spec.world.gravity * _positive_factor(rng, params.gravity)
        spec = spec.model_copy(update={"world": spec.world.model_copy(update={"gravity": g})})
    objs = {o.name: o for o in spec.objects}
    _property_noise(spec, objs, params, rng)
    if params.position_static > 0 or params.position_moving > 0:
        contacts = contacts or scene_contacts(spec, physics)
        if params.position_static > 0:
            _static_noise(objs, contacts, params.position_static, rng)
        if params.position_moving > 0:
            _moving_noise(spec, objs, contacts, params.position_moving, rng, max_attempts,
                          physics)
    return _with_objects(spec, objs, f"noisy {spec.name}")


# ---- collision noise ----------------------------------------------------------------------
def _noop(sim: Simulation) -> None:
    return None


def collision_noise(params: NoiseParams, rng: np.random.Generator, *,
                    copy_first_point: bool = False,
                    compiled: bool | None = None) -> Callable[[Simulation], None]:
    r"""An ``on_build`` hook that makes a simulation's collisions noisy.

    The hook installs a ``pre_solve`` callback on the solid-solid and tool-solid collision
    handlers. Existing callbacks are kept: the world's ``begin`` / ``separate`` callbacks (goal
    sensors, touch goals) are left in place, and an existing ``pre_solve`` is called after the
    noise. With no collision noise in ``params`` the hook does nothing.

    Chipmunk calls the callback for every contact pair at every substep. Where the compiled
    callback (``puzzles._collision_noise``, built at install) is available it is installed
    directly in Chipmunk; it draws the same numbers in the same order and does the same
    arithmetic as the Python callback, so the two give bit-identical rollouts, several times
    faster. A handler that already has a ``pre_solve`` gets the Python callback, chained.

    Args:
        params: noise levels (``collision_direction``, ``collision_elasticity``).
        rng: the random generator the callback draws from, in contact order.
        copy_first_point: reproduce pymunk 6.4's ``contact_point_set`` setter, which the
            reference used: every contact point is replaced by the first one.
        compiled: use the compiled callback; ``None`` (default) uses it when it was built
            (and not switched off by :func:`prefer_compiled_noise`).

    Returns:
        ``hook(sim)``, to pass as ``on_build`` to :meth:`~puzzles.puzzle.Puzzle.run`.

    Raises:
        RuntimeError: ``compiled=True`` and the compiled callback was not built.
    """
    if not params.collision_noise:
        return _noop
    if compiled and _compiled is None:
        raise RuntimeError("the compiled collision noise (puzzles._collision_noise) was not "
                           "built: reinstall the package with a C compiler (pip install -e .)")
    use_compiled = (_compiled is not None and _PREFERENCE.enabled) if compiled is None else compiled
    sd_dir, sd_e = params.collision_direction, params.collision_elasticity

    def install(sim: Simulation) -> None:
        handlers = [sim.space.add_collision_handler(*pair) for pair in _NOISY_PAIRS]
        if use_compiled and all(h.pre_solve is None for h in handlers):
            if _install_compiled(sim, handlers, rng, sd_e, sd_dir, copy_first_point):
                return
        _install_python(handlers, rng, sd_e, sd_dir, copy_first_point)

    return install


_NOISY_PAIRS = ((COLTYPE_SOLID, COLTYPE_SOLID), (COLTYPE_PLACED, COLTYPE_SOLID))


def merged_substeps(substeps: list[float], factor: int) -> list[float]:
    r"""A clock step's physics ``substeps`` (s) merged ``factor`` at a time: ``ceil(n / factor)``
    equal steps that cover the same physics time as the ``n`` given ones."""
    n = -(-len(substeps) // factor)
    return [sum(substeps) / n] * n


def coarser_physics(factor: int) -> Callable[[Simulation], None]:
    r"""An ``on_build`` hook that runs a simulation's physics in steps ``factor`` times as long.

    Each clock step takes :func:`merged_substeps` of the world's substeps, so imagined time runs
    at the true world's pace while Chipmunk steps about ``1 / factor`` as often. Collision
    noise is drawn once per contact and step, so a coarser imagined world is also drawn
    fewer perturbations per second of its contacts. ``factor=1`` does nothing.
    """
    if factor == 1:
        return _noop

    def coarsen(sim: Simulation) -> None:
        sim.substeps = merged_substeps(sim.substeps, factor)

    return coarsen


def _python_noisify(rng: np.random.Generator, sd_e: float, sd_dir: float,
                    copy_first_point: bool) -> Callable[[Any], None]:
    """The Python callback's body: noise on one raw ``cpArbiter *``."""
    normal = _normal_stream(rng)
    get_e, set_e = lib.cpArbiterGetRestitution, lib.cpArbiterSetRestitution
    get_set, set_set = lib.cpArbiterGetContactPointSet, lib.cpArbiterSetContactPointSet
    cps = ffi.new("cpContactPointSet *")
    cos, sin = math.cos, math.sin

    def noisify_raw(a: Any) -> None:
        if sd_e > 0:
            e = get_e(a)
            for _ in range(100):  # acceptance >= 1/2 per draw
                noisy = e + sd_e * normal()
                if noisy >= 0:
                    set_e(a, noisy)
                    break
        if sd_dir > 0:
            theta = sd_dir * normal()
            c, s = cos(theta), sin(theta)
            cps[0] = get_set(a)
            n = cps.normal
            nx, ny = n.x, n.y
            n.x, n.y = nx * c - ny * s, nx * s + ny * c
            if copy_first_point:
                first = cps.points[0]
                for i in range(1, cps.count):
                    cps.points[i] = first
            set_set(a, cps)

    return noisify_raw


def _install_python(handlers: list[Any], rng: np.random.Generator, sd_e: float, sd_dir: float,
                    copy_first_point: bool) -> None:
    noisify_raw = _python_noisify(rng, sd_e, sd_dir, copy_first_point)

    def noisify(arb: pm.Arbiter, space: pm.Space, data: Any) -> bool:
        noisify_raw(arb._arbiter)
        return True

    # A raw cffi callback skips pymunk's dispatch (a handle lookup and an Arbiter object per
    # call), a third of a noisy rollout's time. ``handler.pre_solve`` still reports ``noisify``.
    def raw(a: Any, space: Any, data: Any) -> int:
        noisify_raw(a)
        return 1

    for handler in handlers:
        previous = handler.pre_solve
        if previous is None:
            handler.pre_solve = noisify
            handler._noise_callback = ffi.callback(_PRE_SOLVE, raw)  # kept alive here
            handler._handler.preSolveFunc = handler._noise_callback
        else:
            def chained(arb, space, data, _prev=previous):
                noisify(arb, space, data)
                return _prev(arb, space, data)

            handler.pre_solve = chained


# ---- the compiled callback ----------------------------------------------------------------
_compiled = load("_collision_noise")  # without it the Python callback gives the same rollouts

COMPILED = _compiled is not None
"""Whether the compiled collision-noise callback was built (see :func:`collision_noise`)."""

_PREFERENCE = Preference()


def prefer_compiled_noise(enabled: bool) -> contextlib.AbstractContextManager[None]:
    r"""Within the block, hooks made by :func:`collision_noise` with ``compiled=None`` use
    the compiled callback only if ``enabled`` (e.g. to time the two side by side; the
    rollouts are the same either way)."""
    return _PREFERENCE.prefer(enabled)

if _compiled is not None:
    @_compiled.ffi.def_extern()
    def noise_refill(handle: Any, buffer: Any, n: int) -> None:
        """Fills the compiled callback's buffer with the next ``n`` standard normal draws."""
        draws = np.ascontiguousarray(_compiled.ffi.from_handle(handle).standard_normal(n))
        _compiled.ffi.memmove(buffer, draws, draws.nbytes)


def _address(cdata: Any) -> int:
    return int(ffi.cast("uintptr_t", cdata))


class _CompiledNoise:
    """The compiled callback's state for one space: its draws, levels and registration."""

    def __init__(self, space: pm.Space, rng: np.random.Generator, sd_e: float, sd_dir: float,
                 copy_first_point: bool):
        cffi, clib = _compiled.ffi, _compiled.lib
        self._handle = cffi.new_handle(rng)
        state = clib.noise_new(
            *(chipmunk_function(_compiled, name) for name in (
                "cpArbiterGetRestitution", "cpArbiterSetRestitution",
                "cpArbiterGetContactPointSet", "cpArbiterSetContactPointSet")),
            sd_e, sd_dir, int(copy_first_point), self._handle, _BLOCK)
        if state == cffi.NULL:
            raise MemoryError("could not allocate the collision-noise state")
        self._state = cffi.gc(state, clib.noise_free)
        self._space = void_pointer(_compiled, space._space)
        self.registered = bool(clib.noise_register(self._space, self._state))
        if self.registered:
            weakref.finalize(self, clib.noise_unregister, self._space, self._state)


@functools.cache
def _compiled_pre_solve() -> Any:
    """The compiled callback as a pointer of pymunk's ``cpCollisionPreSolveFunc`` type."""
    return ffi.cast("cpCollisionPreSolveFunc", _address(_compiled.lib.noise_pre_solve()))


def _install_compiled(sim: Simulation, handlers: list[Any], rng: np.random.Generator,
                      sd_e: float, sd_dir: float, copy_first_point: bool) -> bool:
    """Installs the compiled callback; ``False`` if the registry of spaces is full."""
    state = _CompiledNoise(sim.space, rng, sd_e, sd_dir, copy_first_point)
    if not state.registered:
        return False
    pre_solve = _compiled_pre_solve()

    def noisify(arb: pm.Arbiter, space: pm.Space, data: Any) -> bool:
        """The compiled callback, for code that calls ``handler.pre_solve`` itself."""
        return bool(pre_solve(arb._arbiter, space._space, ffi.NULL))

    for handler in handlers:
        handler.pre_solve = noisify
        handler._noise_state = state  # kept alive with the space
        handler._handler.preSolveFunc = pre_solve
    return True


# ---- the mental simulator -----------------------------------------------------------------
def _chained(hooks: list[Callable[[Simulation], None]]) -> Callable[[Simulation], None] | None:
    """One ``on_build`` hook that calls ``hooks`` in order (``None`` for none)."""
    if len(hooks) < 2:
        return hooks[0] if hooks else None

    def build(sim: Simulation) -> None:
        for hook in hooks:
            hook(sim)

    return build


def _check_seed(seed: Any, what: str = "seed", low: int = 0) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < low:
        rule = "a non-negative integer" if low == 0 else f"an integer >= {low}"
        raise ValueError(f"{what} must be {rule}, got {seed!r}")
    return int(seed)


class MentalSimulator:
    r"""Noisy rollouts of a puzzle: an agent's imperfect internal model of the true world.

    Args:
        puzzle: the puzzle (its true spec is the noise-free scene).
        params: noise levels.
        seed: selects the family of noise samples; sample ``s`` of ``run`` uses entropy
            ``(seed, s)``, sample ``i`` of ``run_many(..., seed=s)`` uses ``(seed, s, i)``.
        copy_first_point: see :func:`collision_noise`.
        max_attempts: see :func:`noisy_spec`.
        cache_size: number of noisy scenes (and of their no-action rollouts, see
            :meth:`baseline`) kept by sample entropy, so that evaluating several actions on
            the same samples draws each scene once.
        condition_on_baseline: Keep only imagined worlds that agree with what the agent knows
            of the real one: doing nothing does not solve the puzzle. A sample whose noisy
            no-action rollout solves is redrawn (entropy ``(..., REDRAW, r)``, ``r = 1, 2,
            ...``), up to ``max_redraws`` times; a sample that already agrees is unchanged.
            Without it, SSUP's noise alone solves about half the noisy scenes of some Virtual
            Tools levels, and every action, one that touches nothing included, "solves" them.
        max_redraws: Redraws per sample before the first draw is kept as it is.
        settle: End a rollout's physics once its bodies are still (see
            :class:`~puzzles.rollout.SettleRule`); ``None`` (the default) runs every rollout to
            the win, sleep or the time limit. Collision noise keeps resting contacts
            jittering, so noisy rollouts rarely sleep and most run the full time limit.
        substep_factor: Imagine with physics steps this many times as long as the true
            world's (:func:`coarser_physics`); 1 (the default) steps as the true world does.
            The noisy scenes themselves are drawn with the true physics either way.

    Raises:
        ValueError: ``substep_factor`` is not a positive integer.
    """

    def __init__(self, puzzle: Puzzle, params: NoiseParams | None = None, seed: int = 0, *,
                 copy_first_point: bool = False, max_attempts: int = MAX_ATTEMPTS,
                 cache_size: int = 256, condition_on_baseline: bool = False,
                 max_redraws: int = 20, settle: SettleRule | None = None,
                 substep_factor: int = 1):
        self.puzzle = puzzle
        self.settle = settle
        self.substep_factor = _check_seed(substep_factor, "substep_factor", low=1)
        self._coarsen = coarser_physics(self.substep_factor)
        self.params = NoiseParams() if params is None else params
        self.seed = _check_seed(seed)
        self.copy_first_point = copy_first_point
        self.max_attempts = max_attempts
        self.cache_size = cache_size
        self.condition_on_baseline = condition_on_baseline
        self.max_redraws = max_redraws
        self._stream = np.random.default_rng(self.seed)
        self._contacts: SceneContacts | None = None
        self._scenes: OrderedDict[tuple[int, ...], PuzzleSpec] = OrderedDict()
        self._baselines: OrderedDict[tuple[int, ...], Rollout] = OrderedDict()
        self._resolved: OrderedDict[tuple[int, ...], tuple[int, ...]] = OrderedDict()

    def __repr__(self) -> str:
        coarse = f", substep_factor={self.substep_factor}" if self.substep_factor != 1 else ""
        return f"MentalSimulator({self.puzzle!r}, {self.params!r}, seed={self.seed}{coarse})"

    @property
    def contacts(self) -> SceneContacts:
        """The true scene's contact structure (computed once)."""
        if self._contacts is None:
            self._contacts = scene_contacts(self.puzzle.spec, self.puzzle.physics)
        return self._contacts

    def _fresh_seed(self) -> int:
        return int(self._stream.integers(2**63))

    def _generators(self, entropy: tuple[int, ...]) -> tuple[np.random.Generator, ...]:
        scene, collisions = np.random.SeedSequence(list(entropy)).spawn(2)
        return np.random.default_rng(scene), np.random.default_rng(collisions)

    def _cached(self, cache: OrderedDict, key: tuple[int, ...], make: Callable[[], Any]) -> Any:
        """``cache[key]``, made and stored (least recently used evicted) if missing."""
        value = cache.get(key)
        if value is None:
            value = make()
            if self.cache_size > 0:
                cache[key] = value
                if len(cache) > self.cache_size:
                    cache.popitem(last=False)
        else:
            cache.move_to_end(key)
        return value

    def _scene(self, entropy: tuple[int, ...], rng: np.random.Generator) -> PuzzleSpec:
        if not self.params.scene_noise:
            return self.puzzle.spec
        contacts = self.contacts if (self.params.position_static
                                     or self.params.position_moving) else None
        return self._cached(self._scenes, entropy, lambda: noisy_spec(
            self.puzzle.spec, self.params, rng, contacts=contacts,
            max_attempts=self.max_attempts, physics=self.puzzle.physics))

    def _simulate(self, action: Any, entropy: tuple[int, ...], record: bool) -> Rollout:
        scene_rng, collision_rng = self._generators(entropy)
        spec = self._scene(entropy, scene_rng)
        hooks = [self._coarsen] if self.substep_factor > 1 else []
        if self.params.collision_noise:
            hooks.append(collision_noise(self.params, collision_rng,
                                         copy_first_point=self.copy_first_point))
        return self.puzzle.run(action, record=record, spec=spec, on_build=_chained(hooks),
                               settle=self.settle)

    def _no_action(self, entropy: tuple[int, ...]) -> Rollout:
        return self._cached(self._baselines, entropy,
                            lambda: self._simulate(None, entropy, record=True))

    def _resolve(self, entropy: tuple[int, ...]) -> tuple[int, ...]:
        """The entropy actually used for a sample (see ``condition_on_baseline``)."""
        if not self.condition_on_baseline:
            return entropy
        return self._cached(self._resolved, entropy, lambda: self._first_agreeing(entropy))

    def _first_agreeing(self, entropy: tuple[int, ...]) -> tuple[int, ...]:
        """The first of the sample and its redraws whose no-action rollout fails, else the
        sample itself."""
        for e in [entropy] + [entropy + (REDRAW, r) for r in range(1, self.max_redraws + 1)]:
            if not self._no_action(e).solved:
                return e
        return entropy

    def _run(self, action: Any, entropy: tuple[int, ...], record: bool) -> Rollout:
        return self._simulate(action, self._resolve(entropy), record)

    def scene(self, seed: int) -> PuzzleSpec:
        """The noisy scene of sample ``seed`` (as used by :meth:`run` with that seed)."""
        entropy = self._resolve((self.seed, _check_seed(seed)))
        return self._scene(entropy, self._generators(entropy)[0])

    def baseline(self, seed: int) -> Rollout:
        r"""The no-action rollout of sample ``seed`` (recorded, cached): the counterfactual of
        that imagined world, against which a mental rollout on the same sample is scored
        (:func:`puzzles.score.imagined_score`). Its collision noise is drawn as for any run
        with that seed."""
        return self._no_action(self._resolve((self.seed, _check_seed(seed))))

    def run(self, action: Any, seed: int | None = None, record: bool = True) -> Rollout:
        r"""One noisy rollout.

        Args:
            action: as for :meth:`~puzzles.puzzle.Puzzle.run` (``None``: no tool).
            seed: the sample; the same seed gives the identical rollout. ``None`` draws a new
                sample from the simulator's own stream (reproducible from ``self.seed``).
            record: keep the trajectory.

        Returns:
            The rollout; an action that is illegal in the noisy scene gives an illegal rollout.
        """
        s = self._fresh_seed() if seed is None else _check_seed(seed)
        return self._run(action, (self.seed, s), record)

    def run_many(self, action: Any, n: int, seed: int | None = None,
                 record: bool = True) -> list[Rollout]:
        """``n`` independent noisy rollouts of one action (samples ``(seed, i)``)."""
        n = _check_seed(n, "n")
        s = self._fresh_seed() if seed is None else _check_seed(seed)
        return [self._run(action, (self.seed, s, i), record) for i in range(n)]

    def success_rate(self, action: Any, n: int, seed: int | None = None) -> float:
        """Fraction of ``n`` noisy rollouts that solve the puzzle (illegal ones count as
        failures)."""
        if n < 1:
            raise ValueError(f"n must be a positive integer, got {n!r}")
        rollouts = self.run_many(action, n, seed, record=False)
        return float(np.mean([r.solved for r in rollouts]))
