r"""Action spaces: what an agent may do in a puzzle, as data (numpy, no torch).

An :class:`ActionSpace` is the one place that knows what an action of a puzzle is. It says

* how an action maps to a row of the *unit encoding*: ``d`` columns, the continuous ones
  scaled to ``[0, 1]`` and the categorical ones holding an integer code (:attr:`cat_dims`),
  which is what a GP sees (:meth:`to_unit`, :meth:`from_unit`, :meth:`bounds`);
* how a point of the unit cube becomes an action, so that quasi-random candidates are spread
  over the whole space, categories included (:meth:`from_cube`, :attr:`cube_dim`);
* how an action splits into its category and its continuous values in the world's own units
  (:meth:`split`, :meth:`join`, :attr:`lower`, :attr:`upper`), for policies and perturbations;
* which actions are legal (:meth:`legal_mask`, exact :meth:`is_legal`) and how an illegal one
  may move to a legal one nearby (:meth:`snap`);
* what the world places for an action (:meth:`placement`) and how an action is stored in a
  result record (:meth:`to_record`, :meth:`from_record`);
* which prior samples it (:meth:`default_prior`), and how an action is spelled on a command line
  (:meth:`describe`, :meth:`parse`).

:class:`ToolPlacementSpace` is the space of puzzles whose spec lists tools (the project's
format): an action is an :class:`Action` ``(tool, x, y)``, encoded as
``[x / width, y / height, tool_index]``, an illegal placement may snap vertically onto the
nearest surface (:func:`puzzles.snap.snap_vertical`), and its prior is SSUP's object prior
(:class:`puzzles.priors.ObjectPrior`). A family may subclass it or define a space
of its own (a ball of chosen position and radius).
"""

from __future__ import annotations

import math
import re
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from puzzles.priors import ObjectPrior
from puzzles.snap import snap_vertical

if TYPE_CHECKING:
    from puzzles.puzzle import Puzzle
    from puzzles.spec import PuzzleSpec

__all__ = ["Action", "ActionError", "ActionSpace", "Placement", "ToolPlacementSpace",
           "UniformPrior", "parse_values"]


class ActionError(ValueError):
    """An action that the puzzle's action space does not accept (names what is wrong)."""


class Placement(NamedTuple):
    r"""What the world adds for an action: a rigid body of convex parts at a point, or a disc.

    (A named tuple: legality checks build one per action, by the thousand.)

    Attributes:
        parts: convex polygons, vertices relative to the placement point. For a disc, a
            polygon close to it, for readers that need polygons (the dynamics scene).
        x, y: the placement point (world coordinates).
        radius: ``None`` for a body of ``parts``; else the world places a disc of this radius
            centred on the point (and ignores ``parts``).
    """

    parts: Sequence[Sequence[Sequence[float]]]
    x: float
    y: float
    radius: float | None = None


