r"""The published Virtual Tools runs (Allen, Smith & Tenenbaum, 2020): humans, SSUP and DQN.

:func:`backbone_first_solves` reads the CSVs of ``virtual-tools-backbone`` (MIT, Copyright (c)
2022 kasmith) into each run's first solving attempt, and :func:`write_reference_solves` writes
their first-solve counts per level, the CSV shipped with the package
(``pik_kernel/data/vt_reference_solves.csv``; see the data README). :func:`reference_counts`,
:func:`reference_attempts`, :func:`reference_auccess` and :func:`reference_curves` load that CSV
and score it with :mod:`pik_kernel.auccess`.
"""

from __future__ import annotations

import csv
from collections import defaultdict
from collections.abc import Mapping, Sequence
from functools import lru_cache
from pathlib import Path

import numpy as np

from pik_kernel.auccess import VT_MAX_ATTEMPTS, auccess, success_curve
from puzzles.families.vt.library import ORIGINAL_LEVELS

__all__ = ["REFERENCE_SOLVES", "REFERENCE_SOURCES", "backbone_first_solves",
           "counts_to_attempts", "reference_attempts", "reference_auccess", "reference_counts",
           "reference_curves", "write_reference_solves"]

REFERENCE_SOLVES = Path(__file__).parent / "data" / "vt_reference_solves.csv"
REFERENCE_SOURCES = ("humans", "ssup", "dqn")

# The humans' and DQN's CSVs swap the labels Launch_A and Launch_B relative to the level files
# (virtual-tools-backbone SOURCE.md); ssup_full.csv is labelled like the level files.
_LAUNCH_SWAP = {"Launch_A": "Launch_B", "Launch_B": "Launch_A"}
_BACKBONE_FILES = {
    "humans": ("humans/FullGameSuccessData.csv", True),
    "ssup": ("models/ssup_full.csv", False),
    "dqn": ("models/altmod_dqn.csv", True),
}


def counts_to_attempts(counts: Sequence[int], unsolved: int) -> list[int | None]:
    r"""Expand first-solve counts (``counts[k-1]`` runs solved at attempt ``k``) into a run list.

    Args:
        counts: runs solved at attempt 1, 2, ...
        unsolved: runs not solved within ``len(counts)`` attempts.

    Returns:
        One entry per run: the solving attempt, or ``None``.
    """
    out: list[int | None] = []
    for k, c in enumerate(counts, 1):
        out += [k] * int(c)
    return out + [None] * int(unsolved)


def backbone_first_solves(trials_data: str | Path, source: str,
                          max_attempts: int = VT_MAX_ATTEMPTS) -> dict[str, list[int | None]]:
    r"""Per level, each run's first solving attempt, from the virtual-tools-backbone CSVs.

    Reads ``<trials_data>/original_levels/{humans,models}/``. Levels are keyed to the level files:
    the humans' and DQN's ``Launch_A``/``Launch_B`` labels are swapped back. A human's run is one
    participant on one level (the practice level ``FridgeMagnet`` is left out); a model run is one
    ``(Trial, Idx)`` sequence, a new run starting wherever ``AttemptNum`` returns to 0 (the DQN
    file reuses a few ``Idx`` values for two runs). A run whose last placement is its 11th is
    unsolved, as the data README says.

    Args:
        trials_data: the ``virtualtools/trials_data`` folder.
        source: ``"humans"``, ``"ssup"`` or ``"dqn"``.
        max_attempts: attempts beyond this count as unsolved (``None``).

    Returns:
        Level name -> list of attempts to solve (``None`` = unsolved), in file order.
    """
    if source not in _BACKBONE_FILES:
        raise ValueError(f"unknown source {source!r}; sources are {sorted(_BACKBONE_FILES)}")
    rel, swapped = _BACKBONE_FILES[source]
    path = Path(trials_data) / "original_levels" / rel
    levels = set(ORIGINAL_LEVELS)
    per: dict[str, list[int | None]] = defaultdict(list)

    def key(trial: str) -> str:
        return _LAUNCH_SWAP.get(trial, trial) if swapped else trial

    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    if source == "humans":
        first: dict[tuple[str, str], int | None] = {}
        for r in rows:
            if r["Trial"] not in levels:
                continue
            k = (r["ID"], r["Trial"])
            first.setdefault(k, None)
            if r["SuccessPlace"].strip() == "True":
                a = int(float(r["AttemptNum"])) + 1
                if first[k] is None or a < first[k]:
                    first[k] = a
        for (_, trial), a in first.items():
            per[key(trial)].append(a if a is not None and a <= max_attempts else None)
    else:
        runs: dict[tuple[str, int], list[int]] = defaultdict(list)
        for r in rows:
            if r["Trial"] not in levels:
                continue
            k = (r["Trial"], int(float(r["Idx"])))
            total = int(float(r["TotalAttempts"]))
            if float(r["AttemptNum"]) == 0 or not runs[k]:
                runs[k].append(total)
        for (trial, _), totals in runs.items():
            for t in totals:
                solved = t <= 10  # 11 placements = unsolved (data README)
                per[key(trial)].append(t if solved and t <= max_attempts else None)
    return {lvl: per[lvl] for lvl in ORIGINAL_LEVELS if lvl in per}


