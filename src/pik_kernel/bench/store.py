r"""The results file: JSON Lines, one record per run, appended safely and read leniently.

A record is one run's :meth:`Episode.to_dict` plus the runner's fields (``label``,
``agent_key``, ``config``, ``settings``, ``wall_time``, ``finished_at``, ``host``,
``platform``, ``format``).
:class:`Appender` writes each record as one line, flushed and fsynced, holding the file's lock;
:func:`read_results` skips unreadable lines (a truncated last line after a crash) with a
:class:`ResultsFileWarning`, reads ``.gz`` files (the archives in ``docs/results/``), and
gives records of earlier formats in today's (:func:`~pik_kernel.bench.migrate.migrate_record`);
``read_results(path, as_frame=True)`` (or :func:`results_frame` of records) gives a pandas
``DataFrame``, one row per run (pandas is the ``frame`` extra: ``pip install
'pik-kernel[frame]'``).

An attempt's action is read with :func:`attempt_action`, which accepts both record formats:
the generic ``"action": {...}`` and the older top-level ``tool``, ``x``, ``y``.
"""

from __future__ import annotations

import gzip
import json
import os
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from pik_kernel.auccess import run_scores
from pik_kernel.bench.errors import BenchmarkError, ResultsFileWarning
from pik_kernel.bench.levels import DEFAULT_MAX_ATTEMPTS
from pik_kernel.bench.migrate import migrate_record
from puzzles.families import DEFAULT_FAMILY

if TYPE_CHECKING:
    import pandas as pd

LEGACY_ACTION_FIELDS = ("tool", "x", "y")


def json_default(obj: Any) -> Any:
    r"""``json.dumps``'s ``default``: numpy scalars and arrays, paths and sets as plain data.

    Args:
        obj: a value JSON cannot encode.

    Returns:
        Its plain-data form (``repr`` for anything else).
    """
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (Path, set, frozenset)):
        return str(obj) if isinstance(obj, Path) else sorted(obj, key=repr)
    return repr(obj)


def record_key(record: Mapping[str, Any]) -> tuple[str, str, int]:
    r"""The identity of a result record: ``(label, puzzle, seed)``.

    Args:
        record: a result record (``label`` falls back to ``agent``).

    Returns:
        ``(label, puzzle, seed)``.

    Raises:
        KeyError: the record lacks ``agent``, ``puzzle`` or ``seed``.
    """
    return (str(record.get("label") or record["agent"]), str(record["puzzle"]),
            int(record["seed"]))


def _parse_lines(data: bytes, source: str) -> list[dict]:
    records: list[dict] = []
    lines = data.split(b"\n")
    complete = data.endswith(b"\n")
    for i, raw in enumerate(lines, 1):
        if not raw.strip():
            continue
        last = i == len(lines) and not complete
        try:
            rec = json.loads(raw)
            if not isinstance(rec, dict):
                raise ValueError("not a JSON object")
            record_key(rec)
        except (ValueError, KeyError, TypeError) as err:
            what = ("truncated last line (a run cut short while being written; it will be run "
                    "again)" if last else f"unreadable line ({err})")
            warnings.warn(f"{source}:{i}: {what}; ignored", ResultsFileWarning, stacklevel=3)
            continue
        records.append(migrate_record(rec))
    return records


