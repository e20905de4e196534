r"""Replay ``dev.csv`` through the bridge: the real PHYRE's statuses, frame counts and end
positions against the file's (which the real PHYRE wrote), to check the bridge itself.

    PIK_PHYRE_PYTHON=/path/to/py39-with-phyre/bin/python python -m benchmarks.phyre_bridge_replay
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from benchmarks.common import read_phyre_outcomes
from puzzles.families.phyre.bridge import RealPhyre

CODE = {"solved": 1, "unsolved": 0, "illegal": -1}


def main() -> None:
    rows = read_phyre_outcomes()
    by_task: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        by_task[r["task"]].append(r)
    status_ok = frames_ok = 0
    errors: list[float] = []
    with RealPhyre() as real:
        for task, task_rows in by_task.items():
            actions = [(float(r["x"]), float(r["y"]), float(r["r"])) for r in task_rows]
            for row, res in zip(task_rows, real.simulate_many(task, actions, stride=60),
                                strict=True):
                status_ok += CODE[str(res["status"])] == row["status"]
                if row["end_objects"] is None:
                    frames_ok += len(res["steps"]) == 0
                    continue
                frames_ok += len(res["steps"]) == row["n_frames"]
                theirs = np.array([o[:2] for o in row["end_objects"]], dtype=float)
                errors.append(float(np.abs(res["positions"][-1] - theirs).max()))
    n = len(rows)
    print(f"{n} dev.csv rows on {len(by_task)} tasks: status equal {status_ok}/{n}, frame count "
          f"equal {frames_ok}/{n}, largest end-position difference {max(errors):.4f} px "
          "(the file rounds to 0.01 px)")


if __name__ == "__main__":
    main()
