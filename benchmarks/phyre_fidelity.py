r"""How often our engine agrees with the real PHYRE on BALL-tier actions, per template.

Reads real-PHYRE outcomes (``dev.csv`` of ``../shared/reference/phyre-outcomes/``, or a CSV of
the same columns made by ``scripts/phyre/real_outcomes.py``), runs every action in our engine
and prints, per template:

* validity agreement (PHYRE's invalid flag against our illegal one);
* the solved flag's balanced accuracy over PHYRE-valid actions: the mean of the rate at which
  we solve PHYRE's solving actions and fail its failing ones (a PHYRE-valid action we call
  illegal counts as a disagreement);
* the end-position error (px) of every dynamic object and the ball, at the last frame PHYRE
  returned (step ``60 (n_frames - 1) + 1``; our last step when our run stopped earlier).

    python -m benchmarks.phyre_fidelity [--csv FILE] [--jobs 2] [--config JSON] [--plot F]

``--config`` overrides the family's solver settings for experiments, e.g.
``'{"iterations": 20, "collision_slop": 0.1}'`` (a JSON object of
:class:`puzzles.physics.Solver` fields, or of :class:`puzzles.physics.Physics` fields such as
``sleep_threshold``).
"""

from __future__ import annotations

import argparse
import json
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
from joblib import Parallel, delayed

from benchmarks.common import PHYRE_DEV_CSV, read_phyre_outcomes
from puzzles.families.phyre import FAMILY, BallAction
from puzzles.physics import Solver

STATUS = {"illegal": -1, "unsolved": 0, "solved": 1}


def featurized_names(puzzle) -> list[str]:
    r"""Our names of PHYRE's featurized objects: the scene's bodies but the four walls, in
    body order, then the ball."""
    return [o.name for o in puzzle.spec.objects[4:]] + [puzzle.physics.placement.name]


def _puzzle(task: str, solver: dict | None):
    puzzle = FAMILY.load_puzzle(task)
    if solver:
        solver = dict(solver)
        top = {k: solver.pop(k) for k in list(solver) if k in type(puzzle.physics).model_fields}
        fields = {**puzzle.physics.solver.model_dump(), **solver}
        physics = puzzle.physics.model_copy(update={"solver": Solver(**fields), **top})
        puzzle = type(puzzle)(puzzle.spec, action_space=FAMILY.action_space, physics=physics)
    return puzzle


def run_task(task: str, rows: list[dict], solver: dict | None,
             perturb: float = 0.0) -> list[dict]:
    r"""Our outcome of each row of one task: status, end-position errors, seconds; with
    ``perturb``, also our status when the ball starts ``perturb`` px to the right."""
    puzzle = _puzzle(task, solver)
    out = []
    for row in rows:
        action = BallAction(float(row["x"]), float(row["y"]), float(row["r"]))
        start = time.perf_counter()
        rollout = puzzle.run(action)
        seconds = time.perf_counter() - start
        errors = []
        if rollout.legal and row["end_objects"]:
            step = min(60 * (row["n_frames"] - 1) + 1, len(rollout.times) - 1)
            theirs = dict(zip(featurized_names(puzzle), row["end_objects"], strict=True))
            errors = [float(np.hypot(*(rollout.positions[step, i] - theirs[name][:2])))
                      for i, name in enumerate(rollout.names)]
        shifted = None
        if perturb:
            moved = BallAction(action.x + perturb / 255, action.y, action.r)
            shifted = STATUS[str(puzzle.run(moved, record=False).status)]
        out.append({"task": task, "template": row["template"], "real": row["status"],
                    "ours": STATUS[str(rollout.status)], "errors": errors, "seconds": seconds,
                    "shifted": shifted})
    return out


def no_action_solved(template: str) -> list[str]:
    r"""The tasks of ``template`` that our engine solves with no action (PHYRE's tasks are
    built to stay unsolved then)."""
    from puzzles.families.phyre import tasks

    return [t for t in tasks.task_ids(template)
            if FAMILY.load_puzzle(t).run(None, record=False).status == "solved"]


def balanced_accuracy(results: list[dict]) -> tuple[float, int, int]:
    r"""``(balanced accuracy, solving rows, failing rows)`` over PHYRE-valid rows."""
    solving = [r["ours"] == 1 for r in results if r["real"] == 1]
    failing = [r["ours"] == 0 for r in results if r["real"] == 0]
    rates = [np.mean(x) for x in (solving, failing) if x]
    return (float(np.mean(rates)) if rates else float("nan")), len(solving), len(failing)


def self_agreement(results: list[dict]) -> float:
    r"""How often our solved flag survives the perturbation, over PHYRE-valid rows that we
    simulate both ways (a floor for any engine's agreement with another)."""
    pairs = [(r["ours"], r["shifted"]) for r in results if r["shifted"] is not None
             and r["real"] != -1 and -1 not in (r["ours"], r["shifted"])]
    return float(np.mean([a == b for a, b in pairs])) if pairs else float("nan")


