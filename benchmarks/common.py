r"""What the benchmarks share: level lists from the family, and the real-PHYRE outcome file.

Level lists come from the family (:func:`levels`), never written out here, so a family that
gains or renames a puzzle changes every benchmark alike.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

from puzzles.families import get_family

ROOT = Path(__file__).resolve().parents[1]
"""The repository's root."""
PHYRE_DEV_CSV = ROOT.parent / "shared" / "reference" / "phyre-outcomes" / "dev.csv"
"""The real PHYRE's outcomes of BALL-tier actions (``scripts/phyre/real_outcomes.py`` makes
more of the same columns)."""


def levels(names: str | None = "all", family: str = "vt") -> list[str]:
    r"""The levels a ``--levels`` option names: ``"all"`` (or None) is the family's test split
    in its order, anything else comma-separated names. An unknown name is a one-line error."""
    fam = get_family(family)
    if names is None or names == "all":
        return fam.puzzle_names()
    out = [n.strip() for n in names.split(",") if n.strip()]
    unknown = [n for n in out if not fam.has_puzzle(n)]
    if unknown:
        raise SystemExit(f"--levels: no level {', '.join(map(repr, unknown))} in family "
                         f"{family!r}")
    return out


def read_phyre_outcomes(path: Path = PHYRE_DEV_CSV) -> list[dict]:
    r"""The rows of a real-PHYRE outcome CSV, with ``status`` and ``n_frames`` as ints and
    ``end_objects`` decoded (None when empty)."""
    if not path.is_file():
        raise SystemExit(f"{path}: no such real-PHYRE outcome file (see docs/phyre.md)")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for row in rows:
        row["status"] = int(row["status"])
        row["n_frames"] = int(row["n_frames"] or 0)
        row["end_objects"] = json.loads(row["end_objects"]) if row["end_objects"] else None
    return rows
