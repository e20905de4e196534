"""Effects of 500 candidates: the dynamics network against simulating them, side by side.

    python -m benchmarks.effects_speed [--candidates 500] [--repeats 5] [--threads 1]

Per original level, the same ``--candidates`` legal Sobol placements get their effects from
:class:`NetworkEffects` (the shipped weights) and from :class:`SimulatorEffects` as Causal-PIK's
oracle row builds it (one fixed noisy scene, 6 s rollouts), in alternation, ``--repeats`` times
each; the table gives the median seconds of each and their ratio. ``--threads`` is torch's
thread count (an episode runs with 1).
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch

from pik_kernel.action_space import TensorActionSpace
from pik_kernel.agents.bo_config import EffectsConfig
from pik_kernel.effects import SimulatorEffects
from pik_kernel.effects.network import NetworkEffects
from puzzles.families import get_family


def timed(fn, X) -> float:
    t = time.perf_counter()
    fn(X)
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--candidates", type=int, default=500)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    fam = get_family("vt")
    noise = EffectsConfig().noise
    nets, sims = [], []
    print(f"{'level':<14}{'network s':>10}{'simulator s':>12}{'ratio':>8}")
    for name in fam.puzzle_names("test"):
        puzzle = fam.load_puzzle(name)
        space = TensorActionSpace(puzzle)
        _, X = space.sobol_candidates(4 * args.candidates, seed=0)
        X = X[:args.candidates]
        net = NetworkEffects.pretrained("vt", puzzle)
        sim = SimulatorEffects(puzzle, space, noise=noise)
        net(X[:8])  # warm-up
        tn, ts = [], []
        for _ in range(args.repeats):
            tn.append(timed(net, X))
            ts.append(timed(sim, X))
        n, s = statistics.median(tn), statistics.median(ts)
        nets.append(n)
        sims.append(s)
        print(f"{name:<14}{n:>10.3f}{s:>12.3f}{s / n:>8.0f}")
    n, s = statistics.median(nets), statistics.median(sims)
    print(f"{'median':<14}{n:>10.3f}{s:>12.3f}{s / n:>8.0f}   ({len(X)} candidates, "
          f"{args.threads} torch thread(s))")


if __name__ == "__main__":
    main()
