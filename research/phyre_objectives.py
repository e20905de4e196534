r"""How PHYRE's objectives order actions by how close they come to solving.

On the first ``--tasks-per-template`` tasks of each template of a training split (default
``cross:0:train``: the default objective is chosen on training tasks, never test ones),
``--search`` legal actions (half uniform, half from the ball object prior) are run to find
solving ones. Around up to 5 solutions per task, ``--near`` actions are drawn within
``--radius`` px of the centre (and one radius step either way), and as many far actions
uniformly; every one is run recorded and scored by each objective in
:data:`puzzles.score.OBJECTIVES`. On the unsolved ones (a solved rollout scores 1 under
every objective, so only the unsolved are ordered differently), the table gives:

* the share scoring exactly 0 and below 0.05 (a flat objective gives a GP nothing);
* Spearman's rank correlation between the score and closeness to a solution (minus the
  distance in px, centre and radius, to the nearest solving action found);
* the AUC of the score separating unsolved actions within 1 px of a solution from the far
  ones.

    python -m research.phyre_objectives --tasks-per-template 2
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy.stats import rankdata, spearmanr

from puzzles.families.phyre import FAMILY, BallAction
from puzzles.families.phyre.tasks import first_tasks
from puzzles.score import OBJECTIVES
from research.phyre_common import draws, nudged, parser


def _px(a: BallAction) -> np.ndarray:
    return np.array([a.x * 255, a.y * 255, a.r * 30])


def _auc(pos: np.ndarray, neg: np.ndarray) -> float:
    if not len(pos) or not len(neg):
        return float("nan")
    ranks = rankdata(np.concatenate([pos, neg]))
    return float((ranks[:len(pos)].sum() - len(pos) * (len(pos) + 1) / 2) / (len(pos) * len(neg)))


def _spearman(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rho; 0 where a score is constant (it orders nothing)."""
    return 0.0 if np.ptp(x) == 0 or np.ptp(y) == 0 else float(spearmanr(x, y).statistic)


def task_rows(task: str, args: argparse.Namespace, rng: np.random.Generator) -> list[dict]:
    puzzle = FAMILY.load_puzzle(task)
    space = puzzle.action_space
    solutions = [a for a in draws(puzzle, args.search, rng) if puzzle.run(a, record=False).solved]
    if not solutions:
        return []
    sol_px = np.array([_px(a) for a in solutions])
    probe: list[BallAction] = []
    for a in solutions[:5]:
        probe += [b for _ in range(args.near) if (b := nudged(puzzle, a, args.radius, rng))]
    probe += [space.sample_legal(rng) for _ in range(args.near * min(len(solutions), 5))]
    rows = []
    for a in probe:
        r = puzzle.run(a)
        if r.solved:
            continue
        row = {"task": task, "near": float(np.linalg.norm(sol_px - _px(a), axis=1).min())}
        row.update({name: f(puzzle, r) for name, f in OBJECTIVES.items()})
        rows.append(row)
    return rows


def main() -> None:
    args = parser(__doc__, search=400, near=20, radius=3.0).parse_args()
    rng = np.random.default_rng(args.seed)
    tasks = first_tasks(args.split, args.tasks_per_template)
    rows = [r for t in tasks for r in task_rows(t, args, rng)]
    solved_tasks = len({r["task"] for r in rows})
    print(f"{args.split}: {len(tasks)} tasks, {solved_tasks} with a solution "
          f"found in {args.search} draws; {len(rows)} unsolved probes (near: within "
          f"{args.radius} px of a solution; far: uniform)\n")
    print("| objective | exactly 0 | below 0.05 | Spearman with closeness "
          "| AUC within 1 px vs far |")
    print("|---|---:|---:|---:|---:|")
    near = np.array([r["near"] for r in rows])
    for name in OBJECTIVES:
        v = np.array([r[name] for r in rows])
        rho = np.mean([_spearman(v[m], -near[m]) for t in sorted({r["task"] for r in rows})
                       if (m := np.array([r["task"] == t for r in rows])).sum() > 2])
        print(f"| {name} | {100 * np.mean(v == 0):.0f}% | {100 * np.mean(v < 0.05):.0f}% | "
              f"{rho:.2f} | {_auc(v[near <= 1.0], v[near > 10.0]):.2f} |")
    print("\nSpearman: the mean over tasks of the per-task correlation (0 where a score is "
          "constant on a task).")


if __name__ == "__main__":
    main()