def summarise(results: list[dict]) -> dict:
    valid_agree = np.mean([(r["real"] == -1) == (r["ours"] == -1) for r in results])
    bacc, n_solve, n_fail = balanced_accuracy(results)
    errors = [e for r in results for e in r["errors"]]
    return {"rows": len(results), "validity": float(valid_agree), "balanced": bacc,
            "solving": n_solve, "failing": n_fail,
            "solve_rate": float(np.mean([r["ours"] == 1 for r in results if r["real"] == 1]
                                        or [np.nan])),
            "fail_rate": float(np.mean([r["ours"] == 0 for r in results if r["real"] == 0]
                                       or [np.nan])),
            "error_mean": float(np.mean(errors)) if errors else float("nan"),
            "error_median": float(np.median(errors)) if errors else float("nan"),
            "ms": 1000 * float(np.mean([r["seconds"] for r in results if r["ours"] != -1]
                                       or [np.nan]))}


def print_table(by_template: dict[str, dict], overall: dict) -> None:
    print("| template | rows | validity | solving rows: solved | failing rows: failed | "
          "balanced accuracy | end error mean / median (px) | ms per rollout |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name, s in [*sorted(by_template.items()), ("all", overall)]:
        print(f"| {name} | {s['rows']} | {100 * s['validity']:.1f}% | "
              f"{s['solving']}: {100 * s['solve_rate']:.0f}% | "
              f"{s['failing']}: {100 * s['fail_rate']:.0f}% | "
              f"**{100 * s['balanced']:.1f}%** | {s['error_mean']:.1f} / {s['error_median']:.1f} "
              f"| {s['ms']:.1f} |")


def plot(by_template: dict[str, dict], path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = sorted(by_template)
    fig, ax = plt.subplots(figsize=(9, 3.2))
    ax.bar(names, [100 * by_template[n]["balanced"] for n in names], color="#4c72b0")
    ax.axhline(90, color="k", lw=0.8, ls="--", label="target 90%")
    ax.set_ylabel("balanced accuracy (%)")
    ax.set_ylim(0, 100)
    ax.tick_params(axis="x", rotation=90)
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--csv", type=Path, default=PHYRE_DEV_CSV)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--config", type=json.loads, default=None)
    ap.add_argument("--templates", default=None, help="comma-separated templates (default all)")
    ap.add_argument("--status", type=int, default=None,
                    help="only rows of this real status (1 solving, 0 failing, -1 invalid)")
    ap.add_argument("--perturb", type=float, default=0.0,
                    help="also run each action with the ball this many px to the right (PHYRE "
                         "places whole pixels: use >= 1) and report how often our own outcome "
                         "stays the same")
    ap.add_argument("--no-action", action="store_true",
                    help="instead: run all 2,500 tasks with no action and list those we solve")
    ap.add_argument("--plot", default=None)
    ap.add_argument("--json", default=None, help="write the per-row results here")
    args = ap.parse_args()
    if args.no_action:
        from puzzles.families.phyre import tasks

        solved = [t for chunk in Parallel(n_jobs=args.jobs)(
            delayed(no_action_solved)(tpl) for tpl in tasks.templates()) for t in chunk]
        print(f"solved with no action: {len(solved)} of {len(tasks.task_ids())} tasks "
              f"(real PHYRE: none): {', '.join(solved)}")
        return
    if not args.csv.exists():
        raise SystemExit(f"{args.csv}: no such file (the real-PHYRE outcomes; see --csv)")
    rows = read_phyre_outcomes(args.csv)
    if args.templates:
        keep = set(args.templates.split(","))
        rows = [r for r in rows if r["template"] in keep]
    if args.status is not None:
        rows = [r for r in rows if r["status"] == args.status]
    by_task: dict[str, list[dict]] = defaultdict(list)
    for row in rows:
        by_task[row["task"]].append(row)
    start = time.perf_counter()
    chunks = Parallel(n_jobs=args.jobs)(delayed(run_task)(t, rs, args.config, args.perturb)
                                        for t, rs in by_task.items())
    results = [r for chunk in chunks for r in chunk]
    by_template = defaultdict(list)
    for r in results:
        by_template[r["template"]].append(r)
    table = {t: summarise(rs) for t, rs in by_template.items()}
    print(f"{len(results)} actions on {len(by_task)} tasks from {args.csv.name}, "
          f"solver {args.config or 'default'}, {time.perf_counter() - start:.0f} s\n")
    print_table(table, summarise(results))
    if args.perturb:
        print(f"\nour own solved flag with the ball moved {args.perturb:g} px: the same in "
              f"{100 * self_agreement(results):.1f}% of PHYRE-valid actions")
    if args.plot:
        plot(table, args.plot)
    if args.json:
        Path(args.json).write_text(json.dumps(results))


if __name__ == "__main__":
    main()