class ActionSpace(ABC):
    r"""The actions of one puzzle (see the module docstring).

    Attributes:
        puzzle: the puzzle whose actions these are.
        dim: ``d``, the columns of the unit encoding.
        cat_dims: indices of the categorical columns (integer codes ``0 .. k - 1``).
        cube_dim: dimension of the unit cube that :meth:`from_cube` maps to actions.
        categories: the names of the categories (one component when there is no categorical
            column: ``[None]``).
        lower, upper: bounds of the continuous values in the world's units (length
            ``d - len(cat_dims)``).
    """

    dim: int
    cat_dims: list[int]
    cube_dim: int
    categories: list[Any]
    lower: np.ndarray
    upper: np.ndarray

    def __init__(self, puzzle: Puzzle) -> None:
        self.puzzle = puzzle

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.puzzle.name!r})"

    # ---- what an action is ------------------------------------------------------------------
    @abstractmethod
    def check(self, action: Any) -> Any:
        r"""Coerce and validate one action; raises :class:`ActionError` naming the problem."""

    @abstractmethod
    def split(self, action: Any) -> tuple[int, np.ndarray]:
        r"""``(category index, continuous values in world units)`` of an action."""

    @abstractmethod
    def join(self, category: int, values: Sequence[float]) -> Any:
        r"""The action of category index ``category`` with continuous ``values`` (world units)."""

    @abstractmethod
    def placement(self, action: Any, spec: PuzzleSpec | None = None) -> Placement:
        r"""What the world places for a checked action (in ``spec``, a variant of the puzzle's
        own spec such as a noisy one, when given)."""

    # ---- encodings --------------------------------------------------------------------------
    @property
    def cont_dims(self) -> list[int]:
        r"""Indices of the continuous columns of the unit encoding."""
        return [i for i in range(self.dim) if i not in self.cat_dims]

    def bounds(self) -> np.ndarray:
        r"""``2 x d`` bounds of the unit encoding: ``[0, 1]`` for continuous columns and
        ``[0, k - 1]`` for a categorical column with ``k`` categories."""
        b = np.zeros((2, self.dim))
        b[1, self.cont_dims] = 1.0
        b[1, self.cat_dims] = len(self.categories) - 1
        return b

    @abstractmethod
    def to_unit(self, actions: Sequence[Any]) -> np.ndarray:
        r"""``n x d`` unit encoding of ``n`` actions."""

    @abstractmethod
    def from_unit(self, U: np.ndarray) -> list[Any]:
        r"""Actions of ``n x d`` unit-encoded rows (categorical codes rounded and clipped)."""

    @abstractmethod
    def from_cube(self, U: np.ndarray) -> list[Any]:
        r"""Actions of ``n x cube_dim`` points of the unit cube (categories stratified)."""

    def sample(self, n: int, rng: np.random.Generator) -> list[Any]:
        r"""``n`` actions drawn uniformly over the space (legal or not)."""
        return self.from_cube(rng.random((n, self.cube_dim)))

    def sample_legal(self, rng: np.random.Generator, max_tries: int = 10_000) -> Any:
        r"""One uniformly random legal action: a uniform category, then uniform continuous
        values; illegal draws are redrawn (checked in growing batches, the first legal one
        confirmed exactly).

        Raises:
            RuntimeError: no legal action in ``max_tries`` draws.
        """
        k = len(self.categories)
        for n in _batch_sizes(max_tries):
            cats = rng.integers(k, size=n)
            values = rng.uniform(self.lower, self.upper, size=(n, len(self.lower)))
            action = self.first_legal(cats, values)
            if action is not None:
                return action
        raise RuntimeError(f"no legal action found for {self.puzzle.name!r}")

    def first_legal(self, categories: Sequence[int], values: np.ndarray,
                    snap: float = 0.0) -> Any | None:
        r"""The first exactly legal action among ``join(categories[i], values[i])``, or None.

        Rows outside the bounds are skipped; with ``snap > 0`` an illegal row may first move
        to a legal action nearby (:meth:`snap`). The fast mask screens the rows and the
        exact check confirms, so the result is distributed as the first legal row.
        """
        inside = self.inside(values)
        rows = np.flatnonzero(inside)
        kept = self.snap([self.join(int(categories[i]), values[i]) for i in rows], snap) \
            if rows.size else []
        for action in kept:
            if action is not None and self.is_legal(action):
                return action
        return None

    # ---- what agents may assume -------------------------------------------------------------
    def default_prior(self, **settings: Any) -> Any:
        r"""The action prior of this space, the one an agent falls back on when its own cannot
        sample the space (its ``fits`` is False): here :class:`UniformPrior`. A space that
        knows where useful actions lie returns a prior of its own (tool placements:
        :class:`~puzzles.priors.ObjectPrior`; PHYRE's ball:
        :class:`~puzzles.families.phyre.priors.BallObjectPrior`).

        Args:
            settings: fields of the prior's class over its defaults (none for
                :class:`UniformPrior`).

        Raises:
            TypeError: a setting the prior does not have.
        """
        return UniformPrior(**settings)

    def pixel_size(self) -> np.ndarray:
        r"""One pixel of the scene in the units of each continuous value (length ``c``): how
        much a value changes to move the placed body, or to grow it, by one pixel. Agents whose
        spreads are set in pixels (SSUP's policy) convert them with it. The base class's
        values are pixels: ones."""
        return np.ones(len(self.lower))

    # ---- legality ---------------------------------------------------------------------------
    def admits(self, action: Any) -> bool:
        r"""Whether a checked action is valid before the world is consulted (PHYRE: its ball
        lies inside the scene). The world then decides whether it overlaps anything. The base
        class admits every action."""
        return True

    def inside(self, values: np.ndarray) -> np.ndarray:
        r"""Which rows of ``n x c`` continuous values lie strictly inside the bounds."""
        values = np.asarray(values, dtype=float)
        return ((values > self.lower) & (values < self.upper)).all(axis=-1)

    def legal_mask(self, actions: Sequence[Any]) -> np.ndarray:
        r"""Fast legality of many actions (:meth:`Puzzle.legal_mask`)."""
        if len(actions) == 0:
            return np.zeros(0, dtype=bool)
        return self.puzzle.legal_mask(actions)

    def is_legal(self, action: Any) -> bool:
        r"""Exact legality of one action (:meth:`Puzzle.is_legal`)."""
        return self.puzzle.is_legal(action)

    def snap(self, actions: Sequence[Any], max_shift: float) -> list[Any | None]:
        r"""Each action if legal, else a legal one nearby or ``None``.

        The base class has no notion of "nearby" and only drops illegal actions.
        """
        mask = self.legal_mask(actions)
        return [a if ok else None for a, ok in zip(actions, mask, strict=True)]

    # ---- the command line -------------------------------------------------------------------
    def describe(self) -> dict[str, Any]:
        r"""What an action of this space is, as plain data for a command line's help and errors.

        Returns:
            ``form``: one line saying how :meth:`parse` takes an action (with an example);
            ``columns``: the continuous values, each ``{"name", "lower", "upper"}`` in the
            world's units; ``categories``: the category names (``[None]``: none).
        """
        return {"form": f"{self.dim} values separated by commas",
                "columns": self._columns([f"v{i}" for i in range(len(self.lower))]),
                "categories": list(self.categories)}

    def _columns(self, names: Sequence[str]) -> list[dict[str, Any]]:
        """``describe``'s columns: each continuous value's name and bounds."""
        return [{"name": n, "lower": float(lo), "upper": float(hi)}
                for n, lo, hi in zip(names, self.lower, self.upper, strict=True)]

    def parse(self, text: str) -> Any:
        r"""The action typed as ``text``: values separated by commas or spaces (numbers, and
        words such as a tool's name), checked by :meth:`check`.

        Raises:
            ActionError: no values, a non-finite number, or values that are not an action of
                this space (one line naming the value).
        """
        try:
            values = parse_values(text)
        except ValueError as err:
            raise ActionError(str(err)) from None
        return self.check(values)

    # ---- records ----------------------------------------------------------------------------
    def to_record(self, action: Any) -> dict:
        r"""The action as plain JSON data (a dataclass action: its fields)."""
        return asdict(action)

    def from_record(self, record: dict) -> Any:
        r"""The action stored by :meth:`to_record`."""
        return self.check(record)


