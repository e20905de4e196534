"""What stopping still mental rollouts early (``SettleRule``) saves, and what it changes.

    python -m benchmarks.settle_rule [--levels all] [--actions 8] [--samples 3]

For each level, ``--actions`` actions the Causal-PIK agent actually executed (the first runs
of ``docs/results/vt-causal-pik-first10.jsonl.gz``: candidates it judged good, about half of
which solve) and as many draws of its prior (mostly failures) are each run in ``--samples``
noisy worlds of the agents' mental simulator, once to the time limit and once with the default
:class:`~puzzles.rollout.SettleRule`, interleaved action by action so that machine load falls
on both alike. The table gives milliseconds per rollout, their ratio, how many outcomes
(solved or not) differ and the largest difference of the Causal-PIK score.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pik_kernel.agents.bo_config import CausalPIKConfig
from pik_kernel.agents.mental import mental_noise
from pik_kernel.bench import attempt_action, read_results, resolve_levels
from pik_kernel.bench.manifest import RESULTS_DIR as ARCHIVE
from puzzles.families.vt.library import load_puzzle
from puzzles.noise import MentalSimulator
from puzzles.rollout import SettleRule
from puzzles.score import score

EXECUTED = ARCHIVE / "vt-causal-pik-first10.jsonl.gz"


def executed_actions(level: str, n: int) -> list[tuple[str, float, float]]:
    """The first ``n`` actions the archived Causal-PIK runs executed on ``level``."""
    out = [(act["tool"], act["x"], act["y"]) for row in read_results(EXECUTED)
           if row["puzzle"] == level for act in map(attempt_action, row["attempts"])]
    return out[:n]


def measure(level: str, n_actions: int, n_samples: int) -> dict[str, float]:
    puzzle = load_puzzle(level)
    prior = CausalPIKConfig().candidates.prior.sample_batch(puzzle, n_actions,
                                                            np.random.default_rng(0))
    actions = executed_actions(level, n_actions) + list(prior)
    sims = {name: MentalSimulator(puzzle, mental_noise(), seed=0, settle=rule)
            for name, rule in (("full", None), ("settle", SettleRule()))}
    for sim in sims.values():
        for j in range(n_samples):
            sim.scene(j)  # build the noisy scenes outside the timing
    seconds = dict.fromkeys(sims, 0.0)
    changed, worst = 0, 0.0
    for a in actions:
        for j in range(n_samples):
            runs = {}
            for name, sim in sims.items():
                t = time.perf_counter()
                runs[name] = sim.run(a, seed=j)
                seconds[name] += time.perf_counter() - t
            full, settled = runs["full"], runs["settle"]
            changed += full.solved != settled.solved
            worst = max(worst, abs(score(puzzle, full) - score(puzzle, settled)))
    n = len(actions) * n_samples
    return {"rollouts": n, "full_ms": 1000 * seconds["full"] / n,
            "settle_ms": 1000 * seconds["settle"] / n, "changed": changed, "worst": worst}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", default="all")
    ap.add_argument("--actions", type=int, default=8)
    ap.add_argument("--samples", type=int, default=3)
    args = ap.parse_args()
    rows = {lv: measure(lv, args.actions, args.samples) for lv in resolve_levels(args.levels)}
    print(f"{'level':14s} {'rollouts':>8s} {'full ms':>8s} {'settle ms':>9s} {'ratio':>6s} "
          f"{'changed':>7s} {'max |dscore|':>12s}")
    for lv, r in rows.items():
        print(f"{lv:14s} {r['rollouts']:8d} {r['full_ms']:8.1f} {r['settle_ms']:9.1f} "
              f"{r['full_ms'] / r['settle_ms']:6.2f} {r['changed']:7d} {r['worst']:12.3f}")
    n = sum(r["rollouts"] for r in rows.values())
    full = sum(r["full_ms"] * r["rollouts"] for r in rows.values())
    settle = sum(r["settle_ms"] * r["rollouts"] for r in rows.values())
    print(f"{'all':14s} {n:8d} {full / n:8.1f} {settle / n:9.1f} {full / settle:6.2f} "
          f"{sum(r['changed'] for r in rows.values()):7d} "
          f"{max(r['worst'] for r in rows.values()):12.3f}")


if __name__ == "__main__":
    main()
