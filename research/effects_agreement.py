"""Do the network's effects agree with the simulator's? Per original level, side by side.

    python -m research.effects_agreement [--actions 500] [--seed 0]
    python -m research.effects_agreement --family phyre --split cross:0:test
                                           [--weights phyre-cross-0] [--tasks-per-template 2]

(``--family phyre``: the first ``--tasks-per-template`` tasks of each template of a fold's
test split, with the fold's weights by default; see ``dynamics_prediction.py``.)

Per level, ``--actions`` random legal placements (the uniform prior) get their effects from
:class:`NetworkEffects` (the shipped weights) and from the exact :class:`SimulatorEffects`.
Per object and action:

* ``cos``: the mean cosine between the two effect vectors where both say the object moves;
* ``both``: how many object-actions both call moved; ``net only`` / ``sim only``: moved by
  one model and not the other;
* ``unmoved``: of the object-actions the simulator calls unmoved, the share the network also
  calls unmoved;
* ``K corr``: the Pearson correlation of the off-diagonal entries of the two kernel matrices
  (``PhysicsInformedKernel`` at its initial hyperparameters) over the level's actions.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from pik_kernel.action_space import TensorActionSpace
from pik_kernel.effects import LookupEffects, SimulatorEffects
from pik_kernel.effects.network import NetworkEffects
from pik_kernel.kernels import PhysicsInformedKernel
from puzzles.actions import UniformPrior
from puzzles.families import get_family
from research.dynamics_prediction import puzzles_and_weights


def kernel_matrix(effects: np.ndarray) -> np.ndarray:
    table = torch.tensor(effects)
    index = torch.arange(len(effects), dtype=torch.float64)[:, None]
    kernel = PhysicsInformedKernel(LookupEffects(table)).double()
    with torch.no_grad():
        return kernel(index, index).to_dense().numpy()


def agreement(net: np.ndarray, sim: np.ndarray) -> dict:
    moved_n = np.linalg.norm(net, axis=-1) > 0
    moved_s = np.linalg.norm(sim, axis=-1) > 0
    both = moved_n & moved_s
    cos = (net * sim).sum(-1)[both] / (np.linalg.norm(net, axis=-1)[both]
                                        * np.linalg.norm(sim, axis=-1)[both])
    kn, ks = kernel_matrix(net), kernel_matrix(sim)
    off = ~np.eye(len(kn), dtype=bool)
    a, b = kn[off], ks[off]
    corr = float(np.corrcoef(a, b)[0, 1]) if a.std() > 0 and b.std() > 0 else float("nan")
    return {"cos": float(cos.mean()) if len(cos) else float("nan"), "both": int(both.sum()),
            "net_only": int((moved_n & ~moved_s).sum()),
            "sim_only": int((moved_s & ~moved_n).sum()),
            "unmoved": float((~moved_n[~moved_s]).mean()) if (~moved_s).any() else float("nan"),
            "corr": corr}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--actions", type=int, default=500)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--family", default="vt")
    ap.add_argument("--split", default="test")
    ap.add_argument("--weights", default=None)
    ap.add_argument("--tasks-per-template", type=int, default=2)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    names, weights = puzzles_and_weights(args.family, args.split, args.weights,
                                         args.tasks_per_template)
    fam = get_family(args.family)
    rows = []
    print(f"weights: {weights}")
    print(f"{'level':<14}{'cos':>6}{'both':>7}{'net only':>10}{'sim only':>10}{'unmoved':>9}"
          f"{'K corr':>8}")
    for i, name in enumerate(names):
        puzzle = fam.load_puzzle(name)
        space = TensorActionSpace(puzzle)
        rng = np.random.default_rng(args.seed + i)
        actions = UniformPrior().sample_many(puzzle, args.actions, rng)
        X = space.encode(actions)
        net = NetworkEffects.pretrained(weights, puzzle)(X).numpy()
        sim = SimulatorEffects(puzzle, space)(X).numpy()
        r = agreement(net, sim)
        rows.append(r)
        print(f"{name:<14}{r['cos']:>6.2f}{r['both']:>7}{r['net_only']:>10}{r['sim_only']:>10}"
              f"{r['unmoved']:>9.2f}{r['corr']:>8.2f}")
    both = np.array([r["both"] for r in rows])
    cos = np.array([r["cos"] for r in rows])
    ok = both > 0
    print(f"{'mean':<14}{np.average(cos[ok], weights=both[ok]):>6.2f}{both.sum():>7}"
          f"{sum(r['net_only'] for r in rows):>10}{sum(r['sim_only'] for r in rows):>10}"
          f"{np.nanmean([r['unmoved'] for r in rows]):>9.2f}"
          f"{np.nanmean([r['corr'] for r in rows]):>8.2f}")
    print("cos: mean over all object-actions both models call moved (weighted by 'both')")


if __name__ == "__main__":
    main()
