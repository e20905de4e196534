r"""Does an imagined solution predict a real one on PHYRE? The mental noise, calibrated.

On the first ``--tasks-per-template`` tasks of each template of a training split (default
``cross:0:train``), ``--search`` legal actions (half uniform, half from the ball object prior)
find real solutions; the probe set is up to 10 of them, as many real failures within 2 px of
them (the near misses a search meets) and 10 other prior draws. Each probe is imagined in
``--worlds`` noisy worlds (:class:`~puzzles.noise.MentalSimulator`) under each noise setting.
The table gives, per setting:

* precision: of the probes that solved in every imagined world (what the agents act on at
  ``act_threshold = 0.99``), the share that solve for real;
* recall: of the real solutions, the share that solved in every imagined world;
* the same two for "solved in at least one world" (a one-world warm-up's 1.0).

    python -m research.phyre_imagination --tasks-per-template 2
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from dataclasses import replace

import numpy as np

from pik_kernel.agents.mental import mental_noise
from puzzles.families.phyre import FAMILY
from puzzles.families.phyre.tasks import first_tasks
from puzzles.noise import MentalSimulator, NoiseParams
from research.phyre_common import draws, nudged, parser

BASE = mental_noise()
SETTINGS = {
    "agents' default (SSUP's, positions halved)": BASE,
    "positions in PHYRE's px (x 256/600)": replace(
        BASE, position_static=BASE.position_static * 256 / 600,
        position_moving=BASE.position_moving * 256 / 600),
    "half of every level": NoiseParams(**{k: v / 2 for k, v in vars(BASE).items()}),
    "twice every level": NoiseParams(**{k: v * 2 for k, v in vars(BASE).items()}),
    "no collision noise": replace(BASE, collision_direction=0.0, collision_elasticity=0.0),
}


def probes(task: str, args: argparse.Namespace, rng: np.random.Generator):
    puzzle = FAMILY.load_puzzle(task)
    solved = [a for a in draws(puzzle, args.search, rng) if puzzle.run(a, record=False).solved]
    solved = solved[:10]
    near = []
    for a in solved:
        for _ in range(20):
            b = nudged(puzzle, a, 2.0, rng)
            if b is not None and not puzzle.run(b, record=False).solved:
                near.append(b)
                break
    others = puzzle.action_space.default_prior().sample_many(puzzle, 10, rng)
    actions = solved + near + others
    return puzzle, actions, [puzzle.run(a, record=False).solved for a in actions]


def main() -> None:
    args = parser(__doc__, search=300, worlds=3).parse_args()
    rng = np.random.default_rng(args.seed)
    tasks = first_tasks(args.split, args.tasks_per_template)
    tally = {name: defaultdict(int) for name in SETTINGS}
    n_probes = n_real = 0
    for task in tasks:
        puzzle, actions, real = probes(task, args, rng)
        n_probes += len(actions)
        n_real += sum(real)
        for name, noise in SETTINGS.items():
            sim = MentalSimulator(puzzle, noise, seed=args.seed)
            t = tally[name]
            for a, r in zip(actions, real, strict=True):
                k = sum(x.solved for x in sim.run_many(a, args.worlds, seed=0, record=False))
                t["all"] += k == args.worlds
                t["all_real"] += (k == args.worlds) and r
                t["any"] += k > 0
                t["any_real"] += (k > 0) and r
    print(f"{args.split}: {len(tasks)} tasks, {n_probes} probes, {n_real} real "
          f"solutions; {args.worlds} imagined worlds each\n")
    print("| noise | solved in all worlds | precision | recall | in any world | precision | "
          "recall |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name, t in tally.items():
        print(f"| {name} | {_cells(t, 'all', n_real)} | {_cells(t, 'any', n_real)} |")


def _cells(t: dict, key: str, n_real: int) -> str:
    """Count, precision and recall of one kind of imagined solution."""
    prec = t[f"{key}_real"] / t[key] if t[key] else float("nan")
    return f"{t[key]} | {100 * prec:.0f}% | {100 * t[f'{key}_real'] / max(n_real, 1):.0f}%"


if __name__ == "__main__":
    main()
