"""Where the published SSUP's first attempts lie against where an SSUP prior draws, by region.

    python -m research.prior_regions --level Prevention_A --box 455 505 300 400
        [--box XMIN XMAX YMIN YMAX ...] [--config '{"sampling": {...}}'] [--draws 600]
        [--reference ../shared/reference]

For one level this counts, in each ``--box`` (px, the level's coordinates, y up), the share
of the published SSUP runs' first placements (``ssup_full.csv``) and the share of
``--draws`` draws of the object prior of ``SSUPConfig.reproduction()`` (with the sampling
fields of ``--config`` changed, e.g. ``'{"sampling": {"prior_reach": 100}}'``), and how often
the published placements in the box solve in the true engine.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from pik_kernel.agents.ssup import SSUPAgent, SSUPConfig
from puzzles.families.vt.library import load_puzzle, reference_dir
from research.published_first_attempts import published_first_runs


def _inside(points: np.ndarray, box: list[float]) -> np.ndarray:
    x0, x1, y0, y1 = box
    return ((points[:, 0] >= x0) & (points[:, 0] <= x1)
            & (points[:, 1] >= y0) & (points[:, 1] < y1))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--level", required=True)
    ap.add_argument("--box", nargs=4, type=float, action="append", required=True,
                    metavar=("XMIN", "XMAX", "YMIN", "YMAX"))
    ap.add_argument("--config", default="{}", help="JSON: {'sampling': {field: value}}")
    ap.add_argument("--draws", type=int, default=600)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--reference", type=Path, default=None)
    args = ap.parse_args()
    ref = args.reference or reference_dir()
    if ref is None:
        raise SystemExit("no reference folder: pass --reference ../shared/reference")
    config = SSUPConfig.reproduction()
    sampling = dataclasses.replace(config.sampling, **json.loads(args.config).get("sampling", {}))
    prior = SSUPAgent(dataclasses.replace(config, sampling=sampling)).prior
    puzzle = load_puzzle(args.level)
    rng = np.random.default_rng(args.seed)
    drawn = np.array([(a.x, a.y) for a in prior.sample_many(puzzle, args.draws, rng)])
    runs = published_first_runs(Path(ref))[args.level]
    published = np.array([(x, y) for _, x, y, _ in runs])
    solved = np.array([puzzle.run((t, x, y), record=False).solved for t, x, y, _ in runs])
    print(f"{args.level}: {len(runs)} published first attempts, {args.draws} prior draws")
    print("| box x, y (px) | published first attempts | of them solve (true engine) "
          "| prior draws |")
    print("|---|---|---|---|")
    for box in args.box:
        pub, ours = _inside(published, box), _inside(drawn, box)
        rate = f"{100 * solved[pub].mean():.0f} %" if pub.any() else "–"
        print(f"| {box[0]:g}-{box[1]:g}, {box[2]:g}-{box[3]:g} | {100 * pub.mean():.0f} % "
              f"| {rate} | {100 * ours.mean():.0f} % |")


if __name__ == "__main__":
    main()
