"""Speed of rollouts: our engine against a bare pymunk loop stepping the same space.

For each original level it times, side by side in one process:

- ``bare``: build the world, place the tool, then only ``space.step`` for as many clock steps
  (of 11 substeps) as the run lasts (to the win, else the full 20 s), with no recording and
  no goal checks;
- ``ours (full)``: our rollout with recording and goal checks, never stopping early;
- ``ours``: ``Puzzle.run`` as used (stops early once every body sleeps).

Placements are the legal ones of ``vt-outcomes/dev.csv`` when the reference data is present,
otherwise seeded random legal placements.

    python -m benchmarks.speed [--repeats 3] [--plot docs/img/speed.png]
"""

from __future__ import annotations

import argparse
import csv
import statistics
import time
from collections import defaultdict

import numpy as np

from benchmarks.common import levels
from puzzles.families.vt.library import load_puzzle, reference_dir
from puzzles.stepping import simulate


def placements(level: str, puzzle, n: int = 20, seed: int = 0) -> list[tuple[str, float, float]]:
    ref = reference_dir()
    if ref is not None:
        rows = defaultdict(list)
        with open(ref / "vt-outcomes" / "dev.csv") as f:
            for row in csv.DictReader(f):
                if row["legal"] == "1":
                    rows[row["level"]].append((row["tool"], float(row["x"]), float(row["y"])))
        return rows[level]
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        a = (str(rng.choice(puzzle.tool_names)), *rng.uniform(1, 599, 2))
        if puzzle.is_legal(a):
            out.append(a)
    return out


def bare(puzzle, action) -> None:
    tool, x, y, n_steps = action
    sim = puzzle.new_simulation()
    sim.place_tool(puzzle.spec.tools[tool], x, y)
    step = sim.space.step
    for _ in range(n_steps):
        for dt in sim.substeps:
            step(dt)


def full(puzzle, action) -> None:
    tool, x, y, _ = action
    sim = puzzle.new_simulation()
    sim.place_tool(puzzle.spec.tools[tool], x, y)
    simulate(sim, puzzle.max_time, None, record=True, stop_when_asleep=False)


def ours(puzzle, action) -> None:
    puzzle.run(action[:3])


def with_steps(puzzle, actions) -> list[tuple[str, float, float, int]]:
    """Each action with the number of clock steps its run lasts."""
    return [(*a, round(puzzle.run(a, record=False).time / puzzle.clock_step)) for a in actions]


def timed(fns, puzzle, actions, repeats: int) -> list[float]:
    """Mean seconds per action of each function; each action's time is its best of ``repeats``,
    with the functions interleaved so that load on a shared machine hits them alike."""
    best = [[float("inf")] * len(actions) for _ in fns]
    for _ in range(repeats):
        for k, a in enumerate(actions):
            for f, fn in enumerate(fns):
                t0 = time.perf_counter()
                fn(puzzle, a)
                best[f][k] = min(best[f][k], time.perf_counter() - t0)
    return [sum(b) / len(actions) for b in best]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--plot", default=None)
    args = ap.parse_args()
    print(
        "| level | n | bare pymunk (ms) | ours, no early stop (ms) | ratio | ours (ms) "
        "| ratio ours/bare | rollouts/s |"
    )
    print("|---|---|---|---|---|---|---|---|")
    totals = defaultdict(float)
    count = 0
    rows = []
    for level in levels():
        puzzle = load_puzzle(level)
        acts = with_steps(puzzle, placements(level, puzzle))
        tb, tf, to = timed((bare, full, ours), puzzle, acts, args.repeats)
        rows.append((level, tb, tf, to))
        for k, v in (("bare", tb), ("full", tf), ("ours", to)):
            totals[k] += v * len(acts)
        count += len(acts)
        print(
            f"| {level} | {len(acts)} | {1e3 * tb:.1f} | {1e3 * tf:.1f} | {tf / tb:.2f} | "
            f"{1e3 * to:.1f} | {to / tb:.2f} | {1 / to:.0f} |"
        )
    mb, mf, mo = (totals[k] / count for k in ("bare", "full", "ours"))
    print(
        f"| **all** | {count} | {1e3 * mb:.1f} | {1e3 * mf:.1f} | {mf / mb:.2f} | {1e3 * mo:.1f} "
        f"| {mo / mb:.2f} | {1 / mo:.0f} |"
    )
    ratios = [tf / tb for _, tb, tf, _ in rows]
    print(f"\nfull/bare ratio: median {statistics.median(ratios):.3f}, max {max(ratios):.3f}")
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(10, 4))
        x = np.arange(len(rows))
        for i, (label, col) in enumerate(
            (("bare pymunk", 1), ("ours, full 20 s", 2), ("ours (early stop)", 3))
        ):
            ax.bar(x + (i - 1) * 0.27, [1e3 * r[col] for r in rows], 0.27, label=label)
        ax.set_xticks(x, [r[0] for r in rows], rotation=60, ha="right")
        ax.set_ylabel("ms per rollout")
        ax.legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)


if __name__ == "__main__":
    main()
