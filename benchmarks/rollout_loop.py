"""Noisy mental rollouts with the clock-step loop in C against the loop in Python, side by side.

    python -m benchmarks.rollout_loop [--levels Basic Catapult ...] [--actions 5] [--rounds 6]

Both loops read body states in C; only the loop differs (``prefer_native(..., "rollout_loop")``).
Each level's mental simulator (the agents' defaults: SSUP's noise with half its position noise,
the settle rule) runs ``--actions`` object-prior placements on 3 noisy worlds each; the two
loops take turns, ``--rounds`` times. Prints the time per rollout, of it the part in
``simulate`` (the loop itself; the rest builds the noisy world and places the tool), and
whether every rollout was identical in the two loops.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import puzzles.puzzle as puzzle_module
from pik_kernel.agents.mental import MentalConfig
from puzzles._native import prefer_native
from puzzles.families.vt.library import load_puzzle
from puzzles.priors import ObjectPrior

LEVELS = ["Basic", "Catapult", "Unbox", "Launch_B", "Bridge", "Chaining", "Falling_A", "Table_A"]


def _identical(a, b) -> bool:
    return (a.status == b.status and a.time == b.time
            and all(np.array_equal(getattr(a, f), getattr(b, f))
                    for f in ("times", "positions", "angles", "velocities", "boxes")))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", nargs="+", default=LEVELS)
    ap.add_argument("--actions", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=6)
    args = ap.parse_args()
    jobs = []
    for name in args.levels:
        puzzle = load_puzzle(name)
        actions = ObjectPrior().sample_many(puzzle, args.actions, np.random.default_rng(0))
        jobs.append((MentalConfig().simulator(puzzle, 0), actions))
    in_loop = [0.0]
    simulate = puzzle_module.simulate

    def timed(*a, **k):
        t = time.perf_counter()
        out = simulate(*a, **k)
        in_loop[0] += time.perf_counter() - t
        return out

    puzzle_module.simulate = timed

    def run() -> list:
        return [sim.run(a, seed=s) for sim, actions in jobs for a in actions for s in range(3)]

    run()  # warm-up: scenes and imports
    totals = {True: [0.0, 0.0], False: [0.0, 0.0]}
    outs: dict[bool, list] = {}
    for _ in range(args.rounds):
        for compiled in (True, False):
            with prefer_native(compiled, "rollout_loop"):
                in_loop[0] = 0.0
                t = time.perf_counter()
                outs[compiled] = run()
                totals[compiled][0] += time.perf_counter() - t
                totals[compiled][1] += in_loop[0]
    n = args.rounds * len(outs[True])
    same = sum(_identical(a, b) for a, b in zip(outs[True], outs[False], strict=True))
    print(f"{len(outs[True])} noisy rollouts x {args.rounds} rounds, the loops taking turns; "
          f"identical: {same} of {len(outs[True])}")
    print("| loop | per rollout (ms) | of it in simulate (ms) |")
    print("|---|---|---|")
    for compiled, label in ((False, "Python (compiled reads)"), (True, "C")):
        total, loop = totals[compiled]
        print(f"| {label} | {total / n * 1e3:.2f} | {loop / n * 1e3:.2f} |")
    print(f"ratio C / Python: per rollout {totals[True][0] / totals[False][0]:.3f}, "
          f"in simulate {totals[True][1] / totals[False][1]:.3f}")


if __name__ == "__main__":
    main()
