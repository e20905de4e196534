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

    from pik_kernel.bench.levels import level_sources, load_level

    sources = level_sources("Basic,my_levels/ramp.json")
    # {"Basic": "Basic", "Ramp": "/home/me/my_levels/ramp.json"}: Ramp is the file's puzzle
    puzzle = load_level(sources["Ramp"])
    level_sources("my_levels")  # every level file in the folder
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from pik_kernel.bench.errors import BenchmarkError

if TYPE_CHECKING:
    from puzzles.families import Family
    from puzzles.puzzle import Puzzle
    from puzzles.spec import PuzzleSpec

DEFAULT_FAMILY = "vt"
PUBLISHED = {"vt": "pik_kernel.auccess:reference_auccess"}
"""Where each family's published per-level AUCCESS comes from (``f(max_attempts=K)``)."""
DEFAULT_MAX_ATTEMPTS = 10  # Virtual Tools' K, the default family's
TEST_SPLIT = ("original", "all")  # level names meaning "the family's test split"


def get_family(family: str | Family = DEFAULT_FAMILY) -> Family:
    r"""The family registered as ``family``, or the object a ``"module:attribute"`` names.

    Raises:
        BenchmarkError: unknown family, or one that cannot be imported.
    """
    from puzzles.families import get_family as registered

    try:
        return registered(family)
    except ValueError as err:
        raise BenchmarkError(str(err)) from None


def family_max_attempts(family: str | Family = DEFAULT_FAMILY) -> int:
    r"""The attempt cap ``K`` of a family (10 for Virtual Tools).

    Raises:
        BenchmarkError: unknown family.
    """
    return get_family(family).max_attempts


def level_order(family: str | Family = DEFAULT_FAMILY) -> list[str]:
    r"""The family's test levels in their canonical order (the 20 original Virtual Tools levels).

    Raises:
        BenchmarkError: unknown family.
    """
    return get_family(family).puzzle_names()


def has_level(name: str, family: str | Family = DEFAULT_FAMILY) -> bool:
    r"""Whether ``name`` is a puzzle of the family (any split).

    Raises:
        BenchmarkError: unknown family.
    """
    return get_family(family).has_puzzle(name)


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
        then the puzzle's name in the file). :func:`load_level` takes the source.

    Raises:
        BenchmarkError: an unknown family or level name, an unreadable or invalid file, two
            different levels of the same name, or no levels.
    """
    fam = get_family(family)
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
        else:
            raise BenchmarkError(
                f"unknown level {lvl!r} of family {fam.name!r}; its test levels are: "
                f"{', '.join(fam.puzzle_names())} (splits: {', '.join(fam.splits)}); or give "
                "a level file or a folder of them")
    if not out:
        raise BenchmarkError("no levels given")
    return out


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


def load_level(source: str, family: str | Family = DEFAULT_FAMILY) -> Puzzle:
    r"""The puzzle of a level, from a puzzle name of the family or a puzzle file path.

    Raises:
        BenchmarkError: unknown family or level, or an unreadable or invalid file.
    """
    from puzzles.families import UnknownPuzzleError

    fam = get_family(family)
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
    fam = get_family(family)
    k = fam.max_attempts if max_attempts is None else max_attempts
    entry = PUBLISHED.get(fam.name)
    if entry is None or k > fam.max_attempts:
        return {}
    module, _, attr = entry.partition(":")
    return getattr(importlib.import_module(module), attr)(max_attempts=k)
