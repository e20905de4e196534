r"""The object-based prior over tool placements of SSUP (Allen et al., 2020), shared by SSUP and
Causal-PIK: the prior :meth:`ToolPlacementSpace.default_prior
<puzzles.actions.ToolPlacementSpace.default_prior>` returns.

SSUP's prior encodes that useful placements are near the objects that can move: a sample picks
a tool uniformly, picks one of the puzzle's dynamic objects uniformly, and draws the placement
point around that object's initial centre, in one of these shapes (``mode``):

* ``"gaussian"`` (the default): an isotropic Gaussian (sd ``sigma``) around the centre;
* ``"band"``: a vertical band over and under the object: ``x`` from a Gaussian (sd ``sigma``)
  around the centre's ``x`` and ``y`` uniform over the world's height.
* ``"above-below"``: the main text's description (Allen et al. 2020, "Sample: object-based
  prior": an ``x`` "in an area that extends slightly beyond the width of the object" and a
  ``y`` "either above or below that object"): ``x`` as for ``"extent"``, and ``y`` uniform
  under the object (from the floor to its bottom) or over it (from its top to the ceiling),
  each half the time. Unlike the band, half the mass lies under the object.
* ``"extent"``: the same band, as wide as the object: ``x`` uniform over the object's initial
  horizontal extent widened by half the tool's width on each side (every ``x`` where the tool
  would overlap the object's span), plus Gaussian jitter (sd ``sigma``), and ``y`` uniform over
  the world's height. A long object (a bridge span, a see-saw, a table top) is then covered
  along its whole length, not only near its centre, where a Gaussian around the centre rarely
  reaches. ``docs/engine.md`` ("The object prior's shapes") has what the reference SSUP runs
  show of these shapes.

The object is picked uniformly (``weights="uniform"``, the default) or in proportion to its
area (``weights="area"``): a point drawn uniformly over the dynamic objects' surface names its
object. Area weighting sends more samples to the long or large objects, a bridge's spans or
Prevention's blocker, and fewer to the small blocks of a stack.

A draw outside the world or whose placement is illegal is redrawn (rejection sampling), up to
``max_tries`` draws; after that the point is drawn uniformly over the world until a legal one
is found (some levels, e.g. Shafts, keep their dynamic objects where no tool fits).

Draws are checked in batches with the fast :meth:`~puzzles.puzzle.Puzzle.legal_mask` and the
first legal draw is confirmed with the exact :meth:`~puzzles.puzzle.Puzzle.is_legal`, so the
returned action is exactly legal and is distributed as the first legal draw of the sequential
procedure.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the action spaces import this module, for their default priors
    from puzzles.actions import Action, ActionSpace
    from puzzles.puzzle import Puzzle
    from puzzles.spec import PuzzleSpec

__all__ = ["MODES", "WEIGHTS", "ObjectPrior", "object_areas", "screened_batch", "uniform_legal"]

MODES = ("gaussian", "band", "extent", "above-below")
"""The shapes of :class:`ObjectPrior` around an object."""

WEIGHTS = ("uniform", "area")
"""How :class:`ObjectPrior` picks the object a draw is around."""

_AREAS: weakref.WeakKeyDictionary[Puzzle, tuple[PuzzleSpec, np.ndarray]] = (
    weakref.WeakKeyDictionary())

_FIRST_BATCH, _MAX_BATCH = 4, 64  # draws checked at once: doubling from 4 up to 64


def object_areas(puzzle: Puzzle) -> np.ndarray:
    r"""``D`` areas (px²) of the dynamic objects' shapes, in the order of
    :meth:`ObjectPrior.boxes` (computed once per puzzle and spec)."""
    cached = _AREAS.get(puzzle)
    if cached is not None and cached[0] is puzzle.spec:
        return cached[1]
    entities = puzzle.new_simulation().dynamic_entities()
    areas = np.array([sum(s.area for s in e.shapes) for e in entities], dtype=float)
    _AREAS[puzzle] = (puzzle.spec, areas)
    return areas


def _half_width(puzzle: Puzzle, tool: str) -> float:
    """Half the horizontal size of a tool (px, from its polygons' vertices)."""
    xs = [x for part in puzzle.spec.tools[tool] for x, _ in part]
    return (max(xs) - min(xs)) / 2


@dataclass(frozen=True)
class ObjectPrior:
    r"""Object-based prior over Virtual Tools actions (SSUP's "Sample" step).

    Args:
        sigma: standard deviation (px) of the Gaussian around the chosen object's centre (in
            ``x`` only for ``mode="band"``). 50 px is about the size of a Virtual Tools object
            or tool (the world is 600 px wide), so most ``"gaussian"`` samples land on, beside,
            above or below the chosen object.
        max_tries: object-based draws before falling back to uniform positions.
        mode: ``"gaussian"`` (isotropic around the centre), ``"above-below"`` (over the
            object's width, under or over it), ``"band"`` (Gaussian in ``x``,
            uniform in ``y``) or ``"extent"`` (uniform in ``x`` over the object's span, jittered
            by ``sigma``, uniform in ``y``); see the module docstring.
        snap: An illegal draw is moved vertically onto the nearest surface within this many
            px (:func:`~puzzles.snap.snap_vertical`) instead of being
            redrawn; 0 redraws.
        weights: ``"uniform"`` (every dynamic object alike) or ``"area"`` (in proportion to
            the area of its shapes: :func:`object_areas`).
        keep_choice: In :meth:`sample`, an illegal draw redraws only its position: the tool,
            the object and (``"above-below"``) the side stay, for up to 64 draws, before a
            new choice. The choice is then distributed as drawn, not in proportion to how
            often its region is legal: the narrow free space under a span is reached as
            often as the open air over it.

    Raises:
        ValueError: an unknown ``mode`` or ``weights``, a non-positive ``sigma`` or a negative
            ``max_tries``.
    """

    sigma: float = 50.0
    max_tries: int = 200
    mode: str = "gaussian"
    snap: float = 0.0
    weights: str = "uniform"
    keep_choice: bool = False

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"ObjectPrior.mode must be one of {MODES}, got {self.mode!r}")
        if self.weights not in WEIGHTS:
            raise ValueError(
                f"ObjectPrior.weights must be one of {WEIGHTS}, got {self.weights!r}")
        if not (isinstance(self.sigma, (int, float)) and math.isfinite(self.sigma)
                and self.sigma > 0):
            raise ValueError(f"ObjectPrior.sigma must be a positive number, got {self.sigma!r}")
        if not (isinstance(self.snap, (int, float)) and math.isfinite(self.snap)
                and self.snap >= 0):
            raise ValueError(f"ObjectPrior.snap must be a non-negative number, got {self.snap!r}")
        if not isinstance(self.max_tries, int) or self.max_tries < 0:
            raise ValueError(
                f"ObjectPrior.max_tries must be a non-negative integer, got {self.max_tries!r}")

    def fits(self, space: ActionSpace) -> bool:
        r"""Whether this prior can sample ``space``: a space whose own default prior is an
        object prior (tool placements, :class:`~puzzles.actions.ToolPlacementSpace`)."""
        return isinstance(space.default_prior(), ObjectPrior)

    def boxes(self, puzzle: Puzzle) -> np.ndarray:
        """``D x 4`` initial boxes ``(xmin, ymin, xmax, ymax)`` of the dynamic objects (the
        whole world if there are none)."""
        base = puzzle.baseline
        if not base.boxes.size:
            return np.array([[0.0, 0.0, puzzle.width, puzzle.height]])
        return base.boxes[0]

    def spans(self, puzzle: Puzzle) -> np.ndarray:
        """``D x 2`` initial horizontal extents ``(xmin, xmax)`` of the dynamic objects."""
        return self.boxes(puzzle)[:, [0, 2]]

    def _widened_spans(self, puzzle: Puzzle, tools: list[str],
                       pick: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The picked objects' extents widened by half of each tool's width on each side."""
        spans = self.spans(puzzle)[pick]
        pad = np.array([_half_width(puzzle, t) for t in tools])
        return spans[:, 0] - pad, spans[:, 1] + pad

    def centres(self, puzzle: Puzzle) -> np.ndarray:
        """``D x 2`` initial centres of the dynamic objects."""
        base = puzzle.baseline
        return base.positions[0] if base.positions.size else np.full((1, 2), puzzle.width / 2)

    def _points(self, puzzle: Puzzle, tools: list[str], rng: np.random.Generator,
                pick: np.ndarray | None = None, below: np.ndarray | None = None) -> np.ndarray:
        """``n x 2`` object-based placement points for ``n`` tools (before legality), around
        the objects ``pick`` (default: drawn) and, for ``"above-below"``, on the sides
        ``below`` (default: drawn)."""
        centres = self.centres(puzzle)
        n = len(tools)
        if pick is None:
            pick = self._pick(puzzle, len(centres), n, rng)
        if self.mode == "above-below":
            return self._above_below(puzzle, tools, pick, rng, below)
        xy = centres[pick] + rng.normal(0, self.sigma, (n, 2))
        if self.mode == "extent":
            xy[:, 0] += rng.uniform(*self._widened_spans(puzzle, tools, pick)) - centres[pick, 0]
        if self.mode in ("band", "extent"):
            xy[:, 1] = rng.uniform(0, puzzle.height, size=n)
        return xy

    def _pick(self, puzzle: Puzzle, d: int, n: int, rng: np.random.Generator) -> np.ndarray:
        """Indices of the objects ``n`` draws are around, among ``d``."""
        areas = object_areas(puzzle) if self.weights == "area" else None
        if areas is None or len(areas) != d or not areas.sum() > 0:
            return rng.integers(d, size=n)
        return rng.choice(d, size=n, p=areas / areas.sum())

    def _above_below(self, puzzle: Puzzle, tools: list[str], pick: np.ndarray,
                     rng: np.random.Generator, below: np.ndarray | None = None) -> np.ndarray:
        """``x`` over the picked object's widened extent (jittered by ``sigma``), ``y``
        uniform under it (floor to bottom) or over it (top to ceiling), evenly."""
        box = self.boxes(puzzle)[pick]
        n = len(tools)
        x = rng.uniform(*self._widened_spans(puzzle, tools, pick)) + rng.normal(0, self.sigma, n)
        if below is None:
            below = rng.random(n) < 0.5
        y = np.where(below, rng.uniform(0, 1, n) * box[:, 1],
                     box[:, 3] + rng.uniform(0, 1, n) * (puzzle.height - box[:, 3]))
        return np.stack([x, y], axis=1)

    def sample_batch(self, puzzle: Puzzle, n: int, rng: np.random.Generator,
                     max_draws: int | None = None) -> list[Action]:
        r"""Up to ``n`` legal actions from the prior, drawn and checked in bulk.

        Unlike :meth:`sample_many` there is no per-sample fallback to uniform positions and
        legality is the fast :meth:`~puzzles.puzzle.Puzzle.legal_mask` only: this is for
        candidate sets (whose members are checked again when executed).

        Args:
            puzzle: the puzzle.
            n: the number of actions wanted.
            rng: the random generator.
            max_draws: at most this many draws (default ``20 n``); fewer than ``n`` actions
                are returned when the prior rarely lands on a legal placement.
        """
        names = puzzle.tool_names
        space = puzzle.action_space

        def draw(m: int) -> list[Action]:
            picks = rng.integers(len(names), size=m)
            xy = self._points(puzzle, [names[i] for i in picks], rng)
            inside = space.inside(xy)
            acts = [space.join(int(k), row) for k, row, ok in zip(picks, xy, inside, strict=True)
                    if ok]
            return [a for a in space.snap(acts, self.snap) if a]

        return screened_batch(draw, n, max_draws)

    def sample(
        self,
        puzzle: Puzzle,
        rng: np.random.Generator,
        legal_only: bool = True,
        tool: str | None = None,
    ) -> Action:
        """One action from the prior (legal unless ``legal_only`` is False).

        Args:
            puzzle: the puzzle.
            rng: the random generator.
            legal_only: redraw illegal placements (otherwise only points outside the world are
                redrawn).
            tool: sample positions for this tool only (default: a uniformly random tool).

        Raises:
            RuntimeError: no legal placement was found.
        """
        names = puzzle.tool_names
        w, h = puzzle.width, puzzle.height
        drawn, batch = 0, _FIRST_BATCH
        while drawn < self.max_tries + 1000:
            n = min(batch, self.max_tries + 1000 - drawn)
            batch = min(2 * batch, _MAX_BATCH)
            tools = [tool] * n if tool else [names[i] for i in rng.integers(len(names), size=n)]
            if drawn < self.max_tries and self.keep_choice and legal_only:
                n = min(_MAX_BATCH, self.max_tries - drawn)
                tools, xy = self._one_choice(puzzle, tools[0], n, rng)
            elif drawn < self.max_tries:
                n = min(n, self.max_tries - drawn)
                tools = tools[:n]
                xy = self._points(puzzle, tools, rng)
            else:
                xy = rng.uniform(0, [w, h], size=(n, 2))
            drawn += n
            if legal_only:
                a = puzzle.action_space.first_legal([names.index(t) for t in tools], xy,
                                                    self.snap if drawn <= self.max_tries else 0.0)
                if a is not None:
                    return a
            else:
                ok = np.flatnonzero(puzzle.action_space.inside(xy))
                if ok.size:
                    i = ok[0]
                    return puzzle.action_space.join(names.index(tools[i]), xy[i])
        raise RuntimeError(f"no legal placement found for {puzzle.name!r}")

    def _one_choice(self, puzzle: Puzzle, tool: str, n: int,
                    rng: np.random.Generator) -> tuple[list[str], np.ndarray]:
        """``n`` draws around one object (and one side) drawn once, all with ``tool``."""
        pick = np.full(n, self._pick(puzzle, len(self.centres(puzzle)), 1, rng)[0])
        below = np.full(n, rng.random() < 0.5)
        return [tool] * n, self._points(puzzle, [tool] * n, rng, pick, below)

    def sample_many(
        self, puzzle: Puzzle, n: int, rng: np.random.Generator, legal_only: bool = True
    ) -> list[Action]:
        """``n`` independent samples of :meth:`sample`."""
        return [self.sample(puzzle, rng, legal_only) for _ in range(n)]


def screened_batch(draw: Callable[[int], list], n: int, max_draws: int | None = None) -> list:
    r"""Up to ``n`` actions from rounds of ``draw(m)``, which draws ``m`` and returns those
    that pass its screen: ``2 (n - found)`` (at least 16) per round, at most ``max_draws``
    (default ``20 n``) in all, so fewer than ``n`` come back when the screen rarely passes."""
    max_draws = 20 * n if max_draws is None else max_draws
    out: list = []
    drawn = 0
    while len(out) < n and drawn < max_draws:
        m = min(max(2 * (n - len(out)), 16), max_draws - drawn)
        drawn += m
        out += draw(m)[:n - len(out)]
    return out


def uniform_legal(puzzle: Puzzle, rng: np.random.Generator, max_tries: int = 10000) -> Action:
    """A uniformly random legal action (:meth:`~puzzles.actions.ActionSpace.sample_legal`).

    Raises:
        RuntimeError: no legal placement in ``max_tries`` draws.
    """
    return puzzle.action_space.sample_legal(rng, max_tries)
