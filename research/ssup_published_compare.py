"""Agents' runs against the published SSUP runs, level by level: AUCCESS, solved, attempts.

    python -m research.ssup_published_compare results/vt-ssup-published.jsonl [more ...]
        [--runs 100] [--boot 2000]

For the published SSUP runs (Allen, Smith & Tenenbaum 2020; the first-solve counts of
``ssup_full.csv`` shipped in ``pik_kernel/data``, 250-260 runs per level) and for each results
file, per level: AUCCESS over 10 attempts, the share of runs solved within 10 and the mean
attempts of the solved runs; then each side's AUCCESS with its bootstrap 95 % CI (runs
resampled within levels) and, per results file, how many levels' AUCCESS lies within the two
sides' sampling error (``|z| < 1.96`` on the per-run scores).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from pik_kernel.auccess import auccess, run_scores
from pik_kernel.bench import read_results
from pik_kernel.bench.store import attempts_to_solve
from pik_kernel.bench.summary import bootstrap_ci
from pik_kernel.published import reference_attempts
from puzzles.families.vt.library import ORIGINAL_LEVELS


def read_runs(path: Path, runs: int | None) -> tuple[str, dict[str, list[int | None]]]:
    """(label, level -> attempts to solve per run, seeds below ``runs``) of a results file."""
    out: dict[str, list[int | None]] = {}
    label = path.name
    for r in read_results(path):
        if runs is not None and r["seed"] >= runs:
            continue
        label = r.get("label") or r["agent"]
        out.setdefault(r["puzzle"], []).append(attempts_to_solve(r))
    return label, out


def _cells(att: list[int | None]) -> tuple[float, float, float]:
    solved = [a for a in att if a is not None and a <= 10]
    mean_att = float(np.mean(solved)) if solved else float("nan")
    return auccess(att), 100 * len(solved) / len(att), mean_att


def _z(a: list[int | None], b: list[int | None]) -> float:
    sa, sb = run_scores(a), run_scores(b)
    se = math.sqrt(sa.var(ddof=1) / len(sa) + sb.var(ddof=1) / len(sb))
    return 0.0 if se == 0 else (sa.mean() - sb.mean()) / se


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", type=Path, nargs="+")
    ap.add_argument("--runs", type=int, default=None, help="use seeds 0..runs-1 only")
    ap.add_argument("--boot", type=int, default=2000)
    args = ap.parse_args()
    published = reference_attempts("ssup")
    ours = [read_runs(p, args.runs) for p in args.results]
    head = "| level | published SSUP: AUCCESS, solved, attempts |"
    print(head + "".join(f" {label}: AUCCESS, solved, attempts | z |" for label, _ in ours))
    print("|---|---|" + "---|---|" * len(ours))
    within = [0] * len(ours)
    for level in ORIGINAL_LEVELS:
        a, s, m = _cells(published[level])
        row = f"| {level} | {a:.1f}, {s:.0f} %, {m:.2f} |"
        for i, (_, runs) in enumerate(ours):
            if level not in runs:
                row += " – | – |"
                continue
            a, s, m = _cells(runs[level])
            z = _z(runs[level], published[level])
            within[i] += abs(z) < 1.96
            row += f" {a:.1f}, {s:.0f} %, {m:.2f} | {z:+.1f} |"
        print(row)
    print()
    rng = np.random.default_rng(0)
    sides = [("published SSUP", published)] + ours
    for i, (label, runs) in enumerate(sides):
        levels = [lv for lv in ORIGINAL_LEVELS if lv in runs]
        mean = float(np.mean([auccess(runs[lv]) for lv in levels]))
        lo, hi = bootstrap_ci([run_scores(runs[lv]) for lv in levels], args.boot, 0.95, rng)
        n = min(len(runs[lv]) for lv in levels)
        extra = "" if i == 0 else f"; {within[i - 1]}/{len(levels)} levels within |z| < 1.96"
        print(f"{label}: AUCCESS {mean:.1f} [{lo:.1f}, {hi:.1f}] over {len(levels)} levels, "
              f">= {n} runs per level{extra}")


if __name__ == "__main__":
    main()
