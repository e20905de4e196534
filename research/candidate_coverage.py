"""How many of an episode's candidate actions solve each level (true simulator).

    python -m research.candidate_coverage [--seed 0] [--markdown docs/coverage.md]

No acquisition function can pick a solution that is not among the candidates. For each of
the 20 original levels this draws the candidate set of a Causal-PIK episode two ways, the
paper's loop (500 Sobol points, illegal ones dropped) and the defaults (250 Sobol points and 250
object-prior draws, illegal ones snapped onto surfaces), runs every candidate once in the true
simulator and prints how many are legal and how many solve the level.
"""

from __future__ import annotations

import argparse

import numpy as np

from pik_kernel.action_space import TensorActionSpace
from pik_kernel.agents.bo_config import CausalPIKConfig
from puzzles.families.vt.library import ORIGINAL_LEVELS, load_puzzle


def candidates(puzzle, config: CausalPIKConfig, seed: int) -> list:
    """The candidate set :class:`~pik_kernel.agents.causal_pik.BOAgent` draws (before the
    episode's prior points, so the prior draws use a generator of their own)."""
    space, c = TensorActionSpace(puzzle), config.candidates
    actions, _ = space.sobol_candidates(c.num_candidates, seed=seed, snap=c.snap)
    if c.prior_candidates:
        rng = np.random.default_rng(seed)
        actions = actions + c.prior.sample_batch(puzzle, c.prior_candidates, rng)
    return actions


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--markdown", help="also write the table to this file")
    args = ap.parse_args()
    configs = {"paper loop": CausalPIKConfig.paper(), "defaults": CausalPIKConfig()}
    rows = ["| level | " + " | ".join(f"{k}: solving / legal" for k in configs) + " |",
            "|---|" + "---|" * len(configs)]
    for level in ORIGINAL_LEVELS:
        puzzle = load_puzzle(level)
        cells = []
        for config in configs.values():
            acts = candidates(puzzle, config, args.seed)
            solving = sum(puzzle.run(a, record=False).solved for a in acts)
            cells.append(f"{solving} / {len(acts)}")
        rows.append(f"| {level} | " + " | ".join(cells) + " |")
        print(rows[-1], flush=True)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
