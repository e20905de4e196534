r"""The Causal-PIK score of a rollout: how much closer than doing nothing it gets to the goal.

For a rollout, ``d_c`` is the closest distance, over its recorded times, between the target
object(s) and the goal; ``d_0`` is the same distance for the puzzle's no-action rollout
(:attr:`~puzzles.puzzle.Puzzle.baseline`). The shaped value is

.. math::  f = (1 - d_c / d_0) \, e^{\beta d_c} \quad\text{if } d_c < d_0, \text{ else } 0,

and the score is ``1`` for a solved rollout and ``unsolved_scale * f`` otherwise.

Choices left open by the paper, made here:

* **Distance.** For an ``in_goal`` condition, the Euclidean distance from the target's body
  centre (the recorded position: centroid of a polygon, centre of a ball) to the goal region,
  0 inside it. The region is the ``goal`` object's polygon, or the polygon closed by a
  container's ``points``. Both are reduced to their **convex hull**, because that is the shape
  of the sensor the engine builds (``pymunk.Poly`` takes the hull of its vertices), so the
  region scored is exactly the region the goal timer uses; ``goal`` polygons are convex
  already and every container of the library is convex. A dynamic container's region moves
  with it (the target is mapped into the container's frame at each recorded time).
* **Several targets** (several ``objects`` or ``any_object``): the minimum over the targets of
  :meth:`~puzzles.puzzle.Puzzle.targets`, as any one target in the goal makes progress.
* **Touch goals**: the distance between the axis-aligned boxes of the two objects (0 when they
  overlap), recorded boxes for dynamic objects and the engine's boxes for static ones; with
  ``"*"``, the minimum over every other solid object (tool and walls included, as for the
  goal timer).
* **beta.** The exponent must penalise distance, so ``beta <= 0`` (a positive value raises
  ``ValueError``). The default ``beta = -0.01`` per px gives a decay length of 100 px: a sixth
  of the 600 px Virtual Tools world, about the size of its goal regions and objects. A rollout
  ending 100 px from the goal keeps ``e^-1 = 37 %`` of its relative improvement, one 300 px
  away 5 %, so near misses are clearly preferred to large relative gains far from the goal,
  while the score stays informative across the whole scene. ``beta = 0`` leaves the pure
  relative improvement.
* **d_0 == 0** (the no-action run already reaches the region without solving): no unsolved
  rollout can improve on it, and ``f = 0`` (the formula's own limit as ``d_0 -> 0``).
* **Illegal rollouts** score 0 (nothing was simulated); their :func:`goal_distance` is
  ``inf``.
* **Scaling.** Solved scores ``1.0``; unsolved rollouts score ``unsolved_scale * f`` with
  ``unsolved_scale = 0.9``, so ``0 <= score < 1`` for any unsolved rollout (at most 0.9, for a
  target that reached the goal without staying long enough) and solved is strictly highest.

All distances are vectorised with numpy over the recorded times (and targets).

**Objectives.** :func:`score` scores a rollout by its puzzle's family's
:attr:`~puzzles.families.base.Family.objective` (a name in :data:`OBJECTIVES`): ``"paper"``,
the score above (:func:`paper_score`), or ``"hold"`` (:func:`hold_score`): half the paper's
shaped value, half how long the goal held out of the time it must hold. PHYRE's near misses
(the green object touching the target for a moment or for 2.9 of its 3 s) all earn the paper's
score of 0.9; the hold objective orders them.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from puzzles.geometry import box_distance, convex_hull, convex_polygon_distance
from puzzles.noise import MentalSimulator
from puzzles.puzzle import Puzzle
from puzzles.rollout import ILLEGAL, Rollout
from puzzles.spec import ANY, PuzzleSpec
from puzzles.world import Simulation

DEFAULT_BETA = -0.01
"""Default distance penalty (per px) of the score's exponential term."""

UNSOLVED_SCALE = 0.9
"""Unsolved rollouts score at most this much; solved ones score 1."""


# ---- pure scoring -------------------------------------------------------------------------
def _check_beta(beta: float) -> float:
    if not math.isfinite(beta) or beta > 0:
        raise ValueError(f"beta must be finite and <= 0 (it penalises distance), got {beta!r}")
    return float(beta)


def _check_scale(unsolved_scale: float) -> float:
    if not (0 <= unsolved_scale < 1):
        raise ValueError(f"unsolved_scale must be in [0, 1), got {unsolved_scale!r}")
    return float(unsolved_scale)


