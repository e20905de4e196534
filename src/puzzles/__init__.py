"""Virtual Tools puzzles on a pymunk engine faithful to the reference implementation."""

from puzzles.actions import Action, ActionError, ActionSpace, ToolPlacementSpace
from puzzles.families.vt.format import from_vt_dict, load_vt_level, to_vt_dict, write_vt_level
from puzzles.physics import Physics, PlacementRule
from puzzles.puzzle import Puzzle
from puzzles.rollout import ILLEGAL, SOLVED, UNSOLVED, Rollout, Status
from puzzles.spec import PuzzleFormatError, PuzzleSpec, load_spec, parse_spec, save_spec

__all__ = [
    "ILLEGAL",
    "SOLVED",
    "UNSOLVED",
    "Action",
    "ActionError",
    "ActionSpace",
    "Physics",
    "PlacementRule",
    "Puzzle",
    "PuzzleFormatError",
    "PuzzleSpec",
    "Rollout",
    "Status",
    "from_vt_dict",
    "load_spec",
    "load_vt_level",
    "parse_spec",
    "save_spec",
    "ToolPlacementSpace",
    "to_vt_dict",
    "write_vt_level",
]
