"""The posterior figure (the Causal-PIK paper's Figure 5) for the docs.

For each level, the GP posterior mean score over the puzzle's action space, one map per category
(per tool, over the placement point ``(x, y)``, for Virtual Tools), after the same two observed
placements (:data:`pik_kernel.posterior.DEFAULT_OBSERVATIONS`: a near success
and a failure, run and scored in the real puzzle), with the Physics-Informed kernel (Causal-PIK's
GP) above the RBF kernel (RBF-BO's GP). Writes ``docs/img/posterior_<level>.png``.

    .venv/bin/python -m research.posterior_figure                      # Basic and Catapult
    .venv/bin/python -m research.posterior_figure Basic --grid 60 --out /tmp

Runtime (grid 40, one process, torch on one thread, on a 2-core machine shared with a running
benchmark): about 12 s for Basic and 20 s for Catapult (wall clock, ~35 s of CPU for both),
almost all of it simulating the effects of every legal grid cell of every tool once (at most
``3 x 40 x 40`` placements, 6 s of simulated time each; ~3200 are legal).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from pik_kernel.posterior import (
    DEFAULT_OBSERVATIONS,
    default_observations,
    make_effects,
    plot_posterior_maps,
    posterior_maps,
)
from puzzles.families.vt.library import load_puzzle

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> None:
    """Write one posterior figure per level and print a summary of each map."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("levels", nargs="*", default=sorted(DEFAULT_OBSERVATIONS),
                        help=f"levels with default observations: {sorted(DEFAULT_OBSERVATIONS)}")
    parser.add_argument("--grid", type=int, default=40, help="cells per side (default 40)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the fit and effect scene")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "img", help="folder")
    args = parser.parse_args(argv)
    for level in args.levels:
        t0 = time.perf_counter()
        puzzle = load_puzzle(level)
        obs = default_observations(puzzle)
        effects = make_effects(puzzle, seed=args.seed)
        maps = {k: posterior_maps(puzzle, obs, k, args.grid, seed=args.seed,
                                  effects=effects if k == "pik" else None)
                for k in ("pik", "rbf")}
        path = plot_posterior_maps(puzzle, obs, args.out / f"posterior_{level.lower()}.png",
                                   maps=maps)
        space = puzzle.action_space
        print(f"{level}: observations " + ", ".join(
            f"{space.categories[c]} ({v[0]:.0f}, {v[1]:.0f}) -> {s:.3f}"
            for (c, v), s in ((space.split(a), s) for a, s in obs)))
        for k, by_category in maps.items():
            stats = ", ".join(f"{c} [{np.nanmin(m.mean):.2f}, {np.nanmax(m.mean):.2f}]"
                              for c, m in by_category.items())
            print(f"  {k}: mean range per category: {stats}")
        print(f"  {effects.model.simulations} effect simulations; wrote {path} "
              f"in {time.perf_counter() - t0:.1f} s", flush=True)


if __name__ == "__main__":
    main()
