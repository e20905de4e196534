r"""Speed of two source trees side by side: the same workloads, alternating, in one run.

A refactor must not make the engine or the agents slower. This runs each workload in a fresh
process per tree (``PYTHONPATH=<tree>/src``), alternating the trees for ``--rounds`` rounds so
that the load of a shared machine hits both alike, and prints the median seconds of each and
their ratio (new / old).

Workloads (each prints its own seconds):

* ``rollouts``: real rollouts of seeded random legal placements on five levels (3 times);
* ``legality``: the fast legality check of many placements (``Puzzle.legal_mask``);
* ``mental``: noisy mental rollouts (with the settle rule);
* ``phyre``: real rollouts of seeded legal ball placements on 30 PHYRE tasks;
* ``decisions``: the summed decision time of Causal-PIK, RBF and SSUP episodes;
* ``causal-pik``: the summed decision time of default Causal-PIK episodes (network effects)
  on four levels;
* ``episodes``: the summed wall time of default Causal-PIK episodes run as ``pik-bench``'s
  workers run them (``run_one``), on the 20 original levels, seed 100.

    python -m benchmarks.compare_trees OLD_TREE NEW_TREE [--rounds 5]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
from pathlib import Path

LEVELS = ("Basic", "Catapult", "Towers_A", "Unbox", "Launch_B")

WORKLOADS = {
    "rollouts": """
import time, numpy as np
from puzzles.families.vt.library import load_puzzle
try:  # where the tree keeps it (before the object prior moved: puzzles.families.vt.priors)
    from puzzles.priors import uniform_legal
except ImportError:
    from puzzles.families.vt.priors import uniform_legal
puzzles = [load_puzzle(n) for n in {levels}]
acts = [[uniform_legal(p, np.random.default_rng(i)) for i in range(12)] for p in puzzles]
t = time.perf_counter()
for _ in range(3):
    for p, a in zip(puzzles, acts):
        for x in a:
            p.run(x)
print(time.perf_counter() - t)
""",
    "legality": """
import time, numpy as np
from puzzles.families.vt.library import load_puzzle
puzzles = [load_puzzle(n) for n in {levels}]
rng = np.random.default_rng(0)
acts = [[(p.tool_names[i % 3], float(x), float(y)) for i, (x, y) in
         enumerate(rng.uniform(0, 600, (3000, 2)))] for p in puzzles]
for p in puzzles:
    p.legal_mask(acts[0][:1])
t = time.perf_counter()
for p, a in zip(puzzles, acts):
    p.legal_mask(a)
print(time.perf_counter() - t)
""",
    "mental": """
import time, numpy as np
from dataclasses import replace
from puzzles.families.vt.library import load_puzzle
from puzzles.noise import MentalSimulator, NoiseParams
try:  # where the tree keeps it (before the object prior moved: puzzles.families.vt.priors)
    from puzzles.priors import uniform_legal
except ImportError:
    from puzzles.families.vt.priors import uniform_legal
from puzzles.rollout import SettleRule
puzzles = [load_puzzle(n) for n in {levels}]
noise = replace(NoiseParams(), position_static=2.5, position_moving=2.5)
sims = [MentalSimulator(p, noise, seed=0, settle=SettleRule()) for p in puzzles]
acts = [[uniform_legal(p, np.random.default_rng(i)) for i in range(4)] for p in puzzles]
t = time.perf_counter()
for s, a in zip(sims, acts):
    for x in a:
        for k in range(3):
            s.run(x, seed=k)
print(time.perf_counter() - t)
""",
    "phyre": """
import time, numpy as np
from puzzles.families import get_family
family = get_family("phyre")
puzzles = [family.load_puzzle(n) for n in family.puzzle_names()[:120:4]]
acts = [[a for a in p.action_space.sample(40, np.random.default_rng(0)) if p.is_legal(a)][:10]
        for p in puzzles]
t = time.perf_counter()
for p, a in zip(puzzles, acts):
    for x in a:
        p.run(x)
print(time.perf_counter() - t)
""",
    "decisions": """
import warnings
warnings.simplefilter("ignore")
from puzzles.families.vt.library import load_puzzle
from pik_kernel.agents import CausalPIKAgent, RBFBOAgent, SSUPAgent
total = 0.0
for level in ("Basic", "Catapult", "Unbox"):
    for agent in (CausalPIKAgent(), RBFBOAgent(), SSUPAgent()):
        ep = agent.solve(load_puzzle(level), 10, 0)
        total += sum(a.decision_time for a in ep.attempts)
print(total)
""",
    "causal-pik": """
import warnings
warnings.simplefilter("ignore")
from puzzles.families.vt.library import load_puzzle
from pik_kernel.agents import CausalPIKAgent
total = 0.0
for level in ("Basic", "Catapult", "Unbox", "Launch_B"):
    ep = CausalPIKAgent().solve(load_puzzle(level), 10, 0)
    total += sum(a.decision_time for a in ep.attempts)
print(total)
""",
    "episodes": """
import warnings
warnings.simplefilter("ignore")
from pik_kernel.bench.registry import agent_factory
from pik_kernel.bench.runner import RunTask, run_one
from puzzles.families import get_family
total = 0.0
for level in get_family("vt").puzzle_names():
    task = RunTask("causal-pik", "causal-pik", agent_factory("causal-pik"), {}, level, 100, 10)
    total += run_one(task)["wall_time"]
print(total)
""",
}


def run(tree: Path, code: str) -> float:
    """Seconds printed by ``code`` run with ``tree``'s sources first on the path."""
    env = {**os.environ, "PYTHONPATH": str(tree / "src"), "PYTHONWARNINGS": "ignore"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--workloads", nargs="+", default=list(WORKLOADS))
    args = ap.parse_args()
    print(f"{'workload':10s} {'old s':>8s} {'new s':>8s} {'new/old':>8s}")
    for name in args.workloads:
        code = WORKLOADS[name].replace("{levels}", repr(LEVELS))
        old, new = [], []
        for _ in range(args.rounds):
            old.append(run(args.old, code))
            new.append(run(args.new, code))
        o, n = statistics.median(old), statistics.median(new)
        print(f"{name:10s} {o:8.3f} {n:8.3f} {n / o:8.3f}", flush=True)


if __name__ == "__main__":
    main()
