r"""The Virtual Tools family (Allen, Smith & Tenenbaum 2020): 20 original levels to test on,
207 variations of them to train on, three tools, 10 attempts.

The folder holds what is particular to Virtual Tools: its level-file format
(:mod:`~puzzles.families.vt.format`), the stored levels (:mod:`~puzzles.families.vt.library`;
the variations among them were made by ``tools/vt_variations.py``, not shipped) and the game's
physics (:mod:`~puzzles.families.vt.physics`). Its actions are the engine's tool placements
(:class:`~puzzles.actions.ToolPlacementSpace`), sampled by SSUP's object prior
(:mod:`puzzles.priors`).
"""

from __future__ import annotations

from types import MappingProxyType

from puzzles.families.base import Family, UnknownPuzzleError
from puzzles.families.vt import library
from puzzles.families.vt.physics import VT_PHYSICS
from puzzles.puzzle import Puzzle

__all__ = ["FAMILY", "VT_PHYSICS", "VTFamily"]


class VTFamily(Family):
    r"""Virtual Tools: splits ``"test"`` (the 20 originals, in the game's order) and
    ``"train"`` (the variations; never the originals)."""

    name = "vt"
    description = "Virtual Tools: place one of three tools to get a ball into a goal"
    max_attempts = 10
    splits = ("test", "train")
    physics = VT_PHYSICS
    sets = MappingProxyType({"original": "test", "variations": "train"})
    template_column = False  # a variation's name begins with its level's

    def templates(self) -> list[str]:
        r"""The 20 original levels, whose variations are made from them."""
        return list(library.ORIGINAL_LEVELS)

    def template_of(self, name: str) -> str | None:
        r"""The original level of ``name``: itself, or the level of a variation
        ``"LEVEL_LEVEL_..."``."""
        for level in library.ORIGINAL_LEVELS:
            if name == level or name.startswith(f"{level}_{level}_"):
                return level
        return None

    def split_names(self, split: str) -> list[str]:
        return library.list_puzzles("original" if split == "test" else "variations")

    def load_puzzle(self, name: str) -> Puzzle:
        try:
            puzzle = library.load_puzzle(name)
        except KeyError:
            raise UnknownPuzzleError(
                f"no Virtual Tools puzzle named {name!r}; original levels are: "
                f"{', '.join(library.ORIGINAL_LEVELS)} (see `puzzles list --set variations` "
                "for the variations)") from None
        puzzle.family = self
        return puzzle


FAMILY = VTFamily()