def parse_values(text: str) -> tuple:
    r"""``"0.5, 0.8 0.3"`` as ``(0.5, 0.8, 0.3)``: values separated by commas or spaces, numbers
    as floats and the rest as words.

    Raises:
        ValueError: no values, or a number that is not finite (named).
    """
    values: list[float | str] = []
    for item in (t for t in re.split(r"[,\s]+", text.strip()) if t):
        try:
            number = float(item)
        except ValueError:
            values.append(item)
            continue
        if not math.isfinite(number):
            raise ValueError(f"{item!r} is not a finite number")
        values.append(number)
    if not values:
        raise ValueError("no values")
    return tuple(values)


def _batch_sizes(total: int, first: int = 4, largest: int = 64):
    """Batch sizes doubling from ``first`` up to ``largest``, adding up to ``total``."""
    drawn, batch = 0, first
    while drawn < total:
        n = min(batch, total - drawn)
        batch = min(2 * batch, largest)
        drawn += n
        yield n


@dataclass(frozen=True)
class Action:
    """Place ``tool`` with its placement point at ``(x, y)`` (pixels, y up)."""

    tool: str
    x: float
    y: float

    @classmethod
    def coerce(cls, action: Any) -> Action:
        """Accept an :class:`Action`, ``(tool, x, y)``, ``(tool, (x, y))`` or a dict
        (``{"tool", "x", "y"}`` or ``{"tool", "position"}``)."""
        if isinstance(action, Action):
            return action
        if isinstance(action, dict):
            x, y = action["position"] if "position" in action else (action["x"], action["y"])
            return cls(str(action["tool"]), float(x), float(y))
        if len(action) == 2:
            tool, (x, y) = action
        else:
            tool, x, y = action
        return cls(str(tool), float(x), float(y))


