"""The project's own puzzle format: validated, JSON-serialisable puzzle specifications.

A puzzle is a world (size, gravity, physics step, material defaults), optionally the physics it
runs under (:class:`~puzzles.physics.Physics`), an ordered list of objects, no-placement zones, a
goal condition and its tools. Loading validates every field; errors name the file and the field
(see :func:`parse_spec`; files: :func:`puzzles.levels.load_spec`). The format is documented in
``docs/format.md``.

Every number that reaches the physics engine is finite and within the bounds below
(``docs/format.md``, "Bounds"): Chipmunk aborts the interpreter on a mass or moment that is not
positive and finite, and numbers this large never make sense in a pixel world of this kind.

The scene objects know their own geometry: :meth:`~_Shape.control_points`,
:meth:`~_Shape.centroid` (the engine's body position), :meth:`~_Shape.bounds` and
:meth:`~_Shape.mapped` / :meth:`~_Shape.translated`; the world knows its inside
(:meth:`World.contains`).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, Literal, Union

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from puzzles import geometry
from puzzles.colors import check_color
from puzzles.physics import Physics

MAX_COORDINATE = 1e6
"""Largest magnitude of a coordinate (px); also the largest world size and object size."""
MAX_DENSITY = 1e6
"""Largest density."""
MAX_FRICTION = 100.0
"""Largest friction coefficient."""
MAX_ELASTICITY = 100.0
"""Largest elasticity."""
MAX_GRAVITY = 1e6
"""Largest gravity (px/s^2)."""
SUBSTEP_RANGE = (1e-6, 1.0)
"""Smallest and largest physics substep (s)."""

Coordinate = Annotated[float, Field(ge=-MAX_COORDINATE, le=MAX_COORDINATE, allow_inf_nan=False)]
Vec2 = tuple[Coordinate, Coordinate]
Length = Annotated[float, Field(gt=0, le=MAX_COORDINATE, allow_inf_nan=False)]
Density = Annotated[float, Field(ge=0, le=MAX_DENSITY, allow_inf_nan=False)]
Friction = Annotated[float, Field(ge=0, le=MAX_FRICTION, allow_inf_nan=False)]
Elasticity = Annotated[float, Field(ge=0, le=MAX_ELASTICITY, allow_inf_nan=False)]
Channel = Annotated[int, Field(ge=0, le=255)]


# the check drawing applies (puzzles.colors), so that a colour that loads is a colour that draws
Color = Annotated[
    Union[str, tuple[Channel, Channel, Channel], tuple[Channel, Channel, Channel, Channel]],  # noqa: UP007 (pydantic)
    AfterValidator(check_color),
]


class PuzzleFormatError(ValueError):
    """A puzzle file or dictionary that does not describe a valid puzzle."""


def within_bounds(x: float, y: float) -> bool:
    r"""Whether ``(x, y)`` lies strictly within ``MAX_COORDINATE`` of the origin on both axes
    (``False`` for NaN): where a body may be placed."""
    return -MAX_COORDINATE < x < MAX_COORDINATE and -MAX_COORDINATE < y < MAX_COORDINATE


def _convex_polygon(vertices: list[Vec2]) -> list[Vec2]:
    if len(vertices) < 3:
        raise ValueError(f"a polygon needs at least 3 vertices, got {len(vertices)}")
    if not geometry.is_convex(vertices):
        raise ValueError("polygon is not convex (or has zero area)")
    geometry.centroid(vertices)  # raises on an area too small for the centroid to exist
    return vertices


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Defaults(_Strict):
    """Material defaults for objects that do not set their own."""

    density: Density = 1.0
    friction: Friction = 0.5
    elasticity: Elasticity = 0.5


class World(_Strict):
    r"""Size (px), gravity (px/s^2, pointing down) and physics substep (s) of the world.

    Size, gravity and substep have no default: a puzzle states them (the Virtual Tools loaders
    fill in the game's values).
    """

    width: Length
    height: Length
    gravity: float = Field(ge=0, le=MAX_GRAVITY, allow_inf_nan=False)
    substep: float = Field(ge=SUBSTEP_RANGE[0], le=SUBSTEP_RANGE[1], allow_inf_nan=False)
    defaults: Defaults = Defaults()

    def contains(self, x: Any, y: Any) -> Any:
        r"""Whether ``(x, y)`` lies strictly inside the world (``False`` for NaN).

        Args:
            x, y: coordinates, numbers or numpy arrays of one shape.

        Returns:
            A bool for numbers, a boolean array for arrays.
        """
        return (x > 0) & (x < self.width) & (y > 0) & (y < self.height)


PointMap = Callable[[float, float], Vec2]


class _Shape(_Strict):
    r"""Geometry shared by scene objects: body position, box and point maps."""

    def control_points(self) -> list[Vec2]:
        r"""The points that define the shape (vertices, centre, end points), in file order."""
        raise NotImplementedError

    def centroid(self) -> Vec2:
        r"""The engine's body position for the object: the area centroid of a polygon (the
        area-weighted one of a compound's parts), a ball's centre, a segment's midpoint, the
        centroid of the polygon a container's points close."""
        return geometry.centroid(self.control_points())

    def bounds(self) -> tuple[float, float, float, float]:
        r"""``(xmin, xmax, ymin, ymax)`` of the defining points (a ball: its disc; the
        thickness of segments and container walls is not included)."""
        return geometry.bounds(self.control_points())

    def mapped(self, f: PointMap) -> _Shape:
        r"""A copy with every defining point ``p`` replaced by ``f(*p)`` (sizes kept)."""
        raise NotImplementedError

    def translated(self, dx: float, dy: float) -> _Shape:
        r"""A copy moved by ``(dx, dy)``."""
        return self.mapped(lambda x, y: (x + dx, y + dy))


class _Body(_Shape):
    name: str = Field(min_length=1)
    dynamic: bool = False
    density: Density | None = None
    friction: Friction | None = None
    elasticity: Elasticity | None = None
    color: Color = "black"


class Ball(_Body):
    """A disc."""

    kind: Literal["ball"] = "ball"
    center: Vec2
    radius: Length

    def control_points(self) -> list[Vec2]:
        return [self.center]

    def centroid(self) -> Vec2:
        return tuple(self.center)

    def bounds(self) -> tuple[float, float, float, float]:
        (x, y), r = self.center, self.radius
        return (x - r, x + r, y - r, y + r)

    def mapped(self, f: PointMap) -> Ball:
        return self.model_copy(update={"center": f(*self.center)})


class Poly(_Body):
    """A convex polygon."""

    kind: Literal["poly"] = "poly"
    vertices: list[Vec2]

    _check_vertices = field_validator("vertices")(_convex_polygon)

    def control_points(self) -> list[Vec2]:
        return list(self.vertices)

    def mapped(self, f: PointMap) -> Poly:
        return self.model_copy(update={"vertices": [f(*v) for v in self.vertices]})


class Compound(_Body):
    """Several convex polygons moving as one rigid body."""

    kind: Literal["compound"] = "compound"
    polygons: list[list[Vec2]] = Field(min_length=1)

    @field_validator("polygons")
    @classmethod
    def _check_polygons(cls, polygons: list[list[Vec2]]) -> list[list[Vec2]]:
        for i, poly in enumerate(polygons):
            try:
                _convex_polygon(poly)
            except ValueError as err:
                raise ValueError(f"polygon {i}: {err}") from None
        return polygons

    def control_points(self) -> list[Vec2]:
        return [v for p in self.polygons for v in p]

    def centroid(self) -> Vec2:
        return geometry.rigid_parts(self.polygons).centre

    def world_parts(self) -> list[list[Vec2]]:
        r"""The parts in world coordinates as the engine builds them (body frame plus body
        position, so the floats may differ from the file's in the last bit)."""
        return geometry.rigid_parts(self.polygons).world_parts()

    def mapped(self, f: PointMap) -> Compound:
        return self.model_copy(update={"polygons": [[f(*v) for v in p] for p in self.polygons]})


class Segment(_Body):
    """A thick line segment with round ends."""

    kind: Literal["segment"] = "segment"
    a: Vec2
    b: Vec2
    width: Length

    def control_points(self) -> list[Vec2]:
        return [self.a, self.b]

    def centroid(self) -> Vec2:
        return ((self.a[0] + self.b[0]) / 2.0, (self.a[1] + self.b[1]) / 2.0)

    def mapped(self, f: PointMap) -> Segment:
        return self.model_copy(update={"a": f(*self.a), "b": f(*self.b)})


class Container(_Body):
    """An open cup: a polyline drawn with thick walls; the polygon it encloses is a goal region."""

    kind: Literal["container"] = "container"
    points: list[Vec2] = Field(min_length=2)
    wall_width: Length
    inner_color: Color | None = None

    @field_validator("points")
    @classmethod
    def _check_points(cls, points: list[Vec2]) -> list[Vec2]:
        geometry.centroid(points)  # the inside is a goal region: the points must enclose an area
        return points

    def control_points(self) -> list[Vec2]:
        return list(self.points)

    def mapped(self, f: PointMap) -> Container:
        return self.model_copy(update={"points": [f(*v) for v in self.points]})


class Goal(_Shape):
    """A goal region: a convex polygon that detects objects but does not collide."""

    kind: Literal["goal"] = "goal"
    name: str = Field(min_length=1)
    vertices: list[Vec2]
    color: Color = "green"

    _check_vertices = field_validator("vertices")(_convex_polygon)

    def control_points(self) -> list[Vec2]:
        return list(self.vertices)

    def mapped(self, f: PointMap) -> Goal:
        return self.model_copy(update={"vertices": [f(*v) for v in self.vertices]})


SceneObject = Annotated[
    Ball | Poly | Compound | Segment | Container | Goal, Field(discriminator="kind")
]


class Zone(_Strict):
    """A convex no-placement zone: a tool may not overlap it."""

    name: str = Field(min_length=1)
    vertices: list[Vec2]
    color: Color = "grey"

    _check_vertices = field_validator("vertices")(_convex_polygon)


class InGoal(_Strict):
    """Win when a target has stayed in ``goal`` for ``duration`` clock seconds.

    Targets are ``objects`` or, with ``any_object``, any object not in ``exclude``. The timer
    follows the reference engine: with one target it restarts at each entry and stops only once
    the target's centre has left the region; with several it starts when the first target enters
    and stops when the last one inside leaves.
    """

    kind: Literal["in_goal"] = "in_goal"
    goal: str
    objects: list[str] = []
    any_object: bool = False
    exclude: list[str] = []
    duration: float = Field(ge=0)

    @model_validator(mode="after")
    def _check_targets(self) -> InGoal:
        if not self.any_object and not self.objects:
            raise ValueError("name the target 'objects' or set 'any_object'")
        return self


ANY = "*"


class Touch(_Strict):
    """Win when two objects have touched for ``duration`` clock seconds.

    The second name may be ``"*"``: any object touching the first one.

    Without ``tolerance`` the timer follows contact events, as the Virtual Tools engine's does.
    With it (PHYRE's rule), touching is polled after every clock step: the objects touch when
    any of their shapes are in contact or, when both are single balls, when the gap between
    them is below ``tolerance`` px; the puzzle is won once they have touched at
    ``duration / clock_step`` consecutive steps (rounded to the nearest whole step)."""

    kind: Literal["touch"] = "touch"
    objects: tuple[str, str]
    duration: float = Field(ge=0)
    tolerance: float | None = Field(default=None, ge=0, le=1e6, allow_inf_nan=False)


GoalCondition = Annotated[InGoal | Touch, Field(discriminator="kind")]


class PuzzleSpec(_Strict):
    r"""A whole puzzle.

    ``tools`` maps each tool name to its convex parts, vertices relative to the placement point;
    it may be empty when the family's action space places bodies of its own (PHYRE's ball).
    ``placement_hints`` are optional rectangles where tools may sensibly go (the level files'
    ``white`` areas); they do not restrict legality. ``physics`` is the puzzle's own run rules;
    without it, whoever builds a :class:`~puzzles.puzzle.Puzzle` supplies them (its family).
    """

    name: str = Field(min_length=1)
    description: str = ""
    world: World
    physics: Physics | None = None
    objects: list[SceneObject] = Field(min_length=1)
    zones: list[Zone] = []
    goal: GoalCondition
    tools: dict[str, list[list[Vec2]]] = {}
    placement_hints: list[list[Vec2]] = []

    @field_validator("tools")
    @classmethod
    def _check_tools(cls, tools: dict[str, list[list[Vec2]]]) -> dict[str, list[list[Vec2]]]:
        for name, parts in tools.items():
            if not parts:
                raise ValueError(f"tool {name!r} has no parts")
            for i, poly in enumerate(parts):
                try:
                    _convex_polygon(poly)
                except ValueError as err:
                    raise ValueError(f"tool {name!r} part {i}: {err}") from None
        return tools

    @model_validator(mode="after")
    def _check_names(self) -> PuzzleSpec:
        names = [o.name for o in self.objects]
        dupes = {n for n in names if names.count(n) > 1}
        if dupes:
            raise ValueError(f"object names must be unique, repeated: {sorted(dupes)}")
        regions = {o.name for o in self.objects if o.kind in ("goal", "container")}
        bodies = {o.name for o in self.objects if o.kind != "goal"}
        g = self.goal
        if isinstance(g, InGoal):
            if g.goal not in regions:
                raise ValueError(f"goal.goal {g.goal!r} is not a goal or container object")
            unknown = [n for n in [*g.objects, *g.exclude] if n not in bodies]
        else:
            unknown = [n for n in g.objects if n not in bodies and n != ANY]
        if unknown:
            raise ValueError(f"goal names unknown objects: {unknown}")
        return self

    @property
    def tool_names(self) -> list[str]:
        return list(self.tools)

    def object(self, name: str) -> SceneObject:
        """The object called ``name``."""
        for o in self.objects:
            if o.name == name:
                return o
        raise KeyError(f"puzzle {self.name!r} has no object {name!r}")

    def to_json(self) -> str:
        """Readable JSON: short lists and objects on one line."""
        return _compact_json(self.model_dump(mode="json", exclude_none=True))


def _compact_json(value, indent: int = 0, width: int = 100) -> str:
    flat = json.dumps(value)
    if len(flat) + indent <= width or not isinstance(value, (list, dict)) or not value:
        return flat
    pad = " " * (indent + 1)
    if isinstance(value, list):
        items = [pad + _compact_json(v, indent + 1, width) for v in value]
        return "[\n" + ",\n".join(items) + "\n" + " " * indent + "]"
    items = [
        f"{pad}{json.dumps(k)}: {_compact_json(v, indent + 1, width)}" for k, v in value.items()
    ]
    return "{\n" + ",\n".join(items) + "\n" + " " * indent + "}"


_REMEDY = {
    "world": "the format has no default world: state width, height, gravity and substep "
             "(a Virtual Tools level file loads with load_vt_level, which fills in the game's)",
    "physics": "state clock_step, max_time, substep_rule, sleep_threshold and placement, or "
               "drop the section and let the puzzle's family supply its physics",
}


def _shown_input(error: dict) -> str:
    """`` (got ...)`` for a short scalar input, so that the message names the value too."""
    value = error.get("input")
    if error["type"] == "missing" or not isinstance(value, (int, float, str)):
        return ""
    shown = repr(value)
    return f" (got {shown})" if len(shown) <= 40 and shown not in error["msg"] else ""


def _format_error(error: dict) -> str:
    loc = ".".join(str(p) for p in error["loc"])
    msg = error["msg"]
    if error["type"] == "missing" and error["loc"] and error["loc"][0] in _REMEDY:
        msg += f" ({_REMEDY[error['loc'][0]]})"
    line = f"{loc}: {msg}" if loc else msg  # a model's own check has no field
    return f"{line}{_shown_input(error)}".replace("\n", " ")


def format_errors(err: ValidationError) -> str:
    r"""A pydantic error on one line: ``field: message (got value)`` per error, ``; ``-separated."""
    return "; ".join(_format_error(e) for e in err.errors())


def parse_spec(data: dict, source: str = "<dict>") -> PuzzleSpec:
    """Validate a dictionary as a :class:`PuzzleSpec`; errors name ``source`` and the field."""
    try:
        return PuzzleSpec.model_validate(data)
    except ValidationError as err:
        raise PuzzleFormatError(f"{source}: invalid puzzle: {format_errors(err)}") from None


def read_json(path: str | Path) -> dict:
    """Read a JSON file, raising :class:`PuzzleFormatError` that names the file."""
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise PuzzleFormatError(f"{path}: no such file") from None
    except json.JSONDecodeError as err:
        raise PuzzleFormatError(f"{path}: not valid JSON ({err})") from None


def save_spec(spec: PuzzleSpec, path: str | Path) -> None:
    """Write a puzzle in the project's format."""
    Path(path).write_text(spec.to_json() + "\n")
