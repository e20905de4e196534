"""What the collision-noise callback costs a noisy mental rollout, compiled and in Python.

    python -m benchmarks.collision_noise_cost [--levels all] [--actions 6] [--samples 3]

For each level, ``--actions`` prior draws (the Causal-PIK prior, seed 0) are each run in
``--samples`` noisy worlds of the agents' default mental simulator three ways, taking turns
action by action so that load on a shared machine hits them alike:

* ``python``: the collision noise through the Python ``pre_solve`` callback;
* ``compiled``: the same noise through the compiled callback (``puzzles._native._collision_noise``);
* ``no contact noise``: the same noisy scenes with collision noise off (a different physics:
  unperturbed contacts come to rest sooner), a bound on what any callback could save.

The table gives milliseconds per rollout and the ratios; ``same`` counts the rollouts in which
the Python and compiled callbacks gave bit-identical trajectories (they should: all).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from benchmarks.common import levels as family_levels
from pik_kernel.agents.bo_config import CausalPIKConfig
from pik_kernel.agents.mental import mental_noise
from puzzles.families.vt.library import load_puzzle
from puzzles.noise import MentalSimulator, collision_noise

WAYS = ("python", "compiled", "no contact noise")


def _run(sim: MentalSimulator, action, sample: int, way: str):
    entropy = sim._resolve((sim.seed, sample))  # the sample as MentalSimulator.run draws it
    scene_rng, rng = sim._generators(entropy)
    scene = sim._scene(entropy, scene_rng)
    if way == "no contact noise":
        return sim.puzzle.run(action, spec=scene, settle=sim.settle)
    hook = collision_noise(sim.params, rng, compiled=way == "compiled")
    return sim.puzzle.run(action, spec=scene, on_build=hook, settle=sim.settle)


def _same(a, b) -> bool:
    return (a.status == b.status and a.time == b.time
            and np.array_equal(a.positions, b.positions))


def measure(level: str, n_actions: int, n_samples: int) -> tuple[dict[str, float], int, int]:
    """``({way: ms per rollout}, identical rollouts, rollouts)`` on one level."""
    puzzle = load_puzzle(level)
    config = CausalPIKConfig()
    actions = config.candidates.prior.sample_batch(puzzle, n_actions, np.random.default_rng(0))
    sim = config.mental.simulator(puzzle, 0)
    for j in range(n_samples):
        sim.scene(100 + j)  # build the scenes outside the timing
    spent = dict.fromkeys(WAYS, 0.0)
    same = 0
    for a in actions:
        for j in range(n_samples):
            runs = {}
            for way in WAYS:
                t = time.perf_counter()
                runs[way] = _run(sim, a, 100 + j, way)
                spent[way] += time.perf_counter() - t
            same += _same(runs["python"], runs["compiled"])
    n = n_actions * n_samples
    return {w: 1000 * s / n for w, s in spent.items()}, same, n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", default="all")
    ap.add_argument("--actions", type=int, default=6)
    ap.add_argument("--samples", type=int, default=3)
    args = ap.parse_args()
    levels = family_levels(args.levels)
    assert mental_noise().collision_noise
    print("| level | python (ms) | compiled (ms) | no contact noise (ms) | python / compiled "
          "| same |")
    print("|---|---|---|---|---|---|")
    total = dict.fromkeys(WAYS, 0.0)
    same_all = n_all = 0
    for level in levels:
        ms, same, n = measure(level, args.actions, args.samples)
        for w in WAYS:
            total[w] += ms[w] * n
        same_all, n_all = same_all + same, n_all + n
        print(f"| {level} | {ms['python']:.1f} | {ms['compiled']:.1f} | "
              f"{ms['no contact noise']:.1f} | {ms['python'] / ms['compiled']:.2f}x | "
              f"{same}/{n} |")
    t = {w: v / n_all for w, v in total.items()}
    print(f"| **all** | {t['python']:.1f} | {t['compiled']:.1f} | {t['no contact noise']:.1f} | "
          f"{t['python'] / t['compiled']:.2f}x | {same_all}/{n_all} |")


if __name__ == "__main__":
    main()