def write_reference_solves(trials_data: str | Path, out: str | Path = REFERENCE_SOLVES) -> Path:
    r"""Write the first-solve counts of humans, SSUP and DQN per level (the packaged CSV).

    Columns: ``source, puzzle, n_runs, solved_1 .. solved_10, unsolved``.

    Args:
        trials_data: the backbone's ``virtualtools/trials_data`` folder.
        out: CSV path to write.

    Returns:
        The path written.
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    k_max = VT_MAX_ATTEMPTS
    with out.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["source", "puzzle", "n_runs", *[f"solved_{k}" for k in range(1, k_max + 1)],
                    "unsolved"])
        for source in REFERENCE_SOURCES:
            for level, runs in backbone_first_solves(trials_data, source, k_max).items():
                counts = [sum(1 for a in runs if a == k) for k in range(1, k_max + 1)]
                w.writerow([source, level, len(runs), *counts, len(runs) - sum(counts)])
    return out


@lru_cache(maxsize=4)
def _read_counts(path: str) -> dict[str, dict[str, tuple[tuple[int, ...], int]]]:
    out: dict[str, dict[str, tuple[tuple[int, ...], int]]] = defaultdict(dict)
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            ks = sorted(int(c.split("_")[1]) for c in r if c.startswith("solved_"))
            counts = tuple(int(r[f"solved_{k}"]) for k in ks)
            out[r["source"]][r["puzzle"]] = (counts, int(r["unsolved"]))
    return dict(out)


def reference_counts(path: str | Path = REFERENCE_SOLVES
                     ) -> Mapping[str, Mapping[str, tuple[tuple[int, ...], int]]]:
    r"""The packaged first-solve counts of the published Virtual Tools data.

    Args:
        path: the counts CSV (default: the one shipped in ``pik_kernel/data``).

    Returns:
        ``{source: {level: (counts solved at attempt 1..10, unsolved)}}`` for sources
        ``"humans"``, ``"ssup"`` and ``"dqn"``.
    """
    return _read_counts(str(path))


def reference_attempts(source: str, path: str | Path = REFERENCE_SOLVES
                       ) -> dict[str, list[int | None]]:
    r"""Per level, the published runs of ``source`` as attempts to solve (``None`` = unsolved)."""
    counts = reference_counts(path)
    if source not in counts:
        raise KeyError(f"no reference source {source!r}; sources are {sorted(counts)}")
    return {lvl: counts_to_attempts(c, u) for lvl, (c, u) in counts[source].items()}


def reference_auccess(source: str | None = None, max_attempts: int = VT_MAX_ATTEMPTS,
                      path: str | Path = REFERENCE_SOLVES
                      ) -> dict[str, dict[str, float]] | dict[str, float]:
    r"""Per-level AUCCESS of the published humans, SSUP and DQN runs.

    Args:
        source: one of ``"humans"``, ``"ssup"``, ``"dqn"``; ``None`` for all of them.
        max_attempts: ``K`` (at most 10: the counts stop there).
        path: the counts CSV.

    Returns:
        ``{level: AUCCESS}`` for one source, else ``{source: {level: AUCCESS}}``.
    """
    sources = [source] if source is not None else sorted(reference_counts(path))
    out = {s: {lvl: auccess(a, max_attempts) for lvl, a in reference_attempts(s, path).items()}
           for s in sources}
    return out[source] if source is not None else out


def reference_curves(source: str, max_attempts: int = VT_MAX_ATTEMPTS,
                     path: str | Path = REFERENCE_SOLVES) -> dict[str, np.ndarray]:
    r"""Per-level success curves ``s_1..s_K`` of a published source (see :func:`success_curve`)."""
    return {lvl: success_curve(a, max_attempts)
            for lvl, a in reference_attempts(source, path).items()}
