"""Puzzles you can act on: ``Puzzle.run(action) -> Rollout``.

A rollout records, every clock step (0.1 s), the position, angle, velocity and axis-aligned box
of every dynamic object and of the placed tool. Illegal actions are never simulated. A run ends
at the win, at the time limit, or early once every body sleeps (nothing can move again; the
clock alone then decides whether a goal timer already running completes). A :class:`SettleRule`
can also end a run's physics once every body has been nearly still for a while with no goal
timer running: an approximation meant for imagined rollouts, whose collision noise keeps
resting contacts jittering so that bodies never fall asleep.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from pymunk._chipmunk import lib as _cp

from puzzles.goals import NOT_IN
from puzzles.spec import PuzzleSpec
from puzzles.world import PLACEMENT_CHECK_STEP, Simulation, ToolProbe

ILLEGAL, SOLVED, UNSOLVED = "illegal", "solved", "unsolved"


@dataclass(frozen=True)
class SettleRule:
    r"""When a run whose bodies no longer move may stop before its time limit.

    The physics stops once, for ``duration`` seconds of clock in a row, every dynamic body
    (the tool included) moves slower than ``speed`` and turns slower than ``angular_speed``,
    while no goal timer is running. The rest of the run is recorded as that last state, as for
    sleeping bodies, so a settled run ends unsolved at the time limit. Unlike sleep this is not
    exact: a body creeping below ``speed`` is frozen. It is meant for noisy imagined rollouts,
    whose collision noise keeps resting contacts from ever sleeping.

    Attributes:
        speed: linear speed under which a body counts as still, px/s.
        angular_speed: angular speed under which a body counts as still, rad/s.
        duration: how long every body must stay still, clock seconds.

    Raises:
        ValueError: a threshold that is not a positive finite number (names the field).
    """

    speed: float = 2.0
    angular_speed: float = 0.05
    duration: float = 1.0

    def __post_init__(self) -> None:
        for name in ("speed", "angular_speed", "duration"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and value > 0):
                raise ValueError(f"SettleRule.{name} must be a positive finite number, "
                                 f"got {value!r}")

    @classmethod
    def coerce(cls, value: Any, where: str = "settle") -> SettleRule | None:
        """Accept a :class:`SettleRule`, ``None`` or a dict of its fields (as JSON configs
        give); anything else raises ``ValueError`` naming ``where``."""
        if value is None or isinstance(value, SettleRule):
            return value
        if isinstance(value, dict):
            try:
                return cls(**value)
            except TypeError as err:
                raise ValueError(f"{where}: {err}") from err
        raise ValueError(f"{where} must be None or a SettleRule (or a dict of its fields), "
                         f"got {value!r}")


def _still(bodies: list, rule: SettleRule) -> bool:
    """Whether every Chipmunk body in ``bodies`` is below the rule's speeds."""
    v2, w = rule.speed ** 2, rule.angular_speed
    for b in bodies:
        v = _cp.cpBodyGetVelocity(b)
        if v.x * v.x + v.y * v.y >= v2 or abs(_cp.cpBodyGetAngularVelocity(b)) >= w:
            return False
    return True


class ActionError(ValueError):
    """An action that does not name a tool of the puzzle or a finite position."""


@dataclass(frozen=True)
class Action:
    """Place ``tool`` with its placement point at ``(x, y)`` (pixels, y up)."""

    tool: str
    x: float
    y: float

    @classmethod
    def coerce(cls, action: Any) -> Action:
        """Accept an :class:`Action`, ``(tool, x, y)``, ``(tool, (x, y))`` or a dict."""
        if isinstance(action, Action):
            return action
        if isinstance(action, dict):
            x, y = action["position"]
            return cls(str(action["tool"]), float(x), float(y))
        if len(action) == 2:
            tool, (x, y) = action
        else:
            tool, x, y = action
        return cls(str(tool), float(x), float(y))


