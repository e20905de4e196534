"""Where a Causal-PIK first decision's time goes, and what imagination alone costs.

    python -m research.first_decision_floor results/table-timing/vt-causal-pik-74259af.jsonl

From a timed results file of a Causal-PIK-style agent (its first attempts' notes
``attempt 1: mental 0.5 s, effects ..., fit ..., ucb ...`` and the episode's ``mental
rollouts: N``; the first decision's share of the rollouts as in ``first_decision_budget.py``),
prints the median seconds of each stage of the first decisions, the median seconds per mental
rollout, and how many first decisions would still take longer than ``--target`` seconds if
everything but their imagined rollouts took no time at all.
"""

from __future__ import annotations

import argparse
import re
import statistics
from pathlib import Path

from benchmarks.decision_time import stage_timings
from pik_kernel.bench import read_results
from research.first_decision_budget import first_decision

STAGES = ("mental", "fit", "ucb", "effects")


def first_attempt_parts(row: dict) -> dict[str, float] | None:
    """Seconds per stage of the run's first decision (``other``: the rest of it), its
    mental rollouts (``rollouts``) and its whole time (``total``); ``None`` without notes."""
    notes = [n for n in row["notes"] if re.match(r"attempt 1: ", n)]
    stages = stage_timings(notes)
    if not stages or not row["attempts"]:
        return None
    total = row["attempts"][0]["decision_time"]
    parts = {s: stages.get(s, 0.0) for s in STAGES}
    return {**parts, "other": total - sum(parts.values()), "total": total,
            "rollouts": float(first_decision(row)[0])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+", type=Path)
    ap.add_argument("--target", type=float, default=1.0, help="seconds (default 1)")
    args = ap.parse_args()
    rows = [p for p in map(first_attempt_parts, read_results(args.files)) if p]
    if not rows:
        raise SystemExit("no first decisions with timing notes in these files")
    med = {k: statistics.median(r[k] for r in rows) for k in (*STAGES, "other", "total",
                                                                "rollouts")}
    per = statistics.median(r["mental"] / r["rollouts"] for r in rows if r["rollouts"])
    over = sum(r["mental"] > args.target for r in rows)
    print("| first decisions | median (s) | " + " | ".join(f"{s} (s)" for s in STAGES)
          + " | other (s) | mental rollouts | s per rollout | over the target on rollouts "
            "alone |")
    print("|---" * (len(STAGES) + 6) + "|")
    print(f"| {len(rows)} | {med['total']:.3f} | "
          + " | ".join(f"{med[s]:.3f}" for s in STAGES)
          + f" | {med['other']:.3f} | {med['rollouts']:.0f} | {per * 1000:.1f} ms | "
            f"{over} ({over / len(rows):.0%}) over {args.target:g} s |")


if __name__ == "__main__":
    main()
