r"""Does the Causal-PIK kernel predict PHYRE's real outcomes better than RBF? Per template.

For the first ``--tasks-per-template`` test tasks of each template of the chosen cross folds'
test sets, ``--train`` actions (half from the ball object prior, half uniform legal) and
``--test`` held-out ones (the same mix, plus ``--near`` draws within 3 px of the training
actions, the near misses a search meets) are run for real and scored (the family's
objective). Each GP is fitted to the training scores as the agents fit theirs (BoTorch's
outcome standardisation; Causal-PIK: ``ScaleKernel(PhysicsInformedKernel)`` on the simulator's
effects in one fixed noisy scene, the family's effect definition; RBF: ``SingleTaskGP`` on the
unit encoding), and the table gives, per template and over all tasks:

* the held-out mean log predictive density of the real scores (higher is better);
* Spearman's correlation between the posterior mean and the real scores on the held-out set;
* the share of held-out actions with a non-zero effect.

    python -m research.phyre_kernel_fit --folds 0 1 --tasks-per-template 2
"""

from __future__ import annotations

import argparse
import math
import warnings
from collections import defaultdict

import numpy as np
import torch
from scipy.stats import spearmanr

from pik_kernel.action_space import TensorActionSpace
from pik_kernel.agents.causal_pik import CausalPIKAgent, RBFBOAgent
from pik_kernel.bench.phyre import PHYRE_NOISE, PhyreProtocol
from pik_kernel.effects import CachedEffects, make_effect_model
from pik_kernel.gp import fit_model
from puzzles.families.phyre import FAMILY
from puzzles.noise import NoiseParams
from puzzles.score import score
from research.phyre_common import draws, nudged, parser


def _near(puzzle, actions: list, n: int, rng: np.random.Generator) -> list:
    out = []
    while len(out) < n:
        b = nudged(puzzle, actions[int(rng.integers(len(actions)))], 3.0, rng)
        if b is not None:
            out.append(b)
    return out


def _fit_eval(agent, X, Y, Xt, Yt, effects, space) -> tuple[float, float]:
    model = fit_model(lambda x, y, likelihood: agent.make_model(x, y, effects, likelihood, space),
                      X, Y, robust=False, jitter=1e-3, min_noise=1e-2)
    with torch.no_grad():
        post = model.posterior(Xt, observation_noise=True)
        mean, var = post.mean.squeeze(-1), post.variance.squeeze(-1).clamp_min(1e-9)
    y = Yt.squeeze(-1)
    lpd = float((-0.5 * (torch.log(2 * math.pi * var) + (y - mean) ** 2 / var)).mean())
    constant = float(y.std()) == 0 or float(mean.std()) == 0
    rho = 0.0 if constant else float(spearmanr(mean.numpy(), y.numpy()).statistic)
    return lpd, rho


def task_row(task: str, args: argparse.Namespace, rng: np.random.Generator) -> dict:
    puzzle = FAMILY.load_puzzle(task)
    space = TensorActionSpace(puzzle)
    train = draws(puzzle, args.train, rng)
    test = draws(puzzle, args.test, rng) + _near(puzzle, train, args.near, rng)
    X, Xt = space.encode(train), space.encode(test)
    Y = torch.tensor([[score(puzzle, puzzle.run(a))] for a in train], dtype=X.dtype)
    Yt = torch.tensor([[score(puzzle, puzzle.run(a))] for a in test], dtype=X.dtype)
    effects = CachedEffects(make_effect_model("simulator", puzzle, space, seed=0, noise=NoiseParams(
        **{**PHYRE_NOISE, "collision_direction": 0.0, "collision_elasticity": 0.0})))
    row = {"task": task, "moved": float((effects(Xt).abs().sum((-1, -2)) > 0).double().mean())}
    with torch.random.fork_rng():
        torch.manual_seed(0)
        for name, agent in (("kernel", CausalPIKAgent()), ("rbf", RBFBOAgent())):
            row[name] = _fit_eval(agent, X, Y, Xt, Yt, effects, space)
    return row


def main() -> None:
    ap = parser(__doc__, split=False, train=10, test=40, near=20)
    ap.add_argument("--folds", nargs="+", type=int, default=[0, 1])
    args = ap.parse_args()
    warnings.simplefilter("ignore")  # gpytorch's numerical warnings, once per fit
    rng = np.random.default_rng(args.seed)
    tasks = PhyreProtocol("cross", tuple(args.folds), args.tasks_per_template).all_tasks()
    rows = [task_row(t, args, rng) for t in tasks]
    by: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        by[r["task"][:5]].append(r)
    print(f"cross folds {args.folds}: {len(rows)} test tasks; {args.train} training actions, "
          f"{args.test + args.near} held out per task\n")
    print("| template | tasks | with effect | log density: kernel | RBF | kernel's higher | "
          "Spearman: kernel | RBF |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name, group in [*sorted(by.items()), ("all", rows)]:
        m = {k: np.median([r[k][0] for r in group]) for k in ("kernel", "rbf")}
        s = {k: np.mean([r[k][1] for r in group]) for k in ("kernel", "rbf")}
        wins = np.mean([r["kernel"][0] > r["rbf"][0] for r in group])
        moved = np.mean([r["moved"] for r in group])
        print(f"| {name} | {len(group)} | {100 * moved:.0f}% | {m['kernel']:.2f} | "
              f"{m['rbf']:.2f} | {100 * wins:.0f}% | {s['kernel']:.2f} | {s['rbf']:.2f} |")
    print("\nLog density: the median over tasks of the held-out mean log predictive density "
          "(a few overconfident fits reach -1e5, so the mean says little); kernel's higher: "
          "the share of tasks where the kernel's is higher; Spearman: the mean over tasks "
          "(0 where a prediction or the scores are constant).")


if __name__ == "__main__":
    main()
