r"""Levels of a benchmark family: their names, their order, the attempt cap, loading them.

Everything the benchmark knows about a family goes through this module, which asks the family
registry (:mod:`puzzles.families`). A family is a registry name (``"vt"``) or
``"module:attribute"`` naming a :class:`~puzzles.families.Family` object (imported where it is
needed, worker processes included). A level is a puzzle name of the family (``"Basic"``, a
variation such as ``"Basic_Basic_0"``), a split name of the family (``"test"``, ``"train"``;
``"original"`` and ``"all"`` also mean the test split), a path to a level file, or a folder
of them (its ``.json`` files, in name order). A level file is in either format, the project's
or Virtual Tools' (:func:`puzzles.levels.load_level` tells them apart); its level is named by
the puzzle in it (a Virtual Tools level by its file name) and is loaded from the file.

Example::

    from pik_kernel.bench.levels import level_sources, load_puzzle

    sources = level_sources("Basic,my_levels/ramp.json")
    # {"Basic": "Basic", "Ramp": "/home/me/my_levels/ramp.json"}: Ramp is the file's puzzle
    puzzle = load_puzzle(sources["Ramp"])
    level_sources("my_levels")  # every level file in the folder
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from pik_kernel.bench.errors import BenchmarkError
from puzzles.families import DEFAULT_FAMILY, UnknownPuzzleError, get_family
from puzzles.suggest import did_you_mean

if TYPE_CHECKING:
    from puzzles.families import Family
    from puzzles.puzzle import Puzzle
    from puzzles.spec import PuzzleSpec

PUBLISHED = {"vt": "pik_kernel.published:reference_auccess"}
"""Where each family's published per-level AUCCESS comes from (``f(max_attempts=K)``)."""
DEFAULT_MAX_ATTEMPTS = 10  # Virtual Tools' K, the default family's
TEST_SPLIT = ("original", "all")  # level names meaning "the family's test split"


def _family(family: str | Family = DEFAULT_FAMILY) -> Family:
    r""":func:`puzzles.families.get_family`, its errors as the benchmark's.

    Raises:
        BenchmarkError: unknown family, or one that cannot be imported.
    """
    try:
        return get_family(family)
    except ValueError as err:
        raise BenchmarkError(str(err)) from None


def family_max_attempts(family: str | Family = DEFAULT_FAMILY) -> int:
    r"""The attempt cap ``K`` of a family (10 for Virtual Tools).

    Raises:
        BenchmarkError: unknown family.
    """
    return _family(family).max_attempts


def level_order(family: str | Family = DEFAULT_FAMILY) -> list[str]:
    r"""The family's test levels in their canonical order (the 20 original Virtual Tools levels).

    Raises:
        BenchmarkError: unknown family.
    """
    return _family(family).puzzle_names()


def has_level(name: str, family: str | Family = DEFAULT_FAMILY) -> bool:
    r"""Whether ``name`` is a puzzle of the family (any split).

    Raises:
        BenchmarkError: unknown family.
    """
    return _family(family).has_puzzle(name)


def is_level_file(level: str, family: str | Family = DEFAULT_FAMILY) -> bool:
    r"""Whether ``level`` names a puzzle file rather than a puzzle of the family.

    A name ending in ``.json`` is a file; so is an existing file whose name is not a puzzle of
    the family (a puzzle's name wins over a file of the same name in the working folder).
    """
    path = Path(level)
    return path.suffix.lower() == ".json" or (path.is_file() and not has_level(level, family))


def is_level_folder(level: str, family: str | Family = DEFAULT_FAMILY) -> bool:
    r"""Whether ``level`` names a folder of level files rather than a puzzle of the family."""
    return Path(level).is_dir() and not has_level(level, family)


def _read_level_file(path: str) -> PuzzleSpec:
    from puzzles.levels import load_level as load_level_file
    from puzzles.spec import PuzzleFormatError

    try:
        return load_level_file(path)
    except PuzzleFormatError as err:
        raise BenchmarkError(f"cannot read level file {path!r}: {err}") from None


def _folder_files(folder: str) -> list[str]:
    from puzzles.levels import level_files
    from puzzles.spec import PuzzleFormatError

    try:
        return [str(p) for p in level_files(folder)]
    except PuzzleFormatError as err:
        raise BenchmarkError(f"cannot read level folder {folder!r}: {err}") from None


def _split_levels(lvl: str, fam: Family) -> list[str] | None:
    """The puzzles a split name stands for (``None``: not a split name)."""
    if lvl in TEST_SPLIT:
        return fam.puzzle_names()
    if lvl in fam.splits:
        return fam.puzzle_names(lvl)
    return None


