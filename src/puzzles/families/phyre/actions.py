r"""PHYRE's BALL tier: place one red ball, given as a point of the unit cube ``(x, y, r)``.

The mapping is PHYRE's (``phyre/action_mappers.py``, ``SingleBallActionMapper``): the centre is
``(x * 255, y * 255)`` px and the radius ``2 + 30 r`` px. An action is valid when every value
lies in ``[0, 1]`` and the ball lies inside the scene (``r <= x <= 256 - r`` in pixels, before
rounding); PHYRE then truncates the centre to whole pixels and rounds the radius (Python's
``round``), and the rounded ball must not overlap a body, though it may touch one (the world's
placement check, with PHYRE's placement rule's ``disc_overlap``: it agrees with the real
PHYRE's invalid flag on all 1,760 actions of ``dev.csv``). Invalid actions are never
simulated, and agents never count them as attempts.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from puzzles.actions import ActionError, ActionSpace, Placement
from puzzles.families.phyre.physics import SCENE_SIZE
from puzzles.families.phyre.priors import BallObjectPrior
from puzzles.puzzle import Puzzle
from puzzles.spec import PuzzleSpec

__all__ = ["BallAction", "BallSpace", "MAX_RADIUS", "MIN_RADIUS", "ball_pixels"]

MIN_RADIUS = 2
MAX_RADIUS = SCENE_SIZE // 8
_POSITION_SCALE = SCENE_SIZE - 1
_OUTLINE_SIDES = 16


@dataclass(frozen=True)
class BallAction:
    """A red ball: centre ``(x * 255, y * 255)`` px, radius ``2 + 30 r`` px (unit values)."""

    x: float
    y: float
    r: float


def ball_pixels(action: BallAction) -> tuple[float, float, float]:
    r"""``(x, y, radius)`` in pixels before PHYRE's rounding."""
    return (action.x * _POSITION_SCALE, action.y * _POSITION_SCALE,
            MIN_RADIUS + action.r * (MAX_RADIUS - MIN_RADIUS))


@lru_cache(maxsize=64)
def _outline(radius: int) -> tuple[tuple[tuple[float, float], ...], ...]:
    """A regular polygon inscribed in the disc, for readers that need polygons."""
    return (tuple((radius * math.cos(2 * math.pi * i / _OUTLINE_SIDES),
                   radius * math.sin(2 * math.pi * i / _OUTLINE_SIDES))
                  for i in range(_OUTLINE_SIDES)),)


def _number(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, float, np.integer, np.floating))


class BallSpace(ActionSpace):
    r"""Actions :class:`BallAction`: three continuous unit columns ``(x, y, r)``, no category.

    The unit encoding is the action itself (PHYRE's action is already a point of the cube).
    """

    dim = 3
    cat_dims: list[int] = []
    cube_dim = 3

    def __init__(self, puzzle: Puzzle) -> None:
        super().__init__(puzzle)
        self.categories = [None]
        self.lower, self.upper = np.zeros(3), np.ones(3)

    def check(self, action: Any) -> BallAction:
        if isinstance(action, BallAction):
            values = (action.x, action.y, action.r)
        elif isinstance(action, dict):
            try:
                values = (action["x"], action["y"], action["r"])
            except KeyError as err:
                raise ActionError(f"a ball action needs x, y and r; missing {err}") from None
        else:
            values = tuple(np.asarray(action, dtype=object).reshape(-1)) \
                if not isinstance(action, str) else ()
        if len(values) != 3 or not all(_number(v) and math.isfinite(v) for v in values):
            raise ActionError(f"not a ball action (x, y, r) of finite numbers: {action!r}")
        return BallAction(*(float(v) for v in values))

    def split(self, action: BallAction) -> tuple[int, np.ndarray]:
        return 0, np.array([action.x, action.y, action.r])

    def join(self, category: int, values: Sequence[float]) -> BallAction:
        return BallAction(float(values[0]), float(values[1]), float(values[2]))

    def admits(self, action: BallAction) -> bool:
        r"""PHYRE's validity before the occlusion test: values in ``[0, 1]`` and the ball
        inside the scene."""
        if not all(0.0 <= v <= 1.0 for v in (action.x, action.y, action.r)):
            return False
        x, y, radius = ball_pixels(action)
        return radius <= x <= SCENE_SIZE - radius and radius <= y <= SCENE_SIZE - radius

    def default_prior(self, **settings: Any) -> BallObjectPrior:
        r"""SSUP's object prior adapted to the ball
        (:class:`~puzzles.families.phyre.priors.BallObjectPrior`), with ``settings`` (its
        fields: ``sigma``, ``max_tries``) over its defaults."""
        return BallObjectPrior(**settings)

    def describe(self) -> dict[str, Any]:
        r"""As :meth:`ActionSpace.describe <puzzles.actions.ActionSpace.describe>`: ``X,Y,R``,
        the ball's centre and radius as unit values."""
        return {"form": "X,Y,R: the ball's centre and radius as values in [0, 1], e.g. "
                        "0.5,0.8,0.3",
                "columns": self._columns(["x", "y", "r"]), "categories": [None]}

    def pixel_size(self) -> np.ndarray:
        r"""One pixel in ``(x, y, r)``: ``1/255`` for the centre, ``1/30`` for the radius."""
        return np.array([1.0 / _POSITION_SCALE, 1.0 / _POSITION_SCALE,
                         1.0 / (MAX_RADIUS - MIN_RADIUS)])

    def placement(self, action: BallAction, spec: PuzzleSpec | None = None) -> Placement:
        r"""The ball PHYRE simulates: centre truncated to whole pixels, radius rounded."""
        x, y, radius = ball_pixels(action)
        r = round(radius)
        return Placement(_outline(r), float(int(x)), float(int(y)), float(r))

    def inside(self, values: np.ndarray) -> np.ndarray:
        r"""Rows of ``n x 3`` values inside the closed unit cube (PHYRE accepts 0 and 1)."""
        values = np.asarray(values, dtype=float)
        return ((values >= 0.0) & (values <= 1.0)).all(axis=-1)

    def to_unit(self, actions: Sequence[Any]) -> np.ndarray:
        rows = [self.split(self.check(a))[1] for a in actions]
        return np.array(rows, dtype=float).reshape(len(rows), 3)

    def from_unit(self, U: np.ndarray) -> list[BallAction]:
        return [BallAction(float(x), float(y), float(r))
                for x, y, r in np.asarray(U, dtype=float).reshape(-1, 3)]

    def from_cube(self, U: np.ndarray) -> list[BallAction]:
        return self.from_unit(U)
