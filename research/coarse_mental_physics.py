"""Coarser imagined physics (``MentalConfig.substep_factor``): cost and fidelity, side by side.

    python -m research.coarse_mental_physics [--factors 1 2 3] [--worlds 8] [--actions 5]
        [--rounds 2] [--jobs 2]

For each of the 20 original levels this draws the candidate set of a Causal-PIK episode (seed
0, the defaults), runs every candidate in the true simulator and keeps up to ``--actions``
candidates that solve and as many legal ones that do not (as ``mental_fidelity.py`` does).
Each is imagined in ``--worlds`` noisy worlds of the agents' default mental simulator
(``MentalConfig()``: half SSUP's position noise, the settle rule) with each substep factor;
the factors take turns on the same rollouts, ``--rounds`` times, in one process per level.

The table gives, per factor: the time per imagined rollout, how often real solutions and real
failures solve the imagined worlds (a useful mental simulator keeps the first well above the
second), and how far each action's imagined success rate moves from factor 1's. For scale, the
row "1, other worlds" is factor 1 on another draw of noisy worlds (simulator seed 1): how far
the rates move with no change of physics at all.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
from joblib import Parallel, delayed

from pik_kernel.agents.bo_config import CausalPIKConfig
from pik_kernel.agents.mental import MentalConfig
from puzzles.families.vt.library import ORIGINAL_LEVELS, load_puzzle
from research.candidate_coverage import candidates

OTHER = "1, other worlds"


def _rates(sim, actions: list, worlds: int) -> list[float]:
    return [float(np.mean([sim.run(a, seed=s, record=False).solved for s in range(worlds)]))
            for a in actions]


def level_row(level: str, factors: list[int], worlds: int, n_actions: int,
              rounds: int) -> dict:
    puzzle = load_puzzle(level)
    acts = candidates(puzzle, CausalPIKConfig(), 0)
    runs = [puzzle.run(a, record=False) for a in acts]
    solving = [a for a, r in zip(acts, runs, strict=True) if r.solved][:n_actions]
    failing = [a for a, r in zip(acts, runs, strict=True) if r.legal and not r.solved][:n_actions]
    sims = {f: dataclasses.replace(MentalConfig(), substep_factor=f).simulator(puzzle, 0)
            for f in factors}
    sims[OTHER] = MentalConfig().simulator(puzzle, 1)
    factors = [*factors, OTHER]
    for sim in sims.values():  # noisy scenes drawn (and cached) before any timing
        [sim.scene(s) for s in range(worlds)]
    seconds = dict.fromkeys(factors, 0.0)
    rates: dict[int | str, tuple[list[float], list[float]]] = {}
    for _ in range(rounds):
        for f in factors:
            t = time.perf_counter()
            rates[f] = (_rates(sims[f], solving, worlds), _rates(sims[f], failing, worlds))
            seconds[f] += time.perf_counter() - t
    n = rounds * worlds * (len(solving) + len(failing))
    return {"level": level, "solving": len(solving), "failing": len(failing),
            "ms": {f: 1e3 * seconds[f] / max(n, 1) for f in factors}, "rates": rates}


def _mean(values: list[float]) -> float:
    return float(np.mean(values)) if values else float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--factors", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--worlds", type=int, default=8, help="noisy worlds per action")
    ap.add_argument("--actions", type=int, default=5, help="solving and failing actions each")
    ap.add_argument("--rounds", type=int, default=2, help="turns of the factors")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    factors = sorted(set(args.factors) | {1})
    rows = Parallel(n_jobs=args.jobs)(delayed(level_row)(lv, factors, args.worlds, args.actions,
                                                         args.rounds) for lv in ORIGINAL_LEVELS)
    print(f"{sum(r['solving'] for r in rows)} real solutions and {sum(r['failing'] for r in rows)}"
          f" real failures, {args.worlds} imagined worlds each, {args.rounds} rounds")
    print("| substep factor | ms per rollout | ratio to 1 | solutions solve | failures solve "
          "| mean change of an action's rate from factor 1 |")
    print("|---|---|---|---|---|---|")
    base_ms = _mean([r["ms"][1] for r in rows])
    factors.append(OTHER)
    for f in factors:
        ms = _mean([r["ms"][f] for r in rows])
        sol = _mean([x for r in rows for x in r["rates"][f][0]])
        fail = _mean([x for r in rows for x in r["rates"][f][1]])
        moved = _mean([abs(x - y) for r in rows for k in (0, 1)
                       for x, y in zip(r["rates"][f][k], r["rates"][1][k], strict=True)])
        print(f"| {f} | {ms:.2f} | {ms / base_ms:.3f} | {100 * sol:.0f} % | {100 * fail:.0f} % "
              f"| {100 * moved:.1f} points |")
    print("\nper level, solutions / failures solving the imagined worlds:")
    print("| level | " + " | ".join(f"factor {f}" for f in factors[:-1]) + f" | {OTHER} |")
    print("|---|" + "---|" * len(factors))
    for r in rows:
        cells = [f"{100 * _mean(r['rates'][f][0]):.0f} / {100 * _mean(r['rates'][f][1]):.0f} %"
                 .replace("nan", "–") for f in factors]
        print(f"| {r['level']} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
