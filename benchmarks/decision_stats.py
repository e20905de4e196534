"""Decision-time statistics of benchmark results files (every attempt of every run).

    python benchmarks/decision_stats.py docs/results/vt-*.jsonl.gz

Prints, per agent label, the number of decisions, their median, the median of first and of
later decisions, and the median total thinking time per episode.
"""

from __future__ import annotations

import argparse
import statistics
from collections import defaultdict

from pik_kernel.bench import read_results


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+")
    args = ap.parse_args()
    episodes: dict[str, list[list[float]]] = defaultdict(list)
    for rec in read_results(args.files):
        times = [a["decision_time"] for a in rec["attempts"]]
        if times:
            episodes[rec.get("label") or rec["agent"]].append(times)
    print_table(episodes)


def print_table(episodes: dict[str, list[list[float]]]) -> None:
    """The Markdown table of per-agent decision times (each episode: its decision times)."""
    print("| agent | decisions | median (s) | first decisions (s) | later decisions (s) | "
          "thinking per episode, median (s) |")
    print("|---|---|---|---|---|---|")
    for label, eps in episodes.items():
        every = [t for e in eps for t in e]
        later = [t for e in eps for t in e[1:]] or [float("nan")]
        print(f"| {label} | {len(every)} | {statistics.median(every):.3f} | "
              f"{statistics.median(e[0] for e in eps):.3f} | {statistics.median(later):.3f} | "
              f"{statistics.median(sum(e) for e in eps):.2f} |")


if __name__ == "__main__":
    main()
