r"""Virtual Tools actions: one of three tools at a point, snapping onto surfaces."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from puzzles.actions import Action, ToolPlacementSpace
from puzzles.families.vt.placement import snap_vertical

__all__ = ["VTActionSpace"]


class VTActionSpace(ToolPlacementSpace):
    r"""Tool placements ``(tool, x, y)`` whose illegal points snap vertically onto the nearest
    surface (:func:`~puzzles.families.vt.placement.snap_vertical`), where many Virtual Tools
    solutions lie."""

    def snap(self, actions: Sequence[Any], max_shift: float) -> list[Action | None]:
        r"""Illegal placements move up to ``max_shift`` px up or down onto the nearest surface
        (0 drops them)."""
        return snap_vertical(self.puzzle, actions, max_shift=max_shift)
