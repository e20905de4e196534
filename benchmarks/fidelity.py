"""Fidelity of our engine against outcomes of the reference Virtual Tools engine.

Reads ``vt-outcomes/dev.csv`` and ``variations.csv`` (reference placements and outcomes), runs
them on the library's puzzles (the original levels and the variations our builder made from the
reference templates) and prints, per level, agreement on legality, on success, and on success
time (within 0.3 s and exactly), plus target end positions within 1 px.

    python -m benchmarks.fidelity [--reference ../shared/reference] [--markdown docs/fidelity.md]
"""

from __future__ import annotations

import argparse
import csv
import sys
from collections import defaultdict
from pathlib import Path

from joblib import Parallel, delayed

from puzzles.families.vt.library import load_puzzle, reference_dir


def check_rows(ref: Path, table: str, level: str, rows: list[dict]) -> list[dict]:
    puzzle = load_puzzle(level)  # the library's copy: our format, our variation builder
    out = []
    for row in rows:
        r = puzzle.run((row["tool"], float(row["x"]), float(row["y"])))
        legal = int(row["legal"]) == 1
        base = row.get("base_level", level)
        res = {"level": level, "base": base, "table": table, "legal_ok": r.legal == legal}
        if legal and r.legal:
            ref_success = int(row["success"]) == 1
            res["success_ok"] = r.solved == ref_success
            if ref_success and r.solved:
                dt = abs(round(r.time, 1) - float(row["success_time"]))
                res["time_ok"] = dt <= 0.3 + 1e-9
                res["time_exact"] = dt < 1e-9
            tx, ty = r.track(row["target_obj"])[-1]
            res["pos_ok"] = (
                abs(tx - float(row["target_x"])) <= 1 and abs(ty - float(row["target_y"])) <= 1
            )
        out.append(res)
    return out


def evaluate(ref: Path, n_jobs: int = -1) -> list[dict]:
    jobs = []
    for table in ("dev", "variations"):
        groups: dict[str, list[dict]] = defaultdict(list)
        with open(ref / "vt-outcomes" / f"{table}.csv") as f:
            for row in csv.DictReader(f):
                groups[row["level"]].append(row)
        jobs += [(table, level, rows) for level, rows in groups.items()]
    results = Parallel(n_jobs=n_jobs)(delayed(check_rows)(ref, t, lv, rows) for t, lv, rows in jobs)
    return [r for chunk in results for r in chunk]


def rate(rows: list[dict], key: str) -> tuple[int, int]:
    vals = [r[key] for r in rows if key in r]
    return sum(vals), len(vals)


def summarise(results: list[dict], by: str) -> list[tuple[str, dict]]:
    groups: dict[str, list[dict]] = defaultdict(list)
    for r in results:
        groups[r[by]].append(r)
    groups["ALL"] = results
    keys = ("legal_ok", "success_ok", "time_ok", "time_exact", "pos_ok")
    return [(g, {k: rate(rows, k) for k in keys}) for g, rows in groups.items()]


def table(summary: list[tuple[str, dict]], title: str) -> str:
    head = (f"| {title} | legality | success | time within 0.3 s | time exact "
            "| end position within 1 px |")
    lines = [head, "|---|---|---|---|---|---|"]
    for name, s in summary:
        cells = [f"{a}/{n} ({100 * a / n:.1f}%)" if n else "-" for a, n in s.values()]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", type=Path, default=None)
    ap.add_argument("--markdown", type=Path, default=None, help="also write the tables here")
    ap.add_argument("--jobs", type=int, default=-1)
    args = ap.parse_args()
    ref = args.reference or reference_dir()
    if ref is None:
        print("reference data not found (../shared/reference)", file=sys.stderr)
        return 1
    results = evaluate(ref, args.jobs)
    dev = [r for r in results if r["table"] == "dev"]
    var = [r for r in results if r["table"] == "variations"]
    text = "\n\n".join(
        [
            table(summarise(dev, "level"), "Original level (dev.csv)"),
            table(summarise(var, "base"), "Variations of (variations.csv)"),
            table(summarise(results, "table"), "Table"),
        ]
    )
    print(text)
    if args.markdown:
        args.markdown.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
