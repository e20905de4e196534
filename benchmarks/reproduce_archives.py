r"""Do today's agents reproduce their archived runs action for action?

Re-runs seeds of archived labels (``docs/results/vt-<label>.jsonl.gz``, or PHYRE's) with the
agent and settings each record stores (:mod:`pik_kernel.bench.reproduce`), and compares every
attempt: the action, whether it solved and its score must be identical. Prints one row per
label and exits non-zero on any difference.

    .venv/bin/python -m benchmarks.reproduce_archives                       # seeds 0-1, all levels
    .venv/bin/python -m benchmarks.reproduce_archives --labels random --seeds 0 --levels Basic
    .venv/bin/python -m benchmarks.reproduce_archives --family phyre --labels rbf --seeds 0 \
        --levels 00003:000 00003:001

Seeds 0-28 of the VT archives were made on another machine, and a few of their episodes do not
replay on this one (docs/results-history.md); ``--seeds 29``
replays episodes made here.
"""

from __future__ import annotations

import argparse
import sys

from pik_kernel.bench import read_results
from pik_kernel.bench.manifest import RESULTS_DIR as ARCHIVE
from pik_kernel.bench.reproduce import replay_all, select

ARCHIVES = {"vt": "vt-{label}.jsonl.gz", "phyre": "phyre/phyre-cross-{label}.jsonl.gz"}
DEFAULT_LABELS = {"causal-pik": 2, "causal-pik-oracle": 2, "rbf": 2, "ssup": 2, "random": 2,
                  "causal-pik-paper": 1}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--labels", nargs="+", default=list(DEFAULT_LABELS))
    parser.add_argument("--seeds", nargs="+", type=int, default=None,
                        help="seeds to replay (default: 0-1, 0 for causal-pik-paper)")
    parser.add_argument("--levels", nargs="+", default=None, help="default: every archived level")
    parser.add_argument("--family", choices=sorted(ARCHIVES), default="vt",
                        help="whose archives: vt-LABEL or phyre/phyre-cross-LABEL (default vt)")
    parser.add_argument("--jobs", type=int, default=-1)
    args = parser.parse_args(argv)
    todo, owner = [], []
    for label in args.labels:
        seeds = args.seeds if args.seeds is not None else range(DEFAULT_LABELS.get(label, 2))
        chosen = select(read_results(ARCHIVE / ARCHIVES[args.family].format(label=label)),
                        seeds, args.levels)
        todo += chosen
        owner += [label] * len(chosen)
    results = replay_all(todo, args.jobs)
    print(f"{'label':24s} {'runs':>5s} {'identical':>9s}")
    bad = 0
    for label in args.labels:
        mine = [r for r, o in zip(results, owner) if o == label]
        same = sum(r.identical for r in mine)
        bad += len(mine) - same
        print(f"{label:24s} {len(mine):5d} {same:9d}")
        for r in mine:
            for d in r.differences:
                print(f"  {r.puzzle} seed {r.seed}: {d}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
