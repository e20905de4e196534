"""Rollouts: what one run of a puzzle recorded, and the rule that may end it early.

A rollout records, every clock step, the position, angle, velocity and axis-aligned box
of every dynamic object and of the placed tool. Illegal actions are never simulated. A run ends
at the win, at the time limit, or early once every body sleeps (nothing can move again; the
clock alone then decides whether a goal timer already running completes). A :class:`SettleRule`
can also end a run's physics once every body has been nearly still for a while with no goal
timer running: an approximation meant for imagined rollouts, whose collision noise keeps
resting contacts jittering so that bodies never fall asleep. The loop that runs a world into a
rollout is :func:`puzzles.stepping.simulate`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np


class Status(str, Enum):
    r"""The outcome of a run, as PHYRE's ``SimulationStatus``.

    A ``str`` subclass whose values are the plain words, so ``status == "solved"``, JSON dumps
    and formatting read as the words themselves.
    """

    ILLEGAL = "illegal"
    SOLVED = "solved"
    UNSOLVED = "unsolved"

    def __str__(self) -> str:
        return self.value

    __format__ = str.__format__

    @property
    def legal(self) -> bool:
        r"""Whether the action was placed and simulated."""
        return self is not Status.ILLEGAL


ILLEGAL, SOLVED, UNSOLVED = Status.ILLEGAL, Status.SOLVED, Status.UNSOLVED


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


@dataclass
class Rollout:
    r"""The outcome and trajectory of one action.

    Attributes:
        status: a :class:`Status` (``"illegal"``, ``"solved"`` or ``"unsolved"``).
        time: clock time when the run stopped (the win time when solved), seconds.
        names: ``n`` tracked objects: the puzzle's dynamic objects, then the placed body.
        placed: the placed body's name (the physics' ``placement.name``), ``None`` when
            nothing was placed (no action, or an illegal one).
        times: ``T`` clock times, from 0 (right after placement).
        positions: ``T x n x 2`` body positions (centroids for polygons, centres for balls).
        angles: ``T x n`` body angles (radians).
        velocities: ``T x n x 2`` linear velocities (px/s).
        boxes: ``T x n x 4`` axis-aligned boxes ``(xmin, ymin, xmax, ymax)``. A recorded
            rollout derives them from its trajectory when they are first read, since most
            scores never read them.
        goal_held: the longest time the goal condition held without a break, seconds: for a
            polled touch goal (PHYRE's) its longest streak of touching clock steps times the
            clock step (at least 3 s when solved); 0.0 for other goals.
    """

    action: Any
    status: Status
    time: float = 0.0
    names: list[str] = field(default_factory=list)
    times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 2)))
    angles: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    velocities: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 2)))
    boxes: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 4)))
    placed: str | None = None
    goal_held: float = 0.0

    def __post_init__(self) -> None:
        self.status = Status(self.status)  # a plain word becomes the enum; others raise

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

    def _boxes_later(self, entities: list, states: np.ndarray) -> None:
        """Derive :attr:`boxes` from ``T x n x 5`` ``states`` of ``entities`` when first read."""
        del self.boxes
        self._box_source = (entities, states)

    def __getattr__(self, name: str) -> Any:
        # Reached only when normal lookup fails: for boxes, once, if they were deferred.
        source = self.__dict__.pop("_box_source", None) if name == "boxes" else None
        if source is None:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        entities, states = source
        self.boxes = (np.stack([_boxes(e, states[:, i]) for i, e in enumerate(entities)], axis=1)
                      if entities else np.zeros((len(states), 0, 4)))
        return self.boxes

    def __getstate__(self) -> dict:
        self.boxes  # noqa: B018 - deferred boxes are derived: their source holds pymunk shapes
        return self.__dict__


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
