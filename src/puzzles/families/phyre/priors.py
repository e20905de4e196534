r"""SSUP's object-based prior (Allen, Smith & Tenenbaum 2020) for PHYRE's ball action.

SSUP's "Sample" step draws actions near the objects that can move: a sample picks a tool
uniformly, picks one of the scene's dynamic objects uniformly, and draws the placement point
around that object (:class:`~puzzles.priors.ObjectPrior`, whose default shape, an
isotropic Gaussian around the object's initial centre, is the one Causal-PIK's paper loop and
this module keep). PHYRE's BALL action has no tool to choose but a radius, so a sample here

1. picks one of the task's dynamic objects uniformly (SSUP's rule: every object that can move,
   the green goal object no more often than the others);
2. draws the radius value ``r`` uniformly over ``[0, 1]`` (PHYRE's radii 2-32 px): the
   analogue of SSUP's uniform tool choice, since a radius is the one property of the "tool"
   PHYRE lets the agent choose;
3. draws the ball's centre from an isotropic Gaussian (sd :attr:`BallObjectPrior.sigma` px)
   around the object's initial centre: on it, above, below or beside it.

A draw whose ball is not valid (outside the scene, or overlapping a body: PHYRE's rule,
:meth:`~puzzles.families.phyre.actions.BallSpace.admits` and the world's placement check) is
redrawn, so samples are legal by default; legality therefore thins the large balls near an
object (a ball of radius 30 px drawn near an object's centre overlaps it), and legal samples
have a mean ``r`` near 0.27 rather than 0.5 (uniform legal actions: 0.40).

What is SSUP's and what was inferred for PHYRE:

* the choice of an object, uniform over the dynamic ones, and the Gaussian placement around
  its centre are SSUP's (Allen et al. 2020, the "Sample" step; the rule and shape
  :class:`~puzzles.priors.ObjectPrior` implements for Virtual Tools);
* the radius, uniform, is inferred (SSUP has no radius; it chooses among its tools uniformly);
* ``sigma = 21`` px is inferred, not fitted: the 50 px of the paper-loop Gaussian (about one
  object's size in Virtual Tools' 600 px scene) scaled to PHYRE's 256 px scene
  (``50 * 256 / 600``); the whole Gaussian, not only above the object, since PHYRE's
  solutions often put the ball beside or under a falling object (``docs/phyre.md``, "The
  ball prior", measures both on a training fold);
* after :attr:`BallObjectPrior.max_tries` object-based draws without a legal ball,
  :meth:`~BallObjectPrior.sample` draws uniformly over the action cube until one is legal
  (as :class:`~puzzles.priors.ObjectPrior` does).

Draws are screened in batches with the space's fast ``legal_mask``;
:meth:`~BallObjectPrior.sample` confirms the first legal draw with the exact ``is_legal``, so
it returns an exactly legal action distributed as the first legal draw of the sequential
procedure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from puzzles.families.phyre.physics import SCENE_SIZE
from puzzles.priors import screened_batch

if TYPE_CHECKING:  # the ball space imports this module, for its default prior
    from puzzles.actions import ActionSpace
    from puzzles.families.phyre.actions import BallAction
    from puzzles.puzzle import Puzzle

__all__ = ["BallObjectPrior"]

_FIRST_BATCH, _MAX_BATCH = 4, 64  # draws checked at once by sample: doubling from 4 up to 64
_UNIFORM_TRIES = 10_000  # uniform draws after max_tries before giving up
_SCALE = SCENE_SIZE - 1  # PHYRE's ball centre is (x * 255, y * 255) px


@dataclass(frozen=True)
class BallObjectPrior:
    r"""Object-based prior over PHYRE's ball actions (SSUP's "Sample" step; see the module).

    It has the interface of :class:`~puzzles.priors.ObjectPrior` and
    :class:`~puzzles.actions.UniformPrior` (``fits``, ``sample``, ``sample_many``,
    ``sample_batch``, ``centres``).

    Args:
        sigma: standard deviation (px) of the Gaussian around the chosen object's centre;
            inferred for PHYRE (see the module).
        max_tries: object-based draws before :meth:`sample` falls back to uniform actions.

    Raises:
        ValueError: a non-positive ``sigma`` or a negative ``max_tries``.
    """

    sigma: float = 21.0
    max_tries: int = 200

    def __post_init__(self) -> None:
        if not (isinstance(self.sigma, (int, float)) and not isinstance(self.sigma, bool)
                and math.isfinite(self.sigma) and self.sigma > 0):
            raise ValueError(f"BallObjectPrior.sigma must be a positive number, "
                             f"got {self.sigma!r}")
        if isinstance(self.max_tries, bool) or not isinstance(self.max_tries, int) \
                or self.max_tries < 0:
            raise ValueError(f"BallObjectPrior.max_tries must be a non-negative integer, "
                             f"got {self.max_tries!r}")

    def fits(self, space: ActionSpace) -> bool:
        r"""Whether this prior can sample ``space``: a space whose own default prior is a ball
        prior (PHYRE's ball actions, :class:`~puzzles.families.phyre.actions.BallSpace`)."""
        return isinstance(space.default_prior(), BallObjectPrior)

    def objects(self, puzzle: Puzzle) -> np.ndarray:
        r"""``D x 2`` initial centres (px) of the dynamic objects (the scene's middle when
        there is none)."""
        base = puzzle.baseline
        if base.positions.size:
            return np.asarray(base.positions[0], dtype=float)
        return np.array([[puzzle.width / 2, puzzle.height / 2]])

    def centres(self, puzzle: Puzzle) -> np.ndarray:
        r"""``D x 3`` the prior's mean per object in the action's own values ``(x, y, r)``: the
        object's centre in unit coordinates and the middle radius value 0.5 (what an agent
        takes as a component's mean, as it takes ObjectPrior's centres in pixels)."""
        xy = self.objects(puzzle) / _SCALE
        return np.column_stack([xy, np.full(len(xy), 0.5)])

    def draw(self, puzzle: Puzzle, n: int, rng: np.random.Generator) -> np.ndarray:
        r"""``n x 3`` object-based values ``(x, y, r)`` before any validity check."""
        centres = self.objects(puzzle)
        pick = rng.integers(len(centres), size=n)
        r = rng.random(n)
        xy = centres[pick] + rng.normal(0.0, self.sigma, (n, 2))
        return np.column_stack([xy / _SCALE, r])

    @staticmethod
    def _check_category(category: Any) -> None:
        if category is not None:
            raise ValueError(f"PHYRE's ball actions have no categories; got {category!r}")

    def sample_batch(self, puzzle: Puzzle, n: int, rng: np.random.Generator,
                     max_draws: int | None = None) -> list[BallAction]:
        r"""Up to ``n`` actions from the prior that pass the fast legality check, drawn and
        checked in bulk (no fallback to uniform actions: for candidate sets, whose members
        are checked again when executed).

        Args:
            puzzle: a PHYRE task.
            n: the number of actions wanted.
            rng: the random generator.
            max_draws: at most this many draws (default ``20 n``); fewer than ``n`` actions
                are returned when the prior rarely lands on a legal ball.
        """
        space = puzzle.action_space

        def draw(m: int) -> list[BallAction]:
            values = self.draw(puzzle, m, rng)
            acts = space.from_unit(values[space.inside(values)])
            mask = space.legal_mask(acts) if acts else []
            return [a for a, ok in zip(acts, mask, strict=True) if ok]

        return screened_batch(draw, n, max_draws)

    def sample(self, puzzle: Puzzle, rng: np.random.Generator, legal_only: bool = True,
               category: Any = None) -> BallAction:
        r"""One action from the prior (exactly legal unless ``legal_only`` is False, when only
        values outside the unit cube are redrawn).

        Args:
            puzzle: a PHYRE task.
            rng: the random generator.
            legal_only: redraw invalid balls.
            category: ``None``, the ball space's only category (as agents pass one).

        Raises:
            RuntimeError: no legal ball in ``max_tries`` object-based and 10,000 uniform draws.
            ValueError: a category other than ``None``.
        """
        self._check_category(category)
        space = puzzle.action_space
        total = self.max_tries + _UNIFORM_TRIES
        drawn, batch = 0, _FIRST_BATCH
        while drawn < total:
            n = min(batch, total - drawn)
            batch = min(2 * batch, _MAX_BATCH)
            if drawn < self.max_tries:
                n = min(n, self.max_tries - drawn)
                values = self.draw(puzzle, n, rng)
            else:
                values = rng.random((n, 3))
            drawn += n
            if legal_only:
                action = space.first_legal([0] * n, values)
                if action is not None:
                    return action
            else:
                ok = np.flatnonzero(space.inside(values))
                if ok.size:
                    return space.from_unit(values[ok[:1]])[0]
        raise RuntimeError(f"no legal ball found for {puzzle.name!r}")

    def sample_many(self, puzzle: Puzzle, n: int, rng: np.random.Generator,
                    legal_only: bool = True) -> list[BallAction]:
        r"""``n`` independent samples of :meth:`sample`."""
        return [self.sample(puzzle, rng, legal_only) for _ in range(n)]
