"""How often an imagined world solves a level with no action at all, per collision-noise level.

    python -m research.no_action_worlds [--directions 0.2,0.15,0.1,0.05] [--worlds 8]
        [--levels all] [--noise JSON]

Each level's no-action rollout is run in ``--worlds`` noisy worlds of
:class:`~puzzles.noise.MentalSimulator` for every collision-direction sd in ``--directions``
(rad), the other noise fields from ``--noise`` (default: the published SSUP preset's
collision-only noise, elasticity sd 0.2). A level that solves itself in imagination gives every
proposal the full reward, so an agent that acts on a simulated-value threshold acts on its
first proposal there.
"""

from __future__ import annotations

import argparse
import dataclasses
import json

import numpy as np

from pik_kernel.agents.ssup import SSUPConfig
from puzzles.families.vt.library import ORIGINAL_LEVELS, load_puzzle
from puzzles.noise import MentalSimulator


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--directions", default="0.2,0.15,0.1,0.05")
    ap.add_argument("--worlds", type=int, default=8)
    ap.add_argument("--levels", default="all")
    ap.add_argument("--noise", default=None, help="NoiseParams fields (JSON) to override")
    args = ap.parse_args()
    base = dataclasses.replace(SSUPConfig.published().mental.noise,
                               **json.loads(args.noise or "{}"))
    directions = [float(d) for d in args.directions.split(",")]
    levels = ORIGINAL_LEVELS if args.levels == "all" else args.levels.split(",")
    print(f"noise {base}; {args.worlds} worlds per cell: fraction solved with no action")
    print("| level | " + " | ".join(f"{d:g} rad" for d in directions) + " |")
    print("|---|" + "---|" * len(directions))
    for level in levels:
        puzzle = load_puzzle(level)
        cells = []
        for d in directions:
            sim = MentalSimulator(puzzle, dataclasses.replace(base, collision_direction=d),
                                  seed=7)
            cells.append(np.mean([sim.baseline(s).solved for s in range(args.worlds)]))
        print(f"| {level} | " + " | ".join(f"{c:.2f}" for c in cells) + " |", flush=True)


if __name__ == "__main__":
    main()