@dataclass
class Rollout:
    r"""The outcome and trajectory of one action.

    Attributes:
        status: ``"illegal"``, ``"solved"`` or ``"unsolved"``.
        time: clock time when the run stopped (the win time when solved), seconds.
        names: ``n`` tracked objects: the puzzle's dynamic objects, then ``"PLACED"`` (the tool).
        times: ``T`` clock times, from 0 (right after placement).
        positions: ``T x n x 2`` body positions (centroids for polygons, centres for balls).
        angles: ``T x n`` body angles (radians).
        velocities: ``T x n x 2`` linear velocities (px/s).
        boxes: ``T x n x 4`` axis-aligned boxes ``(xmin, ymin, xmax, ymax)``.
    """

    action: Action | None
    status: str
    time: float = 0.0
    names: list[str] = field(default_factory=list)
    times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 2)))
    angles: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    velocities: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 2)))
    boxes: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 4)))

    @property
    def legal(self) -> bool:
        return self.status != ILLEGAL

    @property
    def solved(self) -> bool:
        return self.status == SOLVED

    def index(self, name: str) -> int:
        return self.names.index(name)

    def track(self, name: str) -> np.ndarray:
        """``T x 2`` positions of one object."""
        return self.positions[:, self.index(name)]


class _Recorder:
    """Reads body states every clock step; boxes are derived afterwards with numpy."""

    def __init__(self, sim: Simulation):
        self.entities = sim.dynamic_entities()
        self.bodies = [e.body._body for e in self.entities]  # Chipmunk handles: fast reads
        self.names = [e.name for e in self.entities]
        self.times: list[float] = []
        self.rows: list[list[tuple[float, ...]]] = []

    def record(self, t: float) -> None:
        self.times.append(t)
        row = []
        for b in self.bodies:
            p, v = _cp.cpBodyGetPosition(b), _cp.cpBodyGetVelocity(b)
            row.append((p.x, p.y, _cp.cpBodyGetAngle(b), v.x, v.y))
        self.rows.append(row)

    def repeat_last(self, t: float) -> None:
        self.times.append(t)
        self.rows.append(self.rows[-1])

    def fill(self, rollout: Rollout) -> Rollout:
        n = len(self.names)
        data = np.array(self.rows, dtype=float).reshape(len(self.rows), n, 5)
        rollout.names = self.names
        rollout.times = np.array(self.times)
        rollout.positions = data[:, :, 0:2]
        rollout.angles = data[:, :, 2]
        rollout.velocities = data[:, :, 3:5]
        rollout.boxes = (
            np.stack([_boxes(e, data[:, i]) for i, e in enumerate(self.entities)], axis=1)
            if n
            else np.zeros((len(self.rows), 0, 4))
        )
        return rollout


def _boxes(entity, states: np.ndarray) -> np.ndarray:
    """``T x 4`` boxes of one entity from its ``T x 5`` states (x, y, angle, vx, vy)."""
    points, pads = entity.local_points()
    pts, pad = np.asarray(points), np.asarray(pads)
    c, s = np.cos(states[:, 2:3]), np.sin(states[:, 2:3])
    wx = states[:, 0:1] + c * pts[:, 0] - s * pts[:, 1]
    wy = states[:, 1:2] + s * pts[:, 0] + c * pts[:, 1]
    return np.stack(
        [(wx - pad).min(1), (wy - pad).min(1), (wx + pad).max(1), (wy + pad).max(1)], axis=1
    )


def simulate(
    sim: Simulation,
    max_time: float,
    action: Action | None = None,
    record: bool = True,
    stop_when_asleep: bool = True,
    settle: SettleRule | None = None,
) -> Rollout:
    """Run a prepared simulation (tool already placed) to the win or ``max_time``."""
    rec = _Recorder(sim) if record else None
    if rec:
        rec.record(0.0)
    t = 0.0
    frozen = False  # asleep, or settled: the bodies never move again
    bodies = [e.body._body for e in sim.dynamic_entities()] if settle else []
    still_since = None
    while True:
        if frozen:
            sim.time += sim.clock_step  # only the clock runs
        else:
            sim.step()
        t += sim.clock_step
        if rec:
            rec.repeat_last(t) if frozen else rec.record(t)
        frozen = frozen or (stop_when_asleep and sim.all_asleep())
        if settle is not None and not frozen:
            if sim.tracker.time_in() == NOT_IN and _still(bodies, settle):
                still_since = t if still_since is None else still_since
                frozen = t - still_since >= settle.duration - 1e-9
            else:
                still_since = None
        if sim.won() or t >= max_time:
            break
    out = Rollout(action, SOLVED if sim.won() else UNSOLVED, time=t)
    return rec.fill(out) if rec else out