def read_results(paths: str | Path | Iterable[str | Path],
                 as_frame: bool = False) -> list[dict] | pd.DataFrame:
    r"""Result records from one or more JSON Lines files.

    Unreadable lines (a truncated last line after a crash, say) are skipped with a
    :class:`ResultsFileWarning`. Files ending in ``.gz`` are read gzip-compressed (the archived
    results in ``docs/results/``). A record of an earlier format is given in today's
    (:func:`~pik_kernel.bench.migrate.migrate_record`: its ``config`` and ``settings`` in
    today's sections and names), so that it replays from its ``settings``.

    Args:
        paths: a file or several.
        as_frame: return a pandas ``DataFrame``, one row per run (:func:`results_frame`),
            instead of the records; needs pandas (``pip install 'pik-kernel[frame]'``).

    Returns:
        The records in file order (duplicates are kept; :func:`summarise` drops them), or
        their frame.

    Raises:
        FileNotFoundError: a file does not exist.
        ImportError: ``as_frame=True`` without pandas installed.
    """
    if as_frame:
        _pandas()  # before reading: a missing extra is said at once
    if isinstance(paths, (str, Path)):
        paths = [paths]
    out: list[dict] = []
    for p in paths:
        p = Path(p)
        data = p.read_bytes()
        out += _parse_lines(gzip.decompress(data) if p.suffix == ".gz" else data, str(p))
    return results_frame(out) if as_frame else out


FRAME_COLUMNS = ("label", "agent", "family", "puzzle", "seed", "solved", "attempts_to_solve",
                 "attempts", "max_attempts", "auccess", "decision_time", "wall_time",
                 "finished_at", "host", "puzzle_file")
"""The columns of :func:`results_frame`, in order."""


def _pandas():
    try:
        import pandas
    except ImportError:
        raise ImportError("results as a DataFrame need pandas: pip install 'pik-kernel[frame]'"
                          ) from None
    return pandas


def attempts_to_solve(record: Mapping[str, Any]) -> int | None:
    r"""The attempt (1-based) at which a record's run solved, ``None`` if it did not: the
    record's ``attempts_to_solve``, or for records without it the first solved attempt."""
    if "attempts_to_solve" in record:
        return record["attempts_to_solve"]
    for i, a in enumerate(record.get("attempts", []), 1):
        if a.get("solved"):
            return i
    return None


def _frame_row(record: Mapping[str, Any]) -> dict[str, Any]:
    attempts = record.get("attempts") or []
    max_attempts = int(record.get("max_attempts") or DEFAULT_MAX_ATTEMPTS)
    solved_at = attempts_to_solve(record)
    return {
        "label": str(record.get("label") or record["agent"]),
        "agent": record.get("agent"),
        "family": record.get("family", DEFAULT_FAMILY),
        "puzzle": str(record["puzzle"]),
        "seed": int(record["seed"]),
        "solved": bool(record.get("solved", solved_at is not None)),
        "attempts_to_solve": solved_at,
        "attempts": len(attempts),
        "max_attempts": max_attempts,
        "auccess": float(run_scores([solved_at], max_attempts)[0]),
        "decision_time": float(sum(a.get("decision_time") or 0.0 for a in attempts)),
        "wall_time": record.get("wall_time"),
        "finished_at": record.get("finished_at"),
        "host": record.get("host"),
        "puzzle_file": record.get("puzzle_file"),
    }


