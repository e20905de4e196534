r"""A tiny benchmark family for the tests: drop a ball at a chosen x so that it knocks a ball
off a ledge, down a ramp and into a goal.

It is a family as any other: a folder with its puzzles, action space, attempt cap, splits and
physics, registered with :func:`puzzles.families.register_family` (or named to ``pik-bench`` as
``ramp_family:FAMILY``). Its action has one continuous value and no category, unlike Virtual
Tools' three-column tool placements, so it exercises every agent's generic path.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from puzzles.actions import ActionError, ActionSpace, Placement
from puzzles.families import Family, UnknownPuzzleError
from puzzles.physics import Physics, PlacementRule
from puzzles.puzzle import Puzzle
from puzzles.spec import PuzzleSpec, parse_spec

WIDTH, HEIGHT, DROP_Y, RADIUS = 300.0, 200.0, 180.0, 8.0
LEDGES = {"Ramp": 100.0, "Ramp_low": 80.0, "Ramp_high": 120.0}  # ledge top heights
RAMP_PHYSICS = Physics(clock_step=0.1, max_time=8.0, substep_rule="exact", sleep_threshold=2.0,
                       placement=PlacementRule(check_step=1e-6, name="dropped"))
"""Not Virtual Tools' rules: exact substeps, an 8 s limit, the placed body named "dropped"."""


@dataclass(frozen=True)
class Drop:
    """Drop the ball with its centre at ``(x, DROP_Y)``."""

    x: float


def _ball(r: float, n: int = 12) -> list[list[float]]:
    """A regular ``n``-gon of radius ``r`` around the placement point."""
    return [[r * math.cos(-2 * math.pi * i / n), r * math.sin(-2 * math.pi * i / n)]
            for i in range(n)]


class DropSpace(ActionSpace):
    r"""Actions ``Drop(x)``: one continuous column ``x / width``, no categorical one."""

    dim = 1
    cat_dims: list[int] = []
    cube_dim = 1

    def __init__(self, puzzle: Puzzle) -> None:
        super().__init__(puzzle)
        self.categories = [None]
        self.lower, self.upper = np.zeros(1), np.array([puzzle.width])

    def check(self, action: Any) -> Drop:
        if isinstance(action, dict):
            action = action.get("x")
        x = action.x if isinstance(action, Drop) else action
        if isinstance(x, bool) or not isinstance(x, (int, float, np.floating, np.integer)):
            raise ActionError(f"not a drop: {action!r}")
        return Drop(float(x))

    def split(self, action: Drop) -> tuple[int, np.ndarray]:
        return 0, np.array([action.x])

    def join(self, category: int, values: Sequence[float]) -> Drop:
        return Drop(float(values[0]))

    def placement(self, action: Drop, spec: PuzzleSpec | None = None) -> Placement:
        return Placement((spec or self.puzzle.spec).tools["ball"], action.x, DROP_Y)

    def to_unit(self, actions: Sequence[Any]) -> np.ndarray:
        return np.array([[self.check(a).x / self.upper[0]] for a in actions]).reshape(-1, 1)

    def from_unit(self, U: np.ndarray) -> list[Drop]:
        return [Drop(float(u) * float(self.upper[0])) for u in np.asarray(U).reshape(-1)]

    def from_cube(self, U: np.ndarray) -> list[Drop]:
        return self.from_unit(U)


def ramp_spec(name: str, ledge: float) -> PuzzleSpec:
    r"""The puzzle: a ball on a ledge ``ledge`` px high, a ramp from the ledge to a goal."""
    top = ledge + 10
    return parse_spec({
        "name": name,
        "world": {"width": WIDTH, "height": HEIGHT, "gravity": 300.0, "substep": 0.01},
        "objects": [
            {"name": "floor", "kind": "poly", "vertices": [[0, 0], [300, 0], [300, 5], [0, 5]]},
            {"name": "left_wall", "kind": "poly",
             "vertices": [[0, 0], [5, 0], [5, 200], [0, 200]]},
            {"name": "right_wall", "kind": "poly",
             "vertices": [[295, 0], [300, 0], [300, 200], [295, 200]]},
            {"name": "ledge", "kind": "poly",
             "vertices": [[0, ledge], [120, ledge], [120, top], [0, top]]},
            {"name": "ramp", "kind": "poly",
             "vertices": [[120, ledge], [120, top], [260, 20], [260, 10]]},
            {"name": "target", "kind": "ball", "dynamic": True, "center": [113, top + 10],
             "radius": 10, "color": "red"},
            {"name": "goal", "kind": "goal",
             "vertices": [[250, 5], [295, 5], [295, 60], [250, 60]]},
        ],
        "goal": {"kind": "in_goal", "goal": "goal", "objects": ["target"], "duration": 1.0},
        "tools": {"ball": [_ball(RADIUS)]},
    }, source=name)


class RampFamily(Family):
    r"""``"ramp"``: one test puzzle, two training variations (other ledge heights)."""

    name = "ramp"
    description = "Drop a ball to knock another down a ramp"
    max_attempts = 5
    splits = ("test", "train")
    physics = RAMP_PHYSICS
    action_space = DropSpace

    def split_names(self, split: str) -> list[str]:
        return {"test": ["Ramp"], "train": ["Ramp_low", "Ramp_high"]}[split]

    def load_puzzle(self, name: str) -> Puzzle:
        if name not in LEDGES:
            raise UnknownPuzzleError(f"no ramp puzzle named {name!r}; puzzles are {list(LEDGES)}")
        return self.puzzle_from_spec(ramp_spec(name, LEDGES[name]))


FAMILY = RampFamily()