class Puzzle:
    r"""A puzzle you can act on, with PHYRE's plain simulator API in mind.

    Args:
        spec: the puzzle specification.
        max_time: time limit of a run, clock seconds (20 in Virtual Tools).
        clock_step: clock seconds per recorded step (0.1 in Virtual Tools).
    """

    def __init__(self, spec: PuzzleSpec, max_time: float = 20.0, clock_step: float = 0.1):
        self.spec = spec
        self.max_time = max_time
        self.clock_step = clock_step

    def __repr__(self) -> str:
        return f"Puzzle({self.name!r}, tools={self.tool_names})"

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def tool_names(self) -> list[str]:
        return self.spec.tool_names

    @property
    def width(self) -> float:
        return self.spec.world.width

    @property
    def height(self) -> float:
        return self.spec.world.height

    def dynamic_objects(self) -> list[str]:
        """Names of the puzzle's dynamic objects, in puzzle order."""
        return [o.name for o in self.spec.objects if getattr(o, "dynamic", False)]

    def targets(self) -> list[str]:
        """Objects whose arrival (or contact) the goal condition asks for."""
        g = self.spec.goal
        if g.kind == "touch":
            return [n for n in g.objects if n != "*"]
        return (
            list(g.objects)
            if not g.any_object
            else [n for n in self.dynamic_objects() if n not in g.exclude]
        )

    def check_action(self, action: Any) -> Action:
        """Coerce and validate an action, raising :class:`ActionError` on a bad tool or number."""
        try:
            a = Action.coerce(action)
        except (TypeError, ValueError, KeyError) as err:
            raise ActionError(f"not an action: {action!r} ({err})") from None
        if a.tool not in self.spec.tools:
            raise ActionError(
                f"puzzle {self.name!r} has no tool {a.tool!r}; tools are {self.tool_names}"
            )
        return a

    def new_simulation(self, spec: PuzzleSpec | None = None) -> Simulation:
        return Simulation(spec or self.spec, self.clock_step)

    def is_legal(self, action: Any) -> bool:
        """Whether the tool can be placed there (inside the world, overlapping nothing)."""
        a = self.check_action(action)
        if not (math.isfinite(a.x) and math.isfinite(a.y)):
            return False
        return self.new_simulation().place_tool(self.spec.tools[a.tool], a.x, a.y)

    def legal_mask(self, actions: Iterable[Any]) -> np.ndarray:
        """Legality of many actions at once, on one world stepped once by 1e-6 s.

        The exact check (:meth:`is_legal`, :meth:`run`) steps a fresh world by 1e-6 s per tool
        part; stepping once moves resting bodies by ~1e-10 px, so the answers agree except for
        placements that touch an object to within that distance.
        """
        probes = self._probes
        out = []
        for action in actions:
            a = self.check_action(action)
            ok = (
                math.isfinite(a.x)
                and math.isfinite(a.y)
                and 0 < a.x < self.width
                and 0 < a.y < self.height
            )
            out.append(ok and not probes[a.tool].overlaps(a.x, a.y))
        return np.array(out, dtype=bool)

    @cached_property
    def _probes(self) -> dict[str, ToolProbe]:
        sim = self.new_simulation()
        sim.space.step(PLACEMENT_CHECK_STEP)
        return {name: sim.probe(parts) for name, parts in self.spec.tools.items()}

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state.pop("_probes", None)  # pymunk spaces with callbacks do not pickle
        return state

    def run(
        self,
        action: Any = None,
        record: bool = True,
        spec: PuzzleSpec | None = None,
        on_build: Callable[[Simulation], None] | None = None,
        settle: SettleRule | None = None,
    ) -> Rollout:
        r"""Simulate an action (``None``: no tool at all).

        Args:
            action: an :class:`Action` or ``(tool, x, y)``; ``None`` runs the scene untouched.
            record: keep the trajectory (otherwise only the outcome).
            spec: run this variant of the puzzle's spec instead (used by the noisy simulator).
            on_build: called with the new simulation before the tool is placed (e.g. to
                install collision noise).
            settle: stop the physics early once every body is still (see
                :class:`SettleRule`); ``None`` runs to the win, sleep or the time limit.

        Returns:
            The rollout. An illegal action has status ``"illegal"`` and was not simulated.
        """
        a = None if action is None else self.check_action(action)
        sim = self.new_simulation(spec)
        if on_build is not None:
            on_build(sim)
        if a is not None:
            if not (math.isfinite(a.x) and math.isfinite(a.y)):
                return Rollout(a, ILLEGAL)
            if not sim.place_tool((spec or self.spec).tools[a.tool], a.x, a.y):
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
