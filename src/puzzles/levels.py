r"""Level files in either format, told apart by their keys.

A level file is a JSON file in the project's format (:mod:`puzzles.spec`, what
:func:`~puzzles.spec.save_spec` writes and what the library stores) or in the original Virtual
Tools format (:mod:`puzzles.families.vt.format`, what :func:`~puzzles.families.vt.format.
write_vt_level` writes). :func:`load_level` reads either, telling them apart
(:func:`level_format`); the `puzzles` and `pik-bench` commands read level files through it.
:func:`load_spec` reads the project's format only.

Example::

    from puzzles import level_files, load_level

    spec = load_level("my_levels/ramp.json")
    specs = [load_level(p) for p in level_files("my_levels")]  # every .json in the folder
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from puzzles.families.vt.format import from_vt_dict, is_vt_level
from puzzles.spec import PuzzleFormatError, PuzzleSpec, parse_spec, read_json

__all__ = ["PROJECT_FORMAT", "VT_FORMAT", "level_files", "level_format", "load_level",
           "load_spec", "one_line"]

PROJECT_FORMAT = "the project's format"
VT_FORMAT = "the Virtual Tools format"


def level_format(data: Any) -> str:
    r"""The format a level file's JSON is in: :data:`VT_FORMAT` or :data:`PROJECT_FORMAT`."""
    return VT_FORMAT if is_vt_level(data) else PROJECT_FORMAT


def one_line(err: PuzzleFormatError) -> str:
    r"""A format error as one line: its field errors joined by ``;``."""
    first, *rest = str(err).splitlines()
    return " ".join([first, "; ".join(r.strip() for r in rest)]).strip()


def load_level(path: str | Path, name: str | None = None) -> PuzzleSpec:
    r"""The puzzle in a level file of either format.

    Args:
        path: the file.
        name: the puzzle's name (default: the file's own ``name`` in the project's format, the
            file's name without ``.json`` for a Virtual Tools level, whose format has none).

    Returns:
        The spec; its ``physics`` is the file's (project format, may be ``None``) or Virtual
        Tools' (a Virtual Tools level).

    Raises:
        PuzzleFormatError: no such file, not JSON, or not a valid puzzle in the format it was
            read as; one line naming the file, that format and the fields.
    """
    path = Path(path)
    data = read_json(path)
    fmt = level_format(data)
    source = f"{path} (read as {fmt})"
    try:
        if fmt == VT_FORMAT:
            return from_vt_dict(data, name or path.stem, source=source)
        spec = parse_spec(data, source=source)
    except PuzzleFormatError as err:
        raise PuzzleFormatError(one_line(err)) from None
    return spec if name is None else spec.model_copy(update={"name": name})


def load_spec(path: str | Path) -> PuzzleSpec:
    r"""The puzzle in a file of the project's format (:func:`~puzzles.spec.parse_spec`).

    Raises:
        PuzzleFormatError: no such file, not JSON, a Virtual Tools level (said so, rather than
            its keys listed as unknown fields: :func:`load_level` reads either format), or not
            a valid puzzle (naming the file and the fields).
    """
    data = read_json(path)
    if is_vt_level(data):
        raise PuzzleFormatError(f"{path}: this is a Virtual Tools level; use "
                                "load_vt_level/load_level")
    return parse_spec(data, source=str(path))


def level_files(path: str | Path) -> list[Path]:
    r"""The level files a path stands for: the file itself, or a folder's ``.json`` files (not
    its subfolders') in name order.

    Raises:
        PuzzleFormatError: no such file or folder, or a folder without ``.json`` files.
    """
    path = Path(path)
    if path.is_dir():
        files = sorted(p for p in path.glob("*.json") if p.is_file())
        if not files:
            raise PuzzleFormatError(f"{path}: a folder without level files (*.json)")
        return files
    if not path.exists():
        raise PuzzleFormatError(f"{path}: no such file or folder")
    return [path]
