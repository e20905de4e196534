"""The puzzle library: the 20 original Virtual Tools levels and their variations.

The levels are stored in the project's own format (:mod:`puzzles.spec`), not in the Virtual
Tools level-file format (:mod:`puzzles.families.vt.format`): the ``vt`` of
``puzzles/families/vt/levels/`` names the family. The folder holds ``original/<Level>.json`` and
``variations/<Level>_<template>_<id>.json`` (its ``README.md`` says the same). A library file
reads with :func:`puzzles.levels.load_level` like any level file; :func:`~puzzles.families.vt.
format.write_vt_level` writes a level in the Virtual Tools format.
"""

from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path

from puzzles.families.vt.physics import VT_PHYSICS
from puzzles.levels import load_spec
from puzzles.puzzle import Puzzle
from puzzles.spec import PuzzleSpec

LIBRARY = Path(__file__).parent / "levels"
"""The library's folder; its files are in the project's format, not the Virtual Tools one."""
ORIGINAL_LEVELS = (
    "Basic",
    "Bridge",
    "Catapult",
    "Chaining",
    "Falling_A",
    "Falling_B",
    "Gap",
    "Launch_A",
    "Launch_B",
    "Prevention_A",
    "Prevention_B",
    "SeeSaw",
    "Shafts_A",
    "Shafts_B",
    "Table_A",
    "Table_B",
    "Towers_A",
    "Towers_B",
    "Unbox",
    "Unsupport",
)
SETS = ("original", "variations")


def _set_dir(set_name: str) -> Path:
    if set_name not in SETS:
        raise ValueError(f"unknown puzzle set {set_name!r}; sets are {SETS}")
    return LIBRARY / set_name


def list_puzzles(set_name: str = "original") -> list[str]:
    """Names of the puzzles in a set (``"original"`` in the game's order, or ``"variations"``)."""
    if set_name == "original":
        return list(ORIGINAL_LEVELS)
    return sorted(p.stem for p in _set_dir(set_name).glob("*.json"))


def variations_of(level: str) -> list[str]:
    """Names of the stored variations of an original level."""
    return [n for n in list_puzzles("variations") if n.startswith(f"{level}_{level}_")]


@lru_cache(maxsize=512)
def load_puzzle_spec(name: str) -> PuzzleSpec:
    """The stored spec of a puzzle, by name (original levels first, then variations)."""
    for set_name in SETS:
        path = _set_dir(set_name) / f"{name}.json"
        if path.exists():
            return load_spec(path)
    raise KeyError(f"no puzzle named {name!r}; see `puzzles list`")


def load_puzzle(name: str, **kwargs) -> Puzzle:
    r"""A :class:`~puzzles.puzzle.Puzzle` from the library, by name, with Virtual Tools'
    physics (the file's ``physics`` section, which the library's files state;
    :data:`~puzzles.families.vt.physics.VT_PHYSICS` otherwise).

    Args:
        name: the puzzle's name.
        **kwargs: passed to :class:`~puzzles.puzzle.Puzzle` (e.g. ``max_time``, ``physics``).
    """
    spec = load_puzzle_spec(name)
    return Puzzle(spec, **{"physics": spec.physics or VT_PHYSICS, **kwargs})


def reference_dir() -> Path | None:
    """``shared/reference`` beside the project, if present (``PIK_REFERENCE`` overrides)."""
    env = os.environ.get("PIK_REFERENCE")
    candidates = [Path(env)] if env else []
    here = Path(__file__).resolve()
    candidates += [p / "shared" / "reference" for p in here.parents]
    candidates += [Path.cwd().parent / "shared" / "reference"]
    for c in candidates:
        if (c / "vt-outcomes").is_dir():
            return c
    return None
