r"""How often PHYRE candidates have any causal effect, per template, under effect definitions.

For the first task of every template in a split (default ``cross:0:train``, a training fold:
nothing here is chosen on test tasks), ``--actions`` uniform legal ball actions are simulated
exactly (:class:`~pik_kernel.effects.SimulatorEffects`) under each definition; the table gives
the share of actions with a non-zero effect on any dynamic object. A definition under which
nearly every action has no effect (or every action has one, whether or not the ball touches
anything) leaves the kernel nothing to tell actions apart by.

    python -m research.phyre_effects --actions 100
"""

from __future__ import annotations

import argparse
from collections import defaultdict

import numpy as np

from pik_kernel.action_space import TensorActionSpace
from pik_kernel.effects import EffectParams, SimulatorEffects
from puzzles.families.phyre import FAMILY
from puzzles.families.phyre.tasks import first_tasks

SCALE = 256 / 600  # PHYRE's scene against Virtual Tools'

DEFINITIONS = {
    "VT units, absolute": EffectParams(),
    "VT units, counterfactual": EffectParams(counterfactual=True),
    "PHYRE units, counterfactual": EffectParams(counterfactual=True, threshold=100 * SCALE,
                                                min_change=10 * SCALE, scale=100 * SCALE),
    "PHYRE units, counterfactual, 2 px": EffectParams(counterfactual=True,
                                                      threshold=100 * SCALE, min_change=2.0,
                                                      scale=100 * SCALE),
    "PHYRE units, counterfactual, 2 px, horizon 8 s": EffectParams(
        counterfactual=True, threshold=100 * SCALE, min_change=2.0, scale=100 * SCALE,
        horizon=8.0),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--split", default="cross:0:train")
    ap.add_argument("--actions", type=int, default=100)
    args = ap.parse_args()
    first = first_tasks(args.split, 1)
    share: dict[str, dict[str, float]] = defaultdict(dict)
    for task in first:
        template = task.partition(":")[0]
        puzzle = FAMILY.load_puzzle(task)
        space = TensorActionSpace(puzzle)
        actions, X = space.sobol_candidates(args.actions, seed=0, snap=0.0)
        for name, params in DEFINITIONS.items():
            e = SimulatorEffects(puzzle, space, params=params).effects_of(actions)
            share[template][name] = float((np.abs(e).sum(axis=(1, 2)) > 0).mean())
    names = list(DEFINITIONS)
    print(f"{args.split}: first task of each of {len(first)} templates, {args.actions} legal "
          "Sobol actions each; share of actions with any non-zero effect\n")
    print("| template | " + " | ".join(names) + " |")
    print("|---|" + "---:|" * len(names))
    for template, row in share.items():
        print(f"| {template} | " + " | ".join(f"{100 * row[n]:.0f}%" for n in names) + " |")
    print("| mean | " + " | ".join(
        f"{100 * np.mean([r[n] for r in share.values()]):.0f}%" for n in names) + " |")


if __name__ == "__main__":
    main()