def results_frame(records: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    r"""Result records as a pandas ``DataFrame``, one row per run, in the records' order.

    The columns (:data:`FRAME_COLUMNS`): ``label`` (the run's agent label, else its agent),
    ``agent``, ``family`` (``"vt"`` when the record names none), ``puzzle``, ``seed``,
    ``solved``, ``attempts_to_solve`` (nullable ``Int64``: ``<NA>`` when unsolved),
    ``attempts`` (the real attempts made), ``max_attempts``, ``auccess`` (the run's share of
    AUCCESS, :func:`pik_kernel.auccess.run_scores`: its mean over a level's runs is the
    level's AUCCESS), ``decision_time`` (seconds, summed over the attempts), ``wall_time``
    (seconds), ``finished_at`` (UTC timestamps), ``host`` and ``puzzle_file`` (a level read
    from a file, else missing). Duplicates are kept
    (``frame.drop_duplicates(["label", "puzzle", "seed"])`` drops them as :func:`summarise`
    does); the full records stay available from :func:`read_results`.

    Args:
        records: result records (:func:`read_results`, or what ``run_benchmark`` returns).

    Returns:
        The frame (no rows but the columns for no records).

    Raises:
        ImportError: pandas is not installed (``pip install 'pik-kernel[frame]'``).
        KeyError: a record lacks ``agent``, ``puzzle`` or ``seed``.

    Example:
        >>> frame = read_results("docs/results/vt-causal-pik.jsonl.gz", as_frame=True)
        >>> frame.groupby("puzzle").auccess.mean()      # AUCCESS per level  # doctest: +SKIP
    """
    pd = _pandas()
    frame = pd.DataFrame([_frame_row(r) for r in records], columns=list(FRAME_COLUMNS))
    return frame.astype({"seed": "int64", "solved": "bool", "attempts_to_solve": "Int64",
                         "attempts": "int64", "max_attempts": "int64", "auccess": "float64",
                         "decision_time": "float64", "wall_time": "float64"}).assign(
        finished_at=pd.to_datetime(frame["finished_at"], utc=True, format="ISO8601"))


def repair_tail(path: Path, quiet: bool = False) -> None:
    r"""Make ``path`` end with a newline before appending: cut a truncated last line off.

    A last line that is a complete record lacking its newline gets the newline.

    Args:
        path: a results file (nothing happens if it is missing or empty).
        quiet: do not warn of the removed line.
    """
    if not path.exists() or path.stat().st_size == 0:
        return
    data = path.read_bytes()
    if data.endswith(b"\n"):
        return
    cut = data.rfind(b"\n") + 1
    tail = data[cut:]
    try:
        json.loads(tail)
    except ValueError:
        if not quiet:
            warnings.warn(f"{path}: truncated last line ({len(tail)} bytes) removed; that run "
                          "will be run again", ResultsFileWarning, stacklevel=3)
        with path.open("r+b") as f:
            f.truncate(cut)
            f.flush()
            os.fsync(f.fileno())
        return
    with path.open("ab") as f:  # a complete record lacking its newline
        f.write(b"\n")
        f.flush()
        os.fsync(f.fileno())


class Appender:
    r"""Append records to a JSON Lines file, each flushed and fsynced at once.

    The file is locked (``flock``, where available) while open, so two benchmarks cannot write
    to it at once.

    Args:
        path: the results file (created with its folder if missing).

    Raises:
        BenchmarkError: another process holds the file's lock.
    """

    def __init__(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self._f = path.open("a", encoding="utf-8")
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX: no lock
            return
        try:
            fcntl.flock(self._f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._f.close()
            raise BenchmarkError(f"{path} is being written by another benchmark (it holds the "
                                 "file's lock); wait for it to end or use another --out") from None

    def repair(self) -> None:
        r"""Cut a truncated last line off before the first append."""
        repair_tail(self.path, quiet=True)  # read_results has warned

    def write(self, record: Mapping[str, Any]) -> None:
        r"""Append ``record`` as one JSON line, flushed and fsynced."""
        self._f.write(json.dumps(record, default=json_default, separators=(",", ":")) + "\n")
        self._f.flush()
        os.fsync(self._f.fileno())

    def close(self) -> None:
        r"""Close the file (and release its lock)."""
        self._f.close()


def attempt_action(attempt: Mapping[str, Any]) -> dict[str, Any]:
    r"""The action of one attempt of a record, in either record format.

    Args:
        attempt: an element of a record's ``attempts``: either with ``"action": {...}`` (e.g.
            ``{"tool": "obj1", "x": 98.2, "y": 548.7}``) or, as in the older records of the
            archives, with top-level ``tool``, ``x`` and ``y``.

    Returns:
        The action as a new dict (``{"tool": ..., "x": ..., "y": ...}`` for Virtual Tools).

    Raises:
        KeyError: the attempt holds no action.
    """
    action = attempt.get("action")
    if isinstance(action, Mapping):
        return dict(action)
    missing = [k for k in LEGACY_ACTION_FIELDS if k not in attempt]
    if action is not None or missing:
        raise KeyError(f"attempt holds no action (neither 'action' nor {', '.join(missing)}): "
                       f"{dict(attempt)!r}")
    return {k: attempt[k] for k in LEGACY_ACTION_FIELDS}
