r"""Output paths of the command lines, checked before any work starts.

Both command lines (``puzzles`` and ``pik-bench``) check every file or folder they will write
with :func:`check_output_file` or :func:`check_output_folder` before they simulate anything, so
that a path that cannot be written costs one line of error and no work. The rule, the same for
every output of both: folders missing on the way to an output are made when the output is
written (as ``mkdir -p`` would; the default ``results/`` folder of ``pik-bench`` is one); a path
is refused when it is an existing folder where a file is wanted (or a file where a folder is
wanted), when it lies under a file, or when the folder that would hold it cannot be written.

Example::

    from puzzles.paths import OutputPathError, check_output_file

    try:
        check_output_file("plots/basic.png", option="--output")
    except OutputPathError as err:
        print(f"Error: {err}")   # e.g. "--output notes.txt/basic.png: notes.txt is a file, ..."
"""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path

__all__ = ["OutputPathError", "check_output_file", "check_output_folder"]


class OutputPathError(ValueError):
    r"""An output path that cannot be written; the message is one line naming the path."""


def _label(path: Path, option: str | None) -> str:
    return f"{option} {path}" if option else str(path)


def _nearest_existing(folder: Path) -> Path:
    r"""``folder`` or its nearest ancestor that exists (a broken symbolic link counts as
    existing: nothing can be made through it)."""
    while not os.path.lexists(folder) and folder.parent != folder:
        folder = folder.parent
    return folder


def _check_folder_writable(folder: Path, label: str) -> None:
    r"""Raise unless ``folder`` exists as a folder, or can be made under its nearest existing
    ancestor, and a file can be created there (tried: permission bits do not tell for root,
    read-only mounts or ``/proc``)."""
    existing = _nearest_existing(folder)
    if not existing.is_dir():
        raise OutputPathError(f"{label}: {existing} is a file, not a folder")
    try:
        handle, probe = tempfile.mkstemp(dir=existing, prefix=".write-check-")
    except OSError as err:
        # creating a file in an existing folder fails with "no such file" where the file
        # system takes no new files (/proc, /sys): say so
        reason = "it takes no new files" if err.errno == errno.ENOENT else err.strerror
        raise OutputPathError(f"{label}: cannot write in {existing} ({reason})") from None
    os.close(handle)
    os.unlink(probe)


def check_output_file(path: str | os.PathLike, option: str | None = None) -> Path:
    r"""Check that a file can be written at ``path``, before any work; nothing is created.

    Missing folders on the way are allowed (the writer makes them). An existing file must be
    writable; it is opened for appending nothing, so it is left as it was.

    Args:
        path: the file to be written.
        option: the command-line option that gave it (e.g. ``"--out"``), named in the error.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.

    Raises:
        OutputPathError: ``path`` is a folder, lies under a file, or cannot be written (one
            line naming it and the reason).
    """
    path = Path(path)
    label = _label(path, option)
    if path.is_dir():
        raise OutputPathError(f"{label}: is a folder, not a file")
    if path.exists():
        try:
            with open(path, "ab"):  # appending nothing: an existing file is left as it was
                pass
        except OSError as err:
            raise OutputPathError(f"{label}: cannot write it ({err.strerror})") from None
        return path
    _check_folder_writable(path.parent, label)
    return path


def check_output_folder(path: str | os.PathLike, option: str | None = None) -> Path:
    r"""Check that files can be written into the folder ``path``, before any work; nothing is
    created (a missing folder is made by the writer).

    Args:
        path: the folder to write into.
        option: the command-line option that gave it (e.g. ``"--plots"``), named in the error.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.

    Raises:
        OutputPathError: ``path`` is a file, lies under a file, or cannot be written in.
    """
    path = Path(path)
    label = _label(path, option)
    if os.path.lexists(path) and not path.is_dir():
        raise OutputPathError(f"{label}: is a file, not a folder")
    _check_folder_writable(path, label)
    return path
