"""What the collision-noise callback costs a noisy mental rollout, per level.

    python benchmarks/collision_noise_cost.py [--levels Table_A,Bridge,Unsupport] [--actions 12]

For each level, ``--actions`` prior draws (the Causal-PIK prior, seed 0) are each run in 3
noisy worlds of :class:`~puzzles.noise.MentalSimulator` (the agents' default noise), once with
the real collision noise and once with a callback that only counts contacts (the scene noise
stays). The table gives milliseconds and callback calls per rollout for both, and their time
ratio. The two are not the same physics: unperturbed contacts come to rest sooner, so the
no-op runs fewer calls; the ratio bounds what a faster callback could save.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import puzzles.noise as noise
from pik_kernel.agents.bo_config import CausalPIKConfig
from pik_kernel.agents.mental import mental_noise
from puzzles.families.vt.library import load_puzzle

_REAL_NOISE = noise.collision_noise
_PAIRS = ((noise.COLTYPE_SOLID, noise.COLTYPE_SOLID), (noise.COLTYPE_PLACED, noise.COLTYPE_SOLID))


def _counting(calls: list[int], real: bool):
    """A ``collision_noise`` replacement that counts calls, with or without the real body."""

    def factory(params, rng, *, copy_first_point=False):
        body = _REAL_NOISE(params, rng, copy_first_point=copy_first_point)

        def install(sim):
            if real:
                body(sim)
            for pair in _PAIRS:
                handler = sim.space.add_collision_handler(*pair)
                inner = getattr(handler, "_noise_callback", None)

                def counted(a, space, data, _inner=inner):
                    calls[0] += 1
                    return _inner(a, space, data) if _inner is not None else 1

                handler._count_callback = noise.ffi.callback(noise._PRE_SOLVE, counted)
                handler._handler.preSolveFunc = handler._count_callback
        return install

    return factory


def measure(level: str, n_actions: int) -> dict[str, tuple[float, float]]:
    """``{"noise" | "no-op": (ms per rollout, calls per rollout)}`` on one level."""
    puzzle = load_puzzle(level)
    prior = CausalPIKConfig().candidates.prior
    actions = prior.sample_batch(puzzle, n_actions, np.random.default_rng(0))
    out = {}
    try:
        for name, real in (("noise", True), ("no-op", False)):
            calls = [0]
            noise.collision_noise = _counting(calls, real)
            sim = noise.MentalSimulator(puzzle, mental_noise(), seed=0)
            for j in range(3):
                sim.scene(100 + j)  # build the scenes outside the timing
            t = time.perf_counter()
            for a in actions:
                for j in range(3):
                    sim.run(a, seed=100 + j, record=False)
            n = 3 * len(actions)
            out[name] = (1000 * (time.perf_counter() - t) / n, calls[0] / n)
    finally:
        noise.collision_noise = _REAL_NOISE
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", default="Table_A,Bridge,Unsupport")
    ap.add_argument("--actions", type=int, default=12)
    args = ap.parse_args()
    print("| level | noise: ms / rollout | calls | no-op body: ms / rollout | calls | ratio |")
    print("|---|---|---|---|---|---|")
    for level in args.levels.split(","):
        m = measure(level, args.actions)
        (tn, cn), (t0, c0) = m["noise"], m["no-op"]
        print(f"| {level} | {tn:.1f} | {cn:.0f} | {t0:.1f} | {c0:.0f} | {tn / t0:.2f}x |")


if __name__ == "__main__":
    main()
