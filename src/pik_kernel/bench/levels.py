r"""Levels of a puzzle family: their names, their order, the attempt cap, loading them.

Everything the benchmark knows about a puzzle family goes through this module, so that the
family's own code is called in one place only. A level is a library name (``"Basic"``, a
variation such as ``"Basic_Basic_0"``) or a path to a puzzle file: a ``.json`` in the project's
format or a Virtual Tools level file (the format is recognised by :func:`puzzles.cli.load_any`).
A file's level is named by the puzzle in it, and is loaded from the file.

Example::

    from pik_kernel.bench.levels import level_sources, load_level

    sources = level_sources("Basic,my_levels/ramp.json")
    # {"Basic": "Basic", "Ramp": "/home/me/my_levels/ramp.json"}: Ramp is the file's puzzle
    puzzle = load_level(sources["Ramp"])
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from pik_kernel.auccess import VT_MAX_ATTEMPTS
from pik_kernel.bench.errors import BenchmarkError

if TYPE_CHECKING:
    from puzzles.puzzle import Puzzle
    from puzzles.spec import PuzzleSpec

FAMILIES = ("vt",)
DEFAULT_FAMILY = "vt"
DEFAULT_MAX_ATTEMPTS = VT_MAX_ATTEMPTS
TEST_SPLIT = ("original", "all")  # level names meaning "the family's test split"


def _check_family(family: str) -> None:
    if family not in FAMILIES:
        raise BenchmarkError(f"unknown puzzle family {family!r}; families are: "
                             f"{', '.join(FAMILIES)}")


def family_max_attempts(family: str = DEFAULT_FAMILY) -> int:
    r"""The attempt cap ``K`` of a family's published results (10 for Virtual Tools).

    Args:
        family: the puzzle family.

    Returns:
        ``K``.

    Raises:
        BenchmarkError: unknown family.
    """
    _check_family(family)
    return VT_MAX_ATTEMPTS


def level_order(family: str = DEFAULT_FAMILY) -> list[str]:
    r"""The family's test levels in their canonical order (the 20 original Virtual Tools levels).

    Args:
        family: the puzzle family.

    Returns:
        Level names.

    Raises:
        BenchmarkError: unknown family.
    """
    _check_family(family)
    from puzzles.families.vt.library import ORIGINAL_LEVELS

    return list(ORIGINAL_LEVELS)


def has_level(name: str, family: str = DEFAULT_FAMILY) -> bool:
    r"""Whether ``name`` is a level of the family's library (original levels and variations).

    Args:
        name: a level name.
        family: the puzzle family.

    Returns:
        True if the library holds it.

    Raises:
        BenchmarkError: unknown family.
    """
    _check_family(family)
    from puzzles.families.vt.library import load_puzzle_spec

    try:
        load_puzzle_spec(name)
    except KeyError:
        return False
    return True


def is_level_file(level: str, family: str = DEFAULT_FAMILY) -> bool:
    r"""Whether ``level`` names a puzzle file rather than a library level.

    A name ending in ``.json`` is a file; so is an existing file whose name is not a library
    level (a library name wins over a file of the same name in the working folder).

    Args:
        level: a ``--levels`` entry.
        family: the puzzle family.

    Returns:
        True for a file path.
    """
    path = Path(level)
    return path.suffix.lower() == ".json" or (path.is_file() and not has_level(level, family))


def _read_level_file(path: str) -> PuzzleSpec:
    from puzzles.cli import CliError, load_any

    try:
        return load_any(path)
    except CliError as err:
        raise BenchmarkError(f"cannot read level file {path!r}: {err}") from None


def level_sources(levels: str | Sequence[str] | None,
                  family: str = DEFAULT_FAMILY) -> dict[str, str]:
    r"""Validated levels, each with where to load it from.

    Args:
        levels: library names and puzzle file paths, a comma-separated string of them, or
            ``None``; ``"original"`` and ``"all"`` (and ``None``) stand for the family's test
            levels (:func:`level_order`).
        family: the puzzle family.

    Returns:
        ``{level name: source}`` in the order given, duplicates dropped; the source is the name
        itself for a library level, the absolute path for a file (the level's name is then the
        puzzle's name in the file). :func:`load_level` takes the source.

    Raises:
        BenchmarkError: an unknown level name, an unreadable or invalid file, two different
            levels of the same name, or no levels.
    """
    if levels is None:
        return {lvl: lvl for lvl in level_order(family)}
    if isinstance(levels, str):
        levels = [s.strip() for s in levels.split(",") if s.strip()]
    out: dict[str, str] = {}
    for lvl in levels:
        if lvl in TEST_SPLIT:
            for x in level_order(family):
                out.setdefault(x, x)
            continue
        if is_level_file(lvl, family):
            name, source = _read_level_file(lvl).name, str(Path(lvl).resolve())
        elif has_level(lvl, family):
            name = source = lvl
        else:
            raise BenchmarkError(
                f"unknown level {lvl!r}; original levels are: {', '.join(level_order(family))} "
                "(see `puzzles list --set variations` for the variations)")
        if out.setdefault(name, source) != source:
            raise BenchmarkError(f"two different levels are named {name!r}: {out[name]} and "
                                 f"{source}; rename the puzzle in the file")
    if not out:
        raise BenchmarkError("no levels given")
    return out


def resolve_levels(levels: str | Sequence[str] | None,
                   family: str = DEFAULT_FAMILY) -> list[str]:
    r"""Validated level names (see :func:`level_sources`).

    Args:
        levels: names and puzzle file paths, a comma-separated string, or ``None`` (``"original"``,
            ``"all"``) for the family's test levels.
        family: the puzzle family.

    Returns:
        The level names, in the order given (a file's level is named by its puzzle).

    Raises:
        BenchmarkError: an unknown level name, a bad file, or no levels.
    """
    return list(level_sources(levels, family))


def load_level(source: str, family: str = DEFAULT_FAMILY) -> Puzzle:
    r"""The puzzle of a level, from a library name or a puzzle file path.

    Args:
        source: a value of :func:`level_sources` (or any library name or file path).
        family: the puzzle family.

    Returns:
        A :class:`~puzzles.rollout.Puzzle`.

    Raises:
        BenchmarkError: unknown level, or an unreadable or invalid file.
    """
    from puzzles.puzzle import Puzzle

    _check_family(family)
    if is_level_file(source, family):
        return Puzzle(_read_level_file(source))
    from puzzles.families.vt.library import load_puzzle

    try:
        return load_puzzle(source)
    except KeyError as err:
        raise BenchmarkError(f"unknown level {source!r}") from err
