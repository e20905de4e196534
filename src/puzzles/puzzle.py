r"""A puzzle you can act on: ``Puzzle.run(action) -> Rollout``, with PHYRE's plain API in mind.

A :class:`Puzzle` is a spec, the physics it runs under and its action space. What an action is
(a tool at a point, a ball of some radius, ...) is the action space's business
(:mod:`puzzles.actions`): the puzzle only asks it to check an action and to say what the world
places for it. Illegal actions are never simulated.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from functools import cached_property
from typing import Any

import numpy as np
from pydantic import ValidationError

from puzzles.actions import ActionSpace, ToolPlacementSpace
from puzzles.physics import Physics
from puzzles.probes import DiscProbe, ToolProbe
from puzzles.rollout import ILLEGAL, Rollout, SettleRule
from puzzles.spec import ANY, MAX_COORDINATE, PuzzleSpec, format_errors
from puzzles.stepping import simulate
from puzzles.world import Simulation, resolve_physics

__all__ = ["Puzzle", "check_instance"]


def check_instance(value: Any, cls: type, name: str, hint: str = "") -> Any:
    r"""``value`` if it is a ``cls``: the one type check of arguments such as a puzzle or a spec.

    Args:
        value: the argument.
        cls: the class it must be.
        name: the argument's name, for the message.
        hint: appended to the message (e.g. how to get a ``cls``).

    Raises:
        TypeError: it is not (one line naming the argument, the class and the type given).
    """
    if isinstance(value, cls):
        return value
    raise TypeError(f"{name} must be a {cls.__module__.split('.')[0]}.{cls.__name__}, "
                    f"got {type(value).__name__}{hint}")


def with_overrides(physics: Physics, **changes: Any) -> Physics:
    r"""``physics`` with the fields in ``changes`` replaced (``None``: kept), validated as a
    puzzle file's ``physics`` section is: the same bounds (``docs/format.md``), and only real
    numbers (not ``True``, not ``"5"``).

    Raises:
        ValueError: a value the section would refuse (one line naming the field and value).
    """
    changes = {k: v for k, v in changes.items() if v is not None}
    if not changes:
        return physics
    try:
        return Physics.model_validate({**dict(physics), **changes}, strict=True)
    except ValidationError as err:
        raise ValueError(f"Puzzle {format_errors(err)}") from None


_SPEC_HINT = ("; load it first, e.g. puzzles.load_spec(path), or get the whole puzzle with "
              "get_family('vt').load_puzzle(name)")


class Puzzle:
    r"""A puzzle you can act on.

    Args:
        spec: the puzzle specification.
        max_time: time limit of a run, clock seconds; default the physics'.
        clock_step: clock seconds per recorded step; default the physics'.
        action_space: the class (or any callable of the puzzle) giving the puzzle's
            :class:`~puzzles.actions.ActionSpace`; default: placing one of the spec's tools.
        physics: the run rules (:class:`~puzzles.physics.Physics`); default the spec's own
            (``spec.physics``), as the library's and :func:`~puzzles.load_vt_level`'s specs
            carry.
        family: the benchmark family (:class:`~puzzles.families.base.Family`) the puzzle
            belongs to, whose defaults (e.g. :attr:`~puzzles.families.base.Family.
            effect_defaults`) apply to it; ``None`` for a puzzle of no family.

    Raises:
        TypeError: ``spec`` is not a :class:`~puzzles.spec.PuzzleSpec`.
        ValueError: no physics (none given, none in the spec), or a ``max_time`` or
            ``clock_step`` that is not a number within the bounds of ``docs/format.md``
            (names the argument and the value).
    """

    def __init__(self, spec: PuzzleSpec, max_time: float | None = None,
                 clock_step: float | None = None,
                 action_space: Callable[[Puzzle], ActionSpace] = ToolPlacementSpace, *,
                 physics: Physics | None = None, family: Any = None):
        self.spec = check_instance(spec, PuzzleSpec, "spec", _SPEC_HINT if isinstance(spec, str)
                                   else "")
        self.physics = with_overrides(resolve_physics(spec, physics), max_time=max_time,
                                      clock_step=clock_step)
        self._space_factory = action_space
        self.family = family

    def __repr__(self) -> str:
        return f"Puzzle({self.name!r}, {self.action_space!r})"

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def tool_names(self) -> list[str]:
        return self.spec.tool_names

    @property
    def max_time(self) -> float:
        r"""Time limit of a run, clock seconds (``physics.max_time``)."""
        return self.physics.max_time

    @property
    def clock_step(self) -> float:
        r"""Clock seconds per recorded step (``physics.clock_step``)."""
        return self.physics.clock_step

    @property
    def width(self) -> float:
        return self.spec.world.width

    @property
    def height(self) -> float:
        return self.spec.world.height

    def with_time_limit(self, max_time: float) -> Puzzle:
        r"""The same puzzle (spec, physics, action space) with another time limit.

        Raises:
            ValueError: ``max_time`` is not a number within the bounds (as :class:`Puzzle`).
        """
        return Puzzle(self.spec, max_time=max_time, action_space=self._space_factory,
                      physics=self.physics, family=self.family)

    @cached_property
    def action_space(self) -> ActionSpace:
        r"""The puzzle's :class:`~puzzles.actions.ActionSpace`."""
        return self._space_factory(self)

    def dynamic_objects(self) -> list[str]:
        """Names of the puzzle's dynamic objects, in puzzle order."""
        return [o.name for o in self.spec.objects if getattr(o, "dynamic", False)]

    def targets(self) -> list[str]:
        """Objects whose arrival (or contact) the goal condition asks for."""
        g = self.spec.goal
        if g.kind == "touch":
            return [n for n in g.objects if n != ANY]
        return (
            list(g.objects)
            if not g.any_object
            else [n for n in self.dynamic_objects() if n not in g.exclude]
        )

    def check_action(self, action: Any) -> Any:
        """Coerce and validate an action, raising :class:`~puzzles.actions.ActionError`."""
        return self.action_space.check(action)

    def new_simulation(self, spec: PuzzleSpec | None = None) -> Simulation:
        r"""A fresh world of ``spec`` (default the puzzle's) under the puzzle's physics."""
        return Simulation(spec or self.spec, self.physics)

    def is_legal(self, action: Any) -> bool:
        r"""Whether the action can be placed (as the physics' placement rule says: inside the
        world, overlapping nothing)."""
        a = self.check_action(action)
        if not self.action_space.admits(a):
            return False
        return self.new_simulation().place(self.action_space.placement(a))

    def legal_mask(self, actions: Iterable[Any]) -> np.ndarray:
        r"""Legality of many actions at once, on one world stepped once by the placement
        rule's ``check_step``.

        The exact check (:meth:`is_legal`, :meth:`run`) steps a fresh world once per part
        placed; with Virtual Tools' 1e-6 s step, stepping once moves resting bodies by ~1e-10
        px, so the answers agree except for placements that touch an object to within that
        distance.
        """
        space = self.action_space
        check, place, probes = space.check, space.placement, self._probes
        # World.contains (or, without it, spec.within_bounds) inlined as chained comparisons:
        # this loop screens every candidate set, and a call per action would cost more than the
        # comparisons themselves. They are False for NaN, so no finiteness test is needed.
        lo, w, h = ((0.0, self.width, self.height) if self.physics.placement.inside_world
                    else (-MAX_COORDINATE, MAX_COORDINATE, MAX_COORDINATE))
        out = []
        admits = space.admits
        for action in actions:
            a = check(action)
            parts, x, y, radius = place(a)
            ok = lo < x < w and lo < y < h and admits(a)
            if ok and radius is not None:
                ok = 0 < radius < MAX_COORDINATE and not self._disc_probe.overlaps(x, y, radius)
            elif ok:
                probe = probes.get(id(parts))
                ok = not (probe or self._probe(parts)).overlaps(x, y)
            out.append(ok)
        return np.array(out, dtype=bool)

    def _probe(self, parts) -> ToolProbe:
        """The reusable overlap check of a placement's parts (one per distinct parts list,
        which the probe keeps alive so that its id stays unique)."""
        probe = self._probes.get(id(parts))
        if probe is None:
            probe = self._probes[id(parts)] = self._probe_world.probe(parts)
            probe.parts = parts
        return probe

    @cached_property
    def _probe_world(self) -> Simulation:
        sim = self.new_simulation()
        sim.space.step(self.physics.placement.check_step)
        return sim

    @cached_property
    def _probes(self) -> dict[int, ToolProbe]:
        return {}

    @cached_property
    def _disc_probe(self) -> DiscProbe:
        return DiscProbe(self._probe_world)

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        # pymunk spaces do not pickle
        for key in ("_probes", "_probe_world", "_disc_probe", "action_space"):
            state.pop(key, None)
        return state

    def run(
        self,
        action: Any = None,
        record: bool = True,
        spec: PuzzleSpec | None = None,
        on_build: Callable[[Simulation], None] | None = None,
        settle: SettleRule | None = None,
    ) -> Rollout:
        r"""Simulate an action (``None``: nothing placed at all).

        Args:
            action: an action of the puzzle's space (e.g. an :class:`~puzzles.actions.Action`
                or ``(tool, x, y)``); ``None`` runs the scene untouched.
            record: keep the trajectory (otherwise only the outcome).
            spec: run this variant of the puzzle's spec instead (used by the noisy simulator).
            on_build: called with the new simulation before anything is placed (e.g. to
                install collision noise).
            settle: stop the physics early once every body is still (see
                :class:`~puzzles.rollout.SettleRule`); ``None`` runs to the win, sleep or the
                time limit.

        Returns:
            The rollout. An illegal action has status :attr:`~puzzles.rollout.Status.ILLEGAL`
            and was not simulated.
        """
        a = None if action is None else self.check_action(action)
        sim = self.new_simulation(spec)
        if on_build is not None:
            on_build(sim)
        if a is not None:
            p = self.action_space.placement(a, spec)
            if not (self.action_space.admits(a) and sim.place(p)):
                return Rollout(a, ILLEGAL)
        return simulate(sim, self.max_time, a, record, settle=settle)

    @cached_property
    def baseline(self) -> Rollout:
        """The no-action rollout (the counterfactual), computed once."""
        return self.run(None)

    def run_many(
        self,
        actions: Iterable[Any],
        n_jobs: int = -1,
        record: bool = True,
        batch_size: int | str = "auto",
    ) -> list[Rollout]:
        """Run many actions across processes (joblib); results keep the input order."""
        from joblib import Parallel, delayed

        actions = [self.check_action(a) for a in actions]
        if n_jobs == 1 or len(actions) < 2:
            return [self.run(a, record) for a in actions]
        return Parallel(n_jobs=n_jobs, batch_size=batch_size)(
            delayed(self.run)(a, record) for a in actions
        )

