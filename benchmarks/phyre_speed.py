r"""Our engine's PHYRE rollouts against the real PHYRE's, on the same actions, side by side.

For each template, the valid actions of one task of ``dev.csv`` are simulated by the real
PHYRE (through :class:`~puzzles.families.phyre.bridge.RealPhyre`, status only, one round trip
per task so the pipe costs little) and by our engine (``puzzle.run(action, record=False)``,
and with the trajectory recorded), alternating task by task, ``--repeats`` times; the table
gives milliseconds per rollout and the ratio. Both run to the same end: solved (after 180
touching steps) or 1000 steps. Ours runs its clock-step loop in C
(``puzzles._native._body_states``, where built) and, for comparison, in Python
(``prefer_native(False, "rollout_loop")``; the rollouts are the same). The machine's load
changes over a run, so compare the rows' ratios, which are measured side by side, rather than
absolute times across runs.

    PIK_PHYRE_PYTHON=/path/to/py39-with-phyre/bin/python python -m benchmarks.phyre_speed
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

import numpy as np

from benchmarks.common import read_phyre_outcomes
from puzzles._native import prefer_native
from puzzles.families.phyre import FAMILY, BallAction
from puzzles.families.phyre.bridge import RealPhyre

OURS = {  # row: (record, C loop)
    "ours": (False, True),
    "ours, Python loop": (False, False),
    "ours, recorded": (True, True),
    "ours, recorded, Python loop": (True, False),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--python", default=None, help="the PHYRE interpreter (default "
                    "$PIK_PHYRE_PYTHON)")
    args = ap.parse_args()
    rows = [r for r in read_phyre_outcomes() if r["status"] != -1]
    first: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        if not first[r["template"]] or first[r["template"]][0]["task"] == r["task"]:
            first[r["template"]].append(r)
    times = defaultdict(list)
    with RealPhyre(args.python) as real:
        for _ in range(args.repeats):
            for _, task_rows in sorted(first.items()):
                task = task_rows[0]["task"]
                actions = [(float(r["x"]), float(r["y"]), float(r["r"])) for r in task_rows]
                puzzle = FAMILY.load_puzzle(task)
                real.simulate_many(task, actions[:1], frames=False)  # load the task first
                t = time.perf_counter()
                real.simulate_many(task, actions, frames=False)
                times["real"].append((time.perf_counter() - t) / len(actions))
                for key, (record, compiled) in OURS.items():
                    with prefer_native(compiled, "rollout_loop"):
                        t = time.perf_counter()
                        for a in actions:
                            puzzle.run(BallAction(*a), record=record)
                        times[key].append((time.perf_counter() - t) / len(actions))
    real_ms = 1000 * float(np.median(times["real"]))
    print(f"{len(first)} tasks (one per template), {sum(map(len, first.values()))} valid "
          f"actions, {args.repeats} repeats; median over tasks of ms per rollout\n")
    print("| simulator | ms per rollout | / real PHYRE |")
    print("|---|---:|---:|")
    for key in ("real", *OURS):
        ms = 1000 * float(np.median(times[key]))
        print(f"| {'real PHYRE (Box2D, C++)' if key == 'real' else key} | {ms:.2f} | "
              f"{ms / real_ms:.2f}x |")


if __name__ == "__main__":
    main()
