r"""Scene noise: one perceptual and property noise sample of a scene, a noisy
:class:`~puzzles.spec.PuzzleSpec` (:func:`noisy_spec`), drawn once per mental-simulator sample.

The model follows the reference engine's ``noisify_world`` (virtual-tools-backbone,
``virtualtools/world/noisyworld.py``) and the defaults of SSUP (Allen et al. 2020, PNAS); the
code is our own. A sample draws, in this order:

* **gravity** is multiplied by a normal factor around 1 (sd ``gravity``), truncated at 0;
* **object properties**: each solid object's friction and elasticity, and each dynamic
  object's density, are multiplied by their own normal factor around 1, truncated at 0 (so
  they stay non-negative). Objects that use the world's material defaults get explicit noisy
  values; the defaults themselves (and so the placed tool's material) are left exact: the
  agent knows its own tool;
* **static position noise**: the walls (:func:`border_walls`) never move. The other solid
  objects are grouped by contact in the true scene (connected components of the contact
  graph, walls left out). Every group that holds at least one static object is shifted as a
  whole by one offset drawn from an isotropic normal (sd ``position_static``), its dynamic
  members included (a ball resting on a table moves with the table, as in the reference). A
  static object touching only walls is a group by itself and moves (the walls do not). Groups
  of dynamic objects only get no static noise. Goal regions (``goal`` objects) stay where they
  are, as in the reference; a container's region moves with the container;
* **moving position noise**: each dynamic object in turn (puzzle order) is displaced by an
  isotropic normal offset (sd ``position_moving``) from its position after the static noise,
  while every other dynamic object is held fixed (made static for the purpose). As in the
  reference, gravity is switched off and the space is stepped 10 times by 0.1 s so that
  overlaps are pushed apart; the draw is accepted if the object then touches exactly the
  objects it touched in the true scene, and redrawn otherwise, up to ``max_moving_draws`` times
  (the reference redraws all objects jointly up to 500 times and then gives up on all of
  them); if no draw is accepted, the object stays where it was. Contact is symmetric and each
  object is checked against the current positions of all the others, so with moving noise
  alone every object ends with exactly its true contacts. Objects wedged between neighbours
  (a block in a stack) can essentially never be accepted and keep their place. The accepted
  position *and* angle (the push-apart may rotate a body) are written back into the spec;
  objects start at rest, as in the original scene.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk as pm
from pymunk._chipmunk_cffi import lib

from puzzles.noise.params import NoiseParams
from puzzles.physics import Physics
from puzzles.spec import PuzzleSpec, SceneObject, parse_spec
from puzzles.world import Simulation

__all__ = ["MAX_MOVING_DRAWS", "SceneContacts", "border_walls", "noisy_spec", "scene_contacts",
           "static_groups"]

MAX_MOVING_DRAWS = 50
"""Default number of draws of moving-object noise per object before it is left in place."""

RESOLVE_STEPS = 10
RESOLVE_DT = 0.1


def _positive_factor(rng: np.random.Generator, sd: float) -> float:
    """``1 + sd * z`` with ``z`` standard normal, truncated to be non-negative (rejection)."""
    while True:
        f = 1.0 + sd * float(rng.standard_normal())
        if f >= 0:
            return f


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
                  sd: float, rng: np.random.Generator, max_moving_draws: int,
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
        for _ in range(max_moving_draws):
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
               max_moving_draws: int = MAX_MOVING_DRAWS,
               physics: Physics | None = None) -> PuzzleSpec:
    r"""One perceptual and property noise sample of a scene (see the module docstring).

    Args:
        spec: the true scene.
        params: noise levels; only the scene fields are used here (collision noise is
            :func:`collision_noise`).
        rng: the random generator (advanced by the draws; nothing is drawn for zero levels).
        contacts: ``scene_contacts(spec)``, if already computed (it only depends on the spec).
        max_moving_draws: draws of moving-object noise per object before it is left in place.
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
            _moving_noise(spec, objs, contacts, params.position_moving, rng, max_moving_draws,
                          physics)
    return _with_objects(spec, objs, f"noisy {spec.name}")
