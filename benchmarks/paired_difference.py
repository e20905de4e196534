"""AUCCESS of two results files and their difference paired by (level, seed).

    python benchmarks/paired_difference.py A.jsonl[.gz] B.jsonl[.gz] [--runs 100] [--first-seed 0]
                                           [--boot 2000] [--per-level]

Both files are read on the seeds ``F..F+k-1`` (``F = --first-seed``) that each has for all 20
original levels (``k <= --runs``). Every agent draws its episode from the seed, so the
per-run differences ``A - B`` on the seeds both have cancel the spread that levels and seeds
share; their mean over levels comes with a bootstrap 95 % CI (runs resampled within levels),
as the ablation ladder's paired changes do. ``--per-level`` adds each level's AUCCESS in both
files and its paired difference, with the bootstrap CI of that level's runs.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from ablation_ladder import complete_runs, per_level, read_row  # benchmarks/ is the script's folder

from pik_kernel.bench.summary import bootstrap_ci
from puzzles.families.vt.library import ORIGINAL_LEVELS


def _from_seed(scores: dict[tuple[str, int], float], first: int) -> dict[tuple[str, int], float]:
    r"""The scores of seeds ``first, first + 1, ...`` as runs ``0, 1, ...``."""
    return {(level, seed - first): v for (level, seed), v in scores.items() if seed >= first}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    ap.add_argument("--runs", type=int, default=100, help="seeds F..F+runs-1 at most")
    ap.add_argument("--first-seed", type=int, default=0, help="F, the first seed read")
    ap.add_argument("--boot", type=int, default=2000)
    ap.add_argument("--per-level", action="store_true", help="also a table per level")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    rows = {path: _from_seed(read_row(path, args.first_seed + args.runs)[0], args.first_seed)
            for path in (args.a, args.b)}
    print("| file | runs per level | AUCCESS | 95 % CI |")
    print("|---|---|---|---|")
    for path, scores in rows.items():
        k = complete_runs(scores, args.runs)
        mean = float(np.mean([s.mean() for s in per_level(scores, k)]))
        lo, hi = bootstrap_ci(per_level(scores, k), args.boot, 0.95, rng)
        print(f"| `{path.name}` | {k} | {mean:.1f} | [{lo:.1f}, {hi:.1f}] |")
    a, b = rows[args.a], rows[args.b]
    k = min(complete_runs(a, args.runs), complete_runs(b, args.runs))
    diff = {key: a[key] - b[key] for key in a if key[1] < k}
    d = float(np.mean([s.mean() for s in per_level(diff, k)]))
    lo, hi = bootstrap_ci(per_level(diff, k), args.boot, 0.95, rng)
    print(f"\n{args.a.name} - {args.b.name}, paired on {k} runs per level: {d:+.1f} "
          f"[{lo:+.1f}, {hi:+.1f}]")
    if args.per_level:
        _print_per_level(per_level(a, k), per_level(b, k), per_level(diff, k), args.boot, rng)


def _print_per_level(a: list, b: list, diff: list, boot: int, rng: np.random.Generator) -> None:
    print("\n| level | A | B | A - B | 95 % CI |\n|---|---|---|---|---|")
    for level, x, y, d in zip(ORIGINAL_LEVELS, a, b, diff, strict=True):
        lo, hi = bootstrap_ci([d], boot, 0.95, rng)
        print(f"| {level} | {x.mean():.1f} | {y.mean():.1f} | {d.mean():+.1f} "
              f"| [{lo:+.1f}, {hi:+.1f}] |")


if __name__ == "__main__":
    main()
