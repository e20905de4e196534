"""How well the noisy mental simulator tells real solutions from real failures, per level.

    python -m research.mental_fidelity [--worlds 20] [--actions 5] [--noise JSON] [--markdown F]

For each of the 20 original levels this draws the candidate set of a Causal-PIK episode
(seed 0, the defaults), runs every candidate once in the true simulator, and takes up to
``--actions`` candidates that solve and as many legal ones that do not. Each is then run in
``--worlds`` noisy worlds of :class:`~puzzles.noise.MentalSimulator` (SSUP's noise, or
``NoiseParams`` fields overridden by ``--noise``, e.g. ``'{"position_moving": 2.5}'``), and the
table gives: how often doing nothing solves an imagined world, and how often a real solution
and a real failure solve the imagined worlds. A mental simulator useful for choosing actions
has the second well above the third.
"""

from __future__ import annotations

import argparse
import dataclasses
import json

import numpy as np
from joblib import Parallel, delayed

from pik_kernel.agents.bo_config import CausalPIKConfig
from puzzles.families.vt.library import ORIGINAL_LEVELS, load_puzzle
from puzzles.noise import MentalSimulator, NoiseParams
from research.candidate_coverage import candidates


def solve_rate(sim: MentalSimulator, actions: list, worlds: int) -> float:
    """Fraction of (action, world) pairs whose mental rollout solves; nan without actions."""
    runs = [sim.run(a, seed=s, record=False).solved for a in actions for s in range(worlds)]
    return float(np.mean(runs)) if runs else float("nan")


def level_row(level: str, worlds: int, n_actions: int, seed: int, noise: NoiseParams) -> dict:
    puzzle = load_puzzle(level)
    acts = candidates(puzzle, CausalPIKConfig(), seed)
    runs = [puzzle.run(a, record=False) for a in acts]
    solving = [a for a, r in zip(acts, runs) if r.solved][:n_actions]
    failing = [a for a, r in zip(acts, runs) if r.legal and not r.solved][:n_actions]
    row = {"level": level, "solving": len(solving)}
    sim = MentalSimulator(puzzle, noise, seed=seed)
    row["nothing"] = float(np.mean([sim.baseline(s).solved for s in range(worlds)]))
    row["solution"] = solve_rate(sim, solving, worlds)
    row["failure"] = solve_rate(sim, failing, worlds)
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=20, help="noisy worlds per action")
    ap.add_argument("--actions", type=int, default=5, help="solving and failing actions each")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=-1)
    ap.add_argument("--noise", default="{}", help="JSON object of NoiseParams fields to change")
    ap.add_argument("--markdown", help="also write the table to this file")
    args = ap.parse_args()
    noise = dataclasses.replace(NoiseParams(), **json.loads(args.noise))
    rows = Parallel(n_jobs=args.jobs)(delayed(level_row)(lv, args.worlds, args.actions, args.seed,
                                                         noise) for lv in ORIGINAL_LEVELS)
    keys = [k for k in rows[0] if k not in ("level", "solving")]
    lines = ["| level | solutions tried | " + " | ".join(keys) + " |",
             "|---|---|" + "---|" * len(keys)]
    for r in rows:
        lines.append(f"| {r['level']} | {r['solving']} | "
                     + " | ".join("–" if np.isnan(r[k]) else f"{100 * r[k]:.0f} %" for k in keys)
                     + " |")
    means = [np.nanmean([r[k] for r in rows]) for k in keys]
    lines.append("| mean | | " + " | ".join(f"{100 * m:.0f} %" for m in means) + " |")
    print("\n".join(lines))
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
