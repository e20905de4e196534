r"""Do today's agents reproduce their archived runs action for action?

Re-runs seeds of archived labels (``docs/results/vt-<label>.jsonl.gz``) with the agent and
config overrides each record names, and compares every attempt: the action, whether it solved
and its score must be identical (decision times are not compared). Prints one row per label and
exits non-zero on any difference, so a refactor can show it changed no behaviour.

    .venv/bin/python benchmarks/reproduce_archives.py                       # seeds 0-1, all levels
    .venv/bin/python benchmarks/reproduce_archives.py --labels random --seeds 0 --levels Basic
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from joblib import Parallel, delayed

from pik_kernel.bench import attempt_action, load_level, make_agent, read_results

ARCHIVE = Path(__file__).resolve().parents[1] / "docs" / "results"
DEFAULT_LABELS = {"causal-pik": 2, "rbf": 2, "ssup": 2, "random": 2, "causal-pik-paper": 1}


def attempt_key(attempt: dict) -> tuple:
    r"""What must reproduce of one attempt: the action (either record format), solved, score."""
    action = attempt_action(attempt)
    return tuple(sorted(action.items())), bool(attempt["solved"]), float(attempt["score"])


def replay(record: dict) -> tuple[str, str, int, list[str]]:
    r"""Run one archived record again; the differences found (empty: identical)."""
    agent = make_agent(record["agent_key"], record.get("config") or None)
    episode = agent.solve(load_level(record["puzzle"]), record["max_attempts"], record["seed"])
    new = [attempt_key(a) for a in episode.to_dict()["attempts"]]
    old = [attempt_key(a) for a in record["attempts"]]
    diffs = []
    for i, (a, b) in enumerate(zip(old, new), 1):
        if a != b:
            diffs.append(f"attempt {i}: archived {a}, now {b}")
            break
    if len(old) != len(new):
        diffs.append(f"{len(old)} attempts archived, {len(new)} now")
    return record["label"], record["puzzle"], record["seed"], diffs


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--labels", nargs="+", default=list(DEFAULT_LABELS))
    parser.add_argument("--seeds", nargs="+", type=int, default=None,
                        help="seeds to replay (default: 0-1, 0 for causal-pik-paper)")
    parser.add_argument("--levels", nargs="+", default=None, help="default: every archived level")
    parser.add_argument("--jobs", type=int, default=-1)
    args = parser.parse_args(argv)
    todo = []
    for label in args.labels:
        seeds = args.seeds if args.seeds is not None else range(DEFAULT_LABELS.get(label, 2))
        for rec in read_results(ARCHIVE / f"vt-{label}.jsonl.gz"):
            if rec["seed"] in seeds and (args.levels is None or rec["puzzle"] in args.levels):
                todo.append(rec)
    results = Parallel(n_jobs=args.jobs)(delayed(replay)(r) for r in todo)
    print(f"{'label':18s} {'runs':>5s} {'identical':>9s}")
    bad = 0
    for label in args.labels:
        mine = [r for r in results if r[0] == label]
        same = sum(not r[3] for r in mine)
        bad += len(mine) - same
        print(f"{label:18s} {len(mine):5d} {same:9d}")
        for _, puzzle, seed, diffs in mine:
            for d in diffs:
                print(f"  {puzzle} seed {seed}: {d}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
