"""The published SSUP's first attempts, replayed in our engine, against our agents' first attempts.

    python -m research.published_first_attempts [--reference ../shared/reference]
        [--results docs/results/vt-ssup.jsonl.gz docs/results/vt-causal-pik-oracle.jsonl.gz]

Reads the first attempt of every published SSUP run (``ssup_full.csv`` of
virtual-tools-backbone), runs each placement once in our (exact) engine and prints, per level,
how many solve, beside the fraction of first attempts that solved in our archived runs. Where the
published first attempts solve far more often, the published model's prior or mental simulation
finds a region ours does not (the engines agree: docs/fidelity.md).
"""

from __future__ import annotations

import argparse
import csv
import gzip
import json
from collections import defaultdict
from pathlib import Path

from puzzles.families.vt.library import ORIGINAL_LEVELS, load_puzzle, reference_dir

SSUP_CSV = "virtual-tools-backbone/virtualtools/trials_data/original_levels/models/ssup_full.csv"


def published_first_runs(ref: Path) -> dict[str, list[tuple[str, float, float, bool]]]:
    """Level -> every published SSUP run's first placement (tool, x, y) and whether it solved
    (the run took one attempt)."""
    out: dict[str, list] = defaultdict(list)
    with open(ref / SSUP_CSV) as f:
        for row in csv.DictReader(f):
            if row["AttemptNum"] == "0":
                out[row["Trial"]].append((row["Tool"], float(row["PosX"]), float(row["PosY"]),
                                          row["TotalAttempts"] == "1"))
    return out


def published_first(ref: Path) -> dict[str, list[tuple[str, float, float]]]:
    """Level -> the published SSUP runs' first placements (tool, x, y)."""
    return {lv: [r[:3] for r in runs] for lv, runs in published_first_runs(ref).items()}


def archived_first(path: Path) -> tuple[str, dict[str, float]]:
    """(agent label, level -> fraction of runs solved at the first attempt) of a results file."""
    solved: dict[str, list[bool]] = defaultdict(list)
    label = path.name
    with gzip.open(path, "rt") if path.suffix == ".gz" else open(path) as f:
        for line in f:
            run = json.loads(line)
            label = run.get("label") or run["agent"]
            solved[run["puzzle"]].append(bool(run["attempts"]) and run["attempts"][0]["solved"])
    return label, {lv: sum(v) / len(v) for lv, v in solved.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", type=Path, default=reference_dir())
    ap.add_argument("--results", type=Path, nargs="*",
                    default=[Path("docs/results/vt-ssup.jsonl.gz"),
                             Path("docs/results/vt-causal-pik-oracle.jsonl.gz")])
    args = ap.parse_args()
    if args.reference is None or not (args.reference / SSUP_CSV).is_file():
        raise SystemExit(f"no {SSUP_CSV} under --reference {args.reference}")
    published = published_first(args.reference)
    ours = [archived_first(p) for p in args.results]
    print("| level | published SSUP, replayed here | " + " | ".join(lb for lb, _ in ours) + " |")
    print("|---|---|" + "---|" * len(ours))
    for level in ORIGINAL_LEVELS:
        puzzle = load_puzzle(level)
        placements = published[level]
        hits = sum(puzzle.run(a, record=False).solved for a in placements)
        cells = [f"{100 * rates.get(level, float('nan')):.0f} %" for _, rates in ours]
        print(f"| {level} | {hits} / {len(placements)} ({100 * hits / len(placements):.0f} %) | "
              + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