class ToolPlacementSpace(ActionSpace):
    r"""Place one of the spec's tools at a point: rows ``[x / width, y / height, tool_index]``.

    Column 2 is categorical: the tool's index in ``puzzle.tool_names``. :meth:`from_cube` reads
    the first two coordinates as the position and cuts the third into ``len(tool_names)`` equal
    intervals for the tool, so tools are stratified like positions.

    Args:
        puzzle: a puzzle whose spec has tools.
    """

    dim = 3
    cat_dims = [2]
    cube_dim = 3

    def __init__(self, puzzle: Puzzle) -> None:
        super().__init__(puzzle)
        if not puzzle.spec.tools:
            raise ActionError(f"puzzle {puzzle.name!r} has no tools to place; its family's "
                              "action space must place bodies of its own")
        self._tools = puzzle.spec.tools
        self.categories = list(puzzle.tool_names)
        self.width = float(puzzle.width)
        self.height = float(puzzle.height)
        self.lower = np.zeros(2)
        self.upper = np.array([self.width, self.height])

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.puzzle.name!r}, tools={self.categories})"

    @property
    def tools(self) -> list[str]:
        return self.categories

    def check(self, action: Any) -> Action:
        try:
            a = Action.coerce(action)
        except (TypeError, ValueError, KeyError) as err:
            raise ActionError(f"not an action: {action!r} ({err})") from None
        if a.tool not in self._tools:
            raise ActionError(f"puzzle {self.puzzle.name!r} has no tool {a.tool!r}; "
                              f"tools are {self.categories}")
        return a

    def split(self, action: Action) -> tuple[int, np.ndarray]:
        return self.categories.index(action.tool), np.array([action.x, action.y])

    def join(self, category: int, values: Sequence[float]) -> Action:
        return Action(self.categories[category], float(values[0]), float(values[1]))

    def placement(self, action: Action, spec: PuzzleSpec | None = None) -> Placement:
        tools = self._tools if spec is None else spec.tools
        return Placement(tools[action.tool], action.x, action.y)

    def snap(self, actions: Sequence[Any], max_shift: float) -> list[Action | None]:
        r"""Illegal placements move up to ``max_shift`` px up or down onto the nearest surface
        (:func:`puzzles.snap.snap_vertical`; 0 drops them)."""
        return snap_vertical(self.puzzle, actions, max_shift=max_shift)

    def describe(self) -> dict[str, Any]:
        r"""As :meth:`ActionSpace.describe`: ``TOOL,X,Y``, a tool and a point in pixels."""
        return {"form": f"TOOL,X,Y: a tool of {', '.join(self.categories)} and a point in "
                        "pixels, y up, e.g. obj1,90,400",
                "columns": self._columns(["x", "y"]), "categories": list(self.categories)}

    def default_prior(self, **settings: Any) -> ObjectPrior:
        r"""SSUP's object prior over tool placements (:class:`~puzzles.priors.ObjectPrior`),
        with ``settings`` (its fields: ``sigma``, ``mode``, ``snap``, ...) over its defaults."""
        return ObjectPrior(**settings)

    def to_unit(self, actions: Sequence[Any]) -> np.ndarray:
        rows = []
        for action in actions:
            a = Action.coerce(action)
            if a.tool not in self.categories:
                raise ActionError(f"unknown tool {a.tool!r}; tools are {self.categories}")
            rows.append((a.x / self.width, a.y / self.height, float(self.categories.index(a.tool))))
        return np.array(rows, dtype=float).reshape(len(rows), self.dim)

    def from_unit(self, U: np.ndarray) -> list[Action]:
        out = []
        k_max = len(self.categories) - 1
        for x, y, k in np.asarray(U, dtype=float).reshape(-1, self.dim):
            tool = self.categories[int(np.clip(round(float(k)), 0, k_max))]
            out.append(Action(tool, float(x) * self.width, float(y) * self.height))
        return out

    def from_cube(self, U: np.ndarray) -> list[Action]:
        U = np.asarray(U, dtype=float)
        n = len(self.categories)
        k = np.minimum((U[:, 2] * n).astype(int), n - 1)
        return [Action(self.categories[t], float(u[0]) * self.width, float(u[1]) * self.height)
                for u, t in zip(U, k, strict=True)]


