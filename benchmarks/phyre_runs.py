r"""Where PHYRE runs' attempts go: AUCCESS with bootstrap intervals, per template, and how well
imagination predicted the real outcomes.

    python benchmarks/phyre_runs.py docs/results/phyre/phyre-cross-rbf.jsonl.gz ... \
        --tasks-per-template 10

Prints, per label: AUCCESS at 100 and 10 attempts (mean and standard deviation across folds,
and a 95 % bootstrap interval of the mean, resampling each fold's tasks); then per template
the share of tasks solved, solved at the first attempt and the median attempts to the first
solve; then, for agents that note the imagined score of each executed action
("attempt k: imagined score s"), the share of attempts executed at an imagined score of at
least 0.99 that solved for real, against the others'; and the noisy mental rollouts each
agent spent per episode and per attempt.
"""

from __future__ import annotations

import argparse
import re
from collections import defaultdict

import numpy as np

from pik_kernel.bench import read_results
from pik_kernel.bench.phyre import (
    PhyreProtocol,
    fold_auccess,
    fold_bootstrap,
    fold_paired_difference,
    mean_std,
)

IMAGINED = re.compile(r"attempt (\d+): imagined score ([\d.]+)")
BO_ROLLOUTS = re.compile(r"mental rollouts: (\d+).*")
SSUP_ROLLOUTS = re.compile(r"attempt \d+: (\d+) noisy rollouts.*")


def mental_rollouts(record: dict) -> int:
    """Noisy mental rollouts of an episode, from its notes (Causal-PIK's total or SSUP's per
    attempt)."""
    total = 0
    for n in record.get("notes", []):
        if m := BO_ROLLOUTS.fullmatch(n):
            return int(m.group(1))
        if m := SSUP_ROLLOUTS.fullmatch(n):
            total += int(m.group(1))
    return total


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--tasks-per-template", type=int, default=10)
    ap.add_argument("--act-threshold", type=float, default=0.99)
    ap.add_argument("--paired", nargs=2, metavar=("FIRST", "SECOND"), default=None,
                    help="two labels: their paired difference, on the tasks both ran")
    args = ap.parse_args()
    records = [r for f in args.files for r in read_results(f)]
    protocol = PhyreProtocol("cross", tuple(range(10)), args.tasks_per_template)
    print("| agent | tasks | K=100: mean ± std | 95% CI | K=10: mean ± std | 95% CI |")
    print("|---|---:|---:|---:|---:|---:|")
    cells = {k: (fold_auccess(records, protocol, k), fold_bootstrap(records, protocol, k))
             for k in (100, 10)}
    by_label: dict[str, list[dict]] = defaultdict(list)
    for r in records:
        by_label[r.get("label") or r["agent"]].append(r)
    for label in by_label:
        row = [label, str(len({r["puzzle"] for r in by_label[label]}))]
        for k in (100, 10):
            m, sd = mean_std(list(cells[k][0][label].values()))
            lo, hi = cells[k][1][label]
            row += [f"{m:.1f} ± {sd:.1f}", f"[{lo:.1f}, {hi:.1f}]"]
        print("| " + " | ".join(row) + " |")
    if args.paired:
        first, second = args.paired
        for k in (100, 10):
            d, lo, hi = fold_paired_difference(records, protocol, first, second, k)
            print(f"\n{first} - {second}, K={k}: {d:+.1f} [{lo:+.1f}, {hi:+.1f}] (paired, "
                  "95% bootstrap over each fold's tasks)")
    templates = sorted({r["puzzle"][:5] for r in records})
    print("\nPer template: solved within 100 attempts / at the first / median attempts to solve\n")
    print("| template | " + " | ".join(by_label) + " |")
    print("|---|" + "---:|" * len(by_label))
    for t in templates:
        row = [t]
        for recs in by_label.values():
            n = [r.get("attempts_to_solve") for r in recs if r["puzzle"][:5] == t]
            solved = [x for x in n if x is not None]
            med = f"{np.median(solved):.0f}" if solved else "–"
            row.append(f"{100 * len(solved) / max(len(n), 1):.0f}% / "
                       f"{100 * sum(x == 1 for x in solved) / max(len(n), 1):.0f}% / {med}")
        print("| " + " | ".join(row) + " |")
    print(f"\nImagination against reality (executed attempts; imagined score >= "
          f"{args.act_threshold} or below)\n")
    print("| agent | executed at >= threshold | solved for real | executed below | solved |")
    print("|---|---:|---:|---:|---:|")
    for label, recs in by_label.items():
        hi = lo = hi_ok = lo_ok = 0
        for r in recs:
            imagined = {int(a): float(s) for n in r.get("notes", [])
                        if (m := IMAGINED.fullmatch(n)) for a, s in [m.groups()]}
            for i, att in enumerate(r["attempts"], 1):
                if i not in imagined:
                    continue
                if imagined[i] >= args.act_threshold:
                    hi, hi_ok = hi + 1, hi_ok + bool(att["solved"])
                else:
                    lo, lo_ok = lo + 1, lo_ok + bool(att["solved"])
        if hi + lo:
            print(f"| {label} | {hi} | {100 * hi_ok / max(hi, 1):.0f}% | {lo} | "
                  f"{100 * lo_ok / max(lo, 1):.1f}% |")
    print("\nImagination's budget: noisy mental rollouts per episode and per real attempt "
          "(the warm-up's included)\n")
    print("| agent | per episode (mean) | per attempt |")
    print("|---|---:|---:|")
    for label, recs in by_label.items():
        rollouts = [mental_rollouts(r) for r in recs]
        attempts = sum(len(r["attempts"]) for r in recs)
        if sum(rollouts):
            print(f"| {label} | {np.mean(rollouts):.0f} | {sum(rollouts) / attempts:.1f} |")


if __name__ == "__main__":
    main()
