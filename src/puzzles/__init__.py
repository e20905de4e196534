"""Physical puzzles (Virtual Tools, PHYRE) on a pymunk engine faithful to the reference
implementations.

``puzzles.load_puzzle("phyre:00007:008")`` or ``puzzles.load_puzzle("Basic")`` gives the puzzle
of any benchmark family (:func:`puzzles.families.load_puzzle`).
"""

from importlib import metadata as _metadata

from puzzles.actions import Action, ActionError, ActionSpace, ToolPlacementSpace
from puzzles.families import load_puzzle
from puzzles.families.vt.format import from_vt_dict, load_vt_level, to_vt_dict, write_vt_level
from puzzles.levels import level_files, load_level, load_spec
from puzzles.physics import Physics, PlacementRule
from puzzles.puzzle import Puzzle
from puzzles.rollout import ILLEGAL, SOLVED, UNSOLVED, Rollout, Status
from puzzles.spec import PuzzleFormatError, PuzzleSpec, parse_spec, save_spec

try:
    __version__ = _metadata.version("pik-kernel")  # the distribution that ships this package
except _metadata.PackageNotFoundError:  # run from a source tree that was never installed
    __version__ = "0+unknown"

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
    "__version__",
    "from_vt_dict",
    "level_files",
    "load_level",
    "load_puzzle",
    "load_spec",
    "load_vt_level",
    "parse_spec",
    "save_spec",
    "ToolPlacementSpace",
    "to_vt_dict",
    "write_vt_level",
]