@dataclass(frozen=True)
class UniformPrior:
    r"""The prior of a space one knows nothing about: uniform legal actions.

    It has the interface of :class:`~puzzles.priors.ObjectPrior` (``sample``,
    ``sample_many``, ``sample_batch``, ``centres``), so agents can use either.
    """

    def fits(self, space: ActionSpace) -> bool:
        r"""Every space (this prior needs nothing but bounds and legality)."""
        return True

    def sample(self, puzzle: Puzzle, rng: np.random.Generator, legal_only: bool = True,
               category: Any = None) -> Any:
        r"""One uniform action (legal unless ``legal_only`` is False), of ``category`` (a
        category name) if given."""
        space = puzzle.action_space
        if category is None:
            return space.sample_legal(rng) if legal_only else space.sample(1, rng)[0]
        k = space.categories.index(category)
        for n in _batch_sizes(10_000):
            values = rng.uniform(space.lower, space.upper, size=(n, len(space.lower)))
            if not legal_only:
                return space.join(k, values[0])
            action = space.first_legal([k] * n, values)
            if action is not None:
                return action
        raise RuntimeError(f"no legal action of {category!r} found for {puzzle.name!r}")

    def sample_many(self, puzzle: Puzzle, n: int, rng: np.random.Generator,
                    legal_only: bool = True) -> list[Any]:
        r"""``n`` independent samples of :meth:`sample`."""
        return [self.sample(puzzle, rng, legal_only) for _ in range(n)]

    def sample_batch(self, puzzle: Puzzle, n: int, rng: np.random.Generator) -> list[Any]:
        r"""Up to ``n`` actions passing the fast legality check, from at most 20 rounds of
        ``2 (n - found) + 16`` draws."""
        space = puzzle.action_space
        out: list[Any] = []
        for _ in range(20):
            drawn = space.sample(2 * (n - len(out)) + 16, rng)
            out += [a for a, ok in zip(drawn, space.legal_mask(drawn), strict=True) if ok]
            if len(out) >= n:
                break
        return out[:n]

    def centres(self, puzzle: Puzzle) -> np.ndarray:
        r"""``1 x c``: the middle of the continuous bounds."""
        space = puzzle.action_space
        return ((space.lower + space.upper) / 2)[None]
