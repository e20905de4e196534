"""Median decision time per attempt of each agent, measured side by side in one process.

    python benchmarks/decision_time.py [--levels Basic,Catapult,Gap] [--seeds 2]
                                       [--agents causal-pik,causal-pik-oracle]

Agents take turns on the same (level, seed) episodes, so load on a shared machine hits them
alike. Prints, per agent, the median decision time of all attempts, of first attempts (which
pay for set-up, e.g. Causal-PIK's candidate effects) and of later ones.
"""

from __future__ import annotations

import argparse

from decision_stats import print_table  # benchmarks/ is the script's folder

from pik_kernel.bench import agent_factory, build_agent
from puzzles.families.vt.library import load_puzzle

AGENTS = ("causal-pik", "causal-pik-oracle", "causal-pik-paper", "rbf", "ssup", "random")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", default="Basic,Catapult,Gap")
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--agents", default=",".join(AGENTS))
    args = ap.parse_args()
    names = args.agents.split(",")
    agents = {name: build_agent(agent_factory(name)) for name in names}
    times: dict[str, list[list[float]]] = {name: [] for name in names}
    for level in args.levels.split(","):
        for seed in range(args.first_seed, args.first_seed + args.seeds):
            for name, agent in agents.items():
                episode = agent.solve(load_puzzle(level), max_attempts=10, seed=seed)
                times[name].append([a.decision_time for a in episode.attempts])
    print_table({name: [e for e in eps if e] for name, eps in times.items()})


if __name__ == "__main__":
    main()