def shaped_value(d_c: float, d_0: float, beta: float = DEFAULT_BETA) -> float:
    r"""``f = (1 - d_c/d_0) exp(beta d_c)`` if ``d_c < d_0``, else 0 (so 0 when ``d_0 == 0``).

    Raises:
        ValueError: a negative or NaN distance, or ``beta > 0``.
    """
    beta = _check_beta(beta)
    if not (d_c >= 0 and d_0 >= 0):
        raise ValueError(f"distances must be non-negative, got d_c={d_c!r}, d_0={d_0!r}")
    if not d_c < d_0:
        return 0.0
    if math.isinf(d_0):
        return math.exp(beta * d_c)
    return (1.0 - d_c / d_0) * math.exp(beta * d_c)


def score_from_distances(d_c: float, d_0: float, solved: bool = False,
                         beta: float = DEFAULT_BETA,
                         unsolved_scale: float = UNSOLVED_SCALE) -> float:
    """The score given the distances: 1 if solved, else ``unsolved_scale * f``."""
    unsolved_scale = _check_scale(unsolved_scale)
    if solved:
        _check_beta(beta)
        return 1.0
    return unsolved_scale * shaped_value(d_c, d_0, beta)


def _rot(angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.cos(angle), np.sin(angle)


# ---- per-puzzle geometry, computed once -------------------------------------------------------
@dataclass
class _StaticGeometry:
    spec: PuzzleSpec
    centres: dict[str, tuple[float, float]]  # engine positions at build (dynamic or not)
    boxes: dict[str, tuple[float, float, float, float]]  # static solids only
    hulls: dict[str, np.ndarray]  # goal regions


_CACHE: weakref.WeakKeyDictionary[Puzzle, _StaticGeometry] = weakref.WeakKeyDictionary()
_BASELINE: weakref.WeakKeyDictionary[Puzzle, tuple[PuzzleSpec, float]] = (
    weakref.WeakKeyDictionary())


def _static_geometry(puzzle: Puzzle) -> _StaticGeometry:
    geo = _CACHE.get(puzzle)
    if geo is not None and geo.spec is puzzle.spec:
        return geo
    spec = puzzle.spec
    sim = Simulation(spec, puzzle.physics)
    boxes = {n: e.bounding_box() for n, e in sim.entities.items() if not e.dynamic and e.shapes}
    centres = {o.name: o.centroid() for o in spec.objects}
    hulls = {o.name: convex_hull(np.array(o.control_points())) for o in spec.objects
             if o.kind in ("goal", "container")}
    geo = _StaticGeometry(spec, centres, boxes, hulls)
    _CACHE[puzzle] = geo
    return geo


def _track(rollout: Rollout, geo: _StaticGeometry, name: str) -> np.ndarray:
    """``T x 2`` positions of an object (constant for static objects)."""
    if name in rollout.names:
        return rollout.positions[:, rollout.index(name)]
    return np.broadcast_to(np.array(geo.centres[name], dtype=float), (len(rollout.times), 2))


def _boxes(rollout: Rollout, geo: _StaticGeometry, name: str) -> np.ndarray:
    if name in rollout.names:
        return rollout.boxes[:, rollout.index(name)]
    return np.broadcast_to(np.array(geo.boxes[name], dtype=float), (len(rollout.times), 4))


# ---- distances ----------------------------------------------------------------------------
def goal_distances(puzzle: Puzzle, rollout: Rollout) -> np.ndarray:
    r"""Distance to the goal at every recorded time (``T``), minimised over the targets.

    Raises:
        ValueError: the rollout is illegal or has no recorded trajectory (``record=False``).
    """
    if rollout.status == ILLEGAL:
        raise ValueError("an illegal rollout has no trajectory")
    if len(rollout.times) == 0:
        raise ValueError("the rollout has no recorded trajectory; run it with record=True")
    geo = _static_geometry(puzzle)
    goal = puzzle.spec.goal
    if goal.kind == "touch":
        a, b = goal.objects
        box_a = _boxes(rollout, geo, a)
        others = [b] if b != ANY else (
            [n for n in rollout.names if n != a] + [n for n in geo.boxes if n != a])
        return np.min([box_distance(box_a, _boxes(rollout, geo, o)) for o in others], axis=0)
    targets = puzzle.targets()
    if not targets:
        raise ValueError(f"puzzle {puzzle.name!r} has no target objects")
    points = np.stack([_track(rollout, geo, t) for t in targets], axis=1)  # T x k x 2
    hull = geo.hulls[goal.goal]
    if goal.goal in rollout.names:  # a moving container: work in its initial frame
        i = rollout.index(goal.goal)
        c0 = np.array(geo.centres[goal.goal])
        cos, sin = _rot(rollout.angles[:, i])
        rel = points - rollout.positions[:, i][:, None, :]
        x = cos[:, None] * rel[..., 0] + sin[:, None] * rel[..., 1]
        y = -sin[:, None] * rel[..., 0] + cos[:, None] * rel[..., 1]
        points = np.stack([x, y], axis=-1) + c0
    return convex_polygon_distance(points, hull).min(axis=1)


def goal_distance(puzzle: Puzzle, rollout: Rollout) -> float:
    r"""``d_c``: the closest the target(s) came to the goal over the rollout (see module doc).

    Returns:
        The distance in px (0 if a target reached the region); ``inf`` for an illegal rollout.
    """
    if rollout.status == ILLEGAL:
        return math.inf
    return float(goal_distances(puzzle, rollout).min())


def baseline_distance(puzzle: Puzzle) -> float:
    """``d_0``: :func:`goal_distance` of the puzzle's no-action rollout (computed once)."""
    cached = _BASELINE.get(puzzle)
    if cached is not None and cached[0] is puzzle.spec:
        return cached[1]
    d_0 = goal_distance(puzzle, puzzle.baseline)
    _BASELINE[puzzle] = (puzzle.spec, d_0)
    return d_0


def score(puzzle: Puzzle, rollout: Rollout, beta: float = DEFAULT_BETA,
          unsolved_scale: float = UNSOLVED_SCALE, d_0: float | None = None) -> float:
    r"""The score of a rollout by its puzzle's objective: the family's
    :attr:`~puzzles.families.base.Family.objective` (``"paper"``, :func:`paper_score`, for a
    puzzle of no family).

    Args:
        puzzle: the puzzle.
        rollout: a rollout of an action on it (true or mental).
        beta, unsolved_scale, d_0: as for :func:`paper_score`.

    Returns:
        1 if solved, 0 if illegal, at most ``unsolved_scale`` otherwise.
    """
    return OBJECTIVES[objective_of(puzzle)](puzzle, rollout, beta, unsolved_scale, d_0)


def objective_of(puzzle: Puzzle) -> str:
    r"""The name of ``puzzle``'s objective (a key of :data:`OBJECTIVES`).

    Raises:
        ValueError: the family names an unknown objective.
    """
    name = getattr(getattr(puzzle, "family", None), "objective", "paper")
    if name not in OBJECTIVES:
        raise ValueError(f"family {puzzle.family.name!r}: unknown objective {name!r}; "
                         f"objectives are {list(OBJECTIVES)}")
    return name


def hold_score(puzzle: Puzzle, rollout: Rollout, beta: float = DEFAULT_BETA,
               unsolved_scale: float = UNSOLVED_SCALE, d_0: float | None = None) -> float:
    r"""The hold objective of a rollout: 1 if solved, 0 if illegal, else

    .. math::  \text{unsolved\_scale} \cdot \tfrac12 \left(f + \min(h / H, 1)\right),

    with ``f`` the paper score's shaped value (:func:`shaped_value` of ``d_c`` and ``d_0``,
    1 when the goal was reached), ``h`` the longest time the goal condition held without a
    break (:attr:`~puzzles.rollout.Rollout.goal_held`) and ``H`` the time it must hold. A
    brief touch scores 0.45 and one held 2.9 of PHYRE's 3 s 0.885, where the paper's score
    gives both 0.9; short of the goal, it is half the paper's score.

    Caveat: ``h`` is known only for goals the engine polls (PHYRE's touch); for others, and
    for rollouts without it (the real PHYRE's), ``h = 0``.

    Args:
        puzzle, rollout, beta, unsolved_scale, d_0: as for :func:`paper_score`.
    """
    end = _terminal(rollout, beta, unsolved_scale)
    if end is not None:
        return end
    f = shaped_value(*_distances(puzzle, rollout, d_0), beta)
    must = puzzle.spec.goal.duration
    part = min(rollout.goal_held / must, 1.0) if must > 0 else 0.0
    return unsolved_scale * 0.5 * (f + part)


def _terminal(rollout: Rollout, beta: float, unsolved_scale: float) -> float | None:
    """The arguments checked; 1 for a solved rollout, 0 for an illegal one, else None."""
    _check_beta(beta)
    _check_scale(unsolved_scale)
    if rollout.solved:
        return 1.0
    return 0.0 if rollout.status == ILLEGAL else None


def _distances(puzzle: Puzzle, rollout: Rollout, d_0: float | None) -> tuple[float, float]:
    """``(d_c, d_0)``; ``d_0`` the true baseline's unless given."""
    return goal_distance(puzzle, rollout), baseline_distance(puzzle) if d_0 is None else d_0


def paper_score(puzzle: Puzzle, rollout: Rollout, beta: float = DEFAULT_BETA,
                unsolved_scale: float = UNSOLVED_SCALE, d_0: float | None = None) -> float:
    r"""The Causal-PIK paper's score of a rollout of ``puzzle`` (the module docstring).

    Args:
        puzzle: the puzzle (its baseline gives ``d_0``).
        rollout: a rollout of an action on it (true or mental).
        beta: distance penalty per px, ``<= 0``.
        unsolved_scale: the factor applied to unsolved rollouts, in ``[0, 1)``.
        d_0: the no-action distance to compare with, if not the true baseline's
            (:func:`baseline_distance`); e.g. that of the no-action rollout of the same noisy
            scene, for a mental rollout. With the true baseline, a noisy scene that merely starts
            the target a little closer to the goal earns a small positive score.

    Returns:
        1 if solved; 0 if illegal; ``unsolved_scale * f`` otherwise, in ``[0, unsolved_scale]``.

    Raises:
        ValueError: ``beta > 0``, a bad ``unsolved_scale``, or an unsolved legal rollout with no
            recorded trajectory.
    """
    end = _terminal(rollout, beta, unsolved_scale)
    if end is not None:
        return end
    return score_from_distances(*_distances(puzzle, rollout, d_0), False, beta, unsolved_scale)


def imagined_score(puzzle: Puzzle, sim: MentalSimulator, action: Any, seed: int,
                   beta: float = DEFAULT_BETA, unsolved_scale: float = UNSOLVED_SCALE) -> float:
    r"""The score of one mental rollout, against the no-action rollout of the same noisy scene.

    Scored against the true baseline instead, a noisy scene in which the target merely starts
    or rolls a little closer to the goal gives every action, one that touches nothing
    included, the same positive score; against its own counterfactual
    (:meth:`~puzzles.noise.MentalSimulator.baseline`) such an action scores about 0, as it
    does in the real world.

    Args:
        puzzle: the puzzle.
        sim: its mental simulator.
        action: the action (as for :meth:`~puzzles.puzzle.Puzzle.run`).
        seed: the noise sample (see :meth:`~puzzles.noise.MentalSimulator.run`).
        beta, unsolved_scale: as for :func:`score`.
    """
    d_0 = goal_distance(puzzle, sim.baseline(seed))
    return score(puzzle, sim.run(action, seed=seed), beta, unsolved_scale, d_0=d_0)


OBJECTIVES = {"paper": paper_score, "hold": hold_score}
"""The objectives a family may name, by name."""


def ssup_reward(puzzle: Puzzle, rollouts: Iterable[Rollout]) -> float:
    r"""SSUP's reward (Allen, Smith & Tenenbaum 2020): one minus the mean closest distance to
    the goal, normalised by the no-action one.

    ``r = 1 - mean_i(d_c,i) / d_0``, with :func:`goal_distance` ``d_c`` of each rollout and
    :func:`baseline_distance` ``d_0``: 1 when every rollout reaches the goal, 0 for doing as
    well as nothing, negative for worse (the paper's definition is not clipped). Illegal
    rollouts and ``d_0 == 0`` give 0.
    """
    d = [goal_distance(puzzle, r) for r in rollouts]
    d_0 = baseline_distance(puzzle)
    if not d or d_0 == 0 or not all(math.isfinite(x) for x in d):
        return 0.0
    return 1.0 - float(np.mean(d)) / d_0


def mental_score(puzzle: Puzzle, sim: MentalSimulator, action: Any, seeds: Iterable[int],
                 counterfactual: bool = False) -> float:
    r"""The mean score of the mental rollouts of ``action`` on the samples ``seeds``.

    Args:
        puzzle: the puzzle.
        sim: its mental simulator.
        action: the action (as for :meth:`~puzzles.puzzle.Puzzle.run`).
        seeds: the noise samples (see :meth:`~puzzles.noise.MentalSimulator.run`).
        counterfactual: score each rollout against its own world's no-action rollout
            (:func:`imagined_score`) instead of the true one's (:func:`score`).
    """
    if counterfactual:
        values = [imagined_score(puzzle, sim, action, s) for s in seeds]
    else:
        values = [score(puzzle, sim.run(action, seed=s)) for s in seeds]
    return float(np.mean(values))