def level_sources(levels: str | Sequence[str] | None,
                  family: str | Family = DEFAULT_FAMILY) -> dict[str, str]:
    r"""Validated levels, each with where to load it from.

    Args:
        levels: puzzle names, split names, level files and folders of them, a comma-separated
            string of them, or ``None`` (the family's test split, :func:`level_order`).
        family: the benchmark family.

    Returns:
        ``{level name: source}`` in the order given, duplicates dropped; the source is the name
        itself for a puzzle of the family, the absolute path for a file (the level's name is
        then the puzzle's name in the file). :func:`load_puzzle` takes the source.

    Raises:
        BenchmarkError: an unknown family or level name, an unreadable or invalid file, two
            different levels of the same name, or no levels.
    """
    fam = _family(family)
    if levels is None:
        return {lvl: lvl for lvl in fam.puzzle_names()}
    if isinstance(levels, str):
        levels = [s.strip() for s in levels.split(",") if s.strip()]
    out: dict[str, str] = {}
    for lvl in levels:
        split = _split_levels(lvl, fam)
        if split is not None:
            for x in split:
                out.setdefault(x, x)
        elif is_level_folder(lvl, fam):
            for path in _folder_files(lvl):
                _add_level(out, *_file_level(path))
        elif is_level_file(lvl, fam):
            _add_level(out, *_file_level(lvl))
        elif fam.has_puzzle(lvl):
            _add_level(out, lvl, lvl)
        elif _names_a_folder(lvl):
            raise BenchmarkError(f"no such folder: {lvl}")
        else:
            raise BenchmarkError(
                f"unknown level {lvl!r}{did_you_mean(lvl, _level_names(fam))} of family "
                f"{fam.name!r}; {_known_levels(fam)}; or give a level file or a folder of them")
    if not out:
        raise BenchmarkError("no levels given")
    return out


LISTED_LEVELS = 30
"""The most test levels an unknown-level error lists (PHYRE has hundreds per split)."""


def _known_levels(fam: Family) -> str:
    r"""What an unknown-level error says the family has: its test levels and splits, or, for
    a family with more than :data:`LISTED_LEVELS`, their numbers and the command listing them."""
    test, splits = fam.puzzle_names(), list(fam.splits)
    if len(test) > LISTED_LEVELS or len(splits) > LISTED_LEVELS:
        return (f"it has {len(test)} test levels and {len(splits)} splits (see puzzles list "
                f"--family {fam.name})")
    return f"its test levels are: {', '.join(test)} (splits: {', '.join(splits)})"


def _names_a_folder(level: str) -> bool:
    r"""Whether a level that is neither a puzzle, a split, a level file nor a folder was meant
    as a folder: it has a path separator, which no puzzle name has (a ``.json`` name is taken
    for a level file before this is asked)."""
    return any(sep and sep in level for sep in (os.sep, os.altsep))


def _level_names(family: str | Family = DEFAULT_FAMILY) -> list[str]:
    r"""Every puzzle name of a family, of any split (its ``"all"`` split if it has one), and
    its split names: what a level name may be.

    Raises:
        BenchmarkError: unknown family.
    """
    fam = _family(family)
    splits = list(fam.splits)
    names = fam.puzzle_names("all") if "all" in fam.splits else \
        [n for split in splits for n in fam.puzzle_names(split)]
    return list(dict.fromkeys([*names, *splits, *TEST_SPLIT]))


def _file_level(path: str) -> tuple[str, str]:
    """A level file's level name (its puzzle's) and source (its absolute path)."""
    return _read_level_file(path).name, str(Path(path).resolve())


def _add_level(out: dict[str, str], name: str, source: str) -> None:
    if out.setdefault(name, source) != source:
        raise BenchmarkError(f"two different levels are named {name!r}: {out[name]} and "
                             f"{source}; rename the puzzle in the file")


def resolve_levels(levels: str | Sequence[str] | None,
                   family: str | Family = DEFAULT_FAMILY) -> list[str]:
    r"""Validated level names (see :func:`level_sources`).

    Raises:
        BenchmarkError: an unknown level name, a bad file, or no levels.
    """
    return list(level_sources(levels, family))


def load_puzzle(source: str, family: str | Family = DEFAULT_FAMILY) -> Puzzle:
    r"""The puzzle of a level, from a puzzle name of the family or a puzzle file path.

    Raises:
        BenchmarkError: unknown family or level, or an unreadable or invalid file.
    """
    fam = _family(family)
    if is_level_file(source, fam):
        return fam.puzzle_from_spec(_read_level_file(source))
    try:
        return fam.load_puzzle(source)
    except UnknownPuzzleError as err:
        raise BenchmarkError(str(err)) from None


def published_auccess(family: str | Family = DEFAULT_FAMILY,
                      max_attempts: int | None = None) -> dict[str, dict[str, float]]:
    r"""Published per-level AUCCESS of a family by source (``{"humans": {...}, ...}``), at
    ``max_attempts`` (at most the family's own cap); empty for a family with none."""
    fam = _family(family)
    k = fam.max_attempts if max_attempts is None else max_attempts
    entry = PUBLISHED.get(fam.name)
    if entry is None or k > fam.max_attempts:
        return {}
    module, _, attr = entry.partition(":")
    return getattr(importlib.import_module(module), attr)(max_attempts=k)
