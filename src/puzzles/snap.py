r"""Snapping placements onto surfaces: the nearest legal point straight above or below.

A placement that overlaps an object is illegal. Instead of discarding it, a sampler can move it
vertically to the nearest legal point: a point inside a platform or the floor ends up resting
on its top (or hanging just under it), which is where many Virtual Tools solutions are (a
support under a bridge, a block on a see-saw). The reference SSUP runs place many of their
tools this way (``docs/engine.md`` has the shares).

The search is vectorised over actions with :meth:`~puzzles.puzzle.Puzzle.legal_mask`: offsets
``±step, ±2 step, ...`` up to ``max_shift`` are checked nearest first (up before down at equal
distance), one batch per offset of the actions still without a legal one; the first legal
offset is refined by bisection against the illegal point before it, and the result is kept
``margin`` px clear of the surface.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from puzzles.actions import Action
    from puzzles.puzzle import Puzzle

__all__ = ["snap_vertical"]


def _offsets(max_shift: float, step: float) -> np.ndarray:
    """``±step, ±2 step, ...`` up to ``max_shift``, nearest first, up before down."""
    k = np.arange(1, int(max_shift // step) + 1) * step
    return np.stack([k, -k], axis=1).ravel()


def _raised(action: Action, dy: float) -> Action:
    """``action`` moved ``dy`` px up (down for a negative ``dy``)."""
    # the action's own class, called directly: dataclasses.replace costs twice as much, and
    # this runs once per candidate and offset
    return type(action)(action.tool, action.x, action.y + dy)


def _first_legal(puzzle: Puzzle, acts: list[Action], offs: np.ndarray) -> np.ndarray:
    """Index into ``offs`` of each action's first legal vertical offset (-1: none).

    Offsets are tried in order, each only for the actions still without one, so a draw that
    finds a surface within a few steps is not checked at the offsets beyond it."""
    first = np.full(len(acts), -1)
    todo = np.arange(len(acts))
    for k, d in enumerate(offs):
        ok = puzzle.legal_mask([_raised(acts[i], d) for i in todo])
        first[todo[ok]] = k
        todo = todo[~ok]
        if not todo.size:
            break
    return first


def snap_vertical(puzzle: Puzzle, actions: Sequence[Any], max_shift: float = 60.0,
                  step: float = 4.0, margin: float = 0.5,
                  refine: int = 4) -> list[Action | None]:
    r"""Move each illegal action to the nearest legal point on its vertical line.

    Args:
        puzzle: The puzzle.
        actions: ``n`` actions; legal ones are returned unchanged.
        max_shift: Largest vertical move (px); 0 moves nothing (illegal actions give ``None``).
        step: Spacing (px) of the coarse search.
        margin: Clearance (px) kept from the surface the point was snapped to.
        refine: Bisection steps after the coarse search (precision ``step / 2**refine``).

    Returns:
        ``n`` entries: the action, its snapped version, or ``None`` when no legal point lies
        within ``max_shift``. Every returned action passes
        :meth:`~puzzles.puzzle.Puzzle.legal_mask`.

    Raises:
        ValueError: a non-positive ``step``, ``0 < max_shift < step`` or a negative
            ``max_shift``, ``margin`` or ``refine``.
    """
    if not step > 0 or not (max_shift == 0 or max_shift >= step):
        raise ValueError(f"need 0 < step <= max_shift, got step={step!r}, max_shift={max_shift!r}")
    if margin < 0 or refine < 0:
        raise ValueError(f"margin and refine must be non-negative, got {margin!r}, {refine!r}")
    acts = [puzzle.check_action(a) for a in actions]
    out: list[Action | None] = list(acts)
    bad = np.flatnonzero(~puzzle.legal_mask(acts)) if acts else np.zeros(0, int)
    if not max_shift:
        for i in bad:
            out[i] = None
    if not bad.size or not max_shift:
        return out
    offs = _offsets(max_shift, step)
    first = _first_legal(puzzle, [acts[i] for i in bad], offs)
    found = first >= 0
    rows = bad[found]
    legal_d = offs[first[found]]
    # Bisect between the legal offset and the illegal one a step nearer the start.
    illegal_d = legal_d - np.sign(legal_d) * step
    for _ in range(refine):
        mid = (legal_d + illegal_d) / 2
        mid_ok = puzzle.legal_mask([_raised(acts[i], d) for i, d in zip(rows, mid, strict=True)])
        legal_d = np.where(mid_ok, mid, legal_d)
        illegal_d = np.where(mid_ok, illegal_d, mid)
    shifted = legal_d + np.sign(legal_d) * margin
    cand = [_raised(acts[i], d) for i, d in zip(rows, shifted, strict=True)]
    cand_ok = puzzle.legal_mask(cand) if cand else np.zeros(0, bool)
    for i in bad:
        out[i] = None
    for i, a, keep, d in zip(rows, cand, cand_ok, legal_d, strict=True):
        out[i] = a if keep else _raised(acts[i], d)
    return out
