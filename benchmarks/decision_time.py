"""Median decision time per attempt of each agent, measured side by side in one process.

    python -m benchmarks.decision_time [--levels Basic,Catapult,Gap | all] [--seeds 2]
                                       [--agents causal-pik,causal-pik:python-noise]
                                       [--variant 'NAME=AGENT:{"gp": {"gradients": "closed-form"}}']

Agents take turns on the same (level, seed) episodes, so load on a shared machine hits them
alike. An agent name with the suffix ``:python-noise`` is that agent with the mental
simulator's collision noise through the Python callback instead of the compiled one (the
same episodes, slower). ``--variant NAME=AGENT:JSON`` adds the agent ``AGENT`` with the
config overrides ``JSON`` (as ``pik-bench --config``) under the name ``NAME``.
Prints, per agent, the median decision time of all attempts, of
first attempts (which pay for set-up, e.g. Causal-PIK's candidate effects) and of later
ones, the thinking time of all episodes, and how many episodes chose the same actions as the
first agent's. For agents that note their timings (Causal-PIK: "attempt k: fit 0.1 s, ..."),
also where the thinking went: imagined rollouts (``mental``), GP fits (``fit``), acquisition
(``ucb``) and candidate effects (``effects``).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import re
from collections import Counter

from benchmarks.common import levels as family_levels
from pik_kernel.bench import agent_factory, build_agent
from pik_kernel.bench.stats import decision_markdown
from puzzles._native import prefer_native
from puzzles.families.vt.library import load_puzzle

AGENTS = ("causal-pik", "causal-pik-oracle", "causal-pik-paper", "rbf", "ssup", "random")
PYTHON_NOISE = ":python-noise"


def _context(name: str):
    return (prefer_native(False, "collision_noise") if name.endswith(PYTHON_NOISE)
            else contextlib.nullcontext())


def stage_timings(notes: list[str]) -> Counter:
    """Seconds per stage, summed over an episode's "attempt k: fit 0.1 s, ..." notes."""
    out: Counter = Counter()
    for note in notes:
        head, _, rest = note.partition(": ")
        if re.fullmatch(r"attempt \d+", head) and re.fullmatch(r"(\w+ [\d.]+ s(, )?)+", rest):
            out.update({k: float(v) for k, v in re.findall(r"(\w+) ([\d.]+) s", rest)})
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", default="Basic,Catapult,Gap")
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--agents", default=",".join(AGENTS))
    ap.add_argument("--variant", action="append", default=[], metavar="NAME=AGENT:JSON",
                    help="an agent with config overrides, under its own name (repeatable)")
    args = ap.parse_args()
    levels = family_levels(args.levels)
    agents = {name: build_agent(agent_factory(name.removesuffix(PYTHON_NOISE)))
              for name in args.agents.split(",") if name}
    for variant in args.variant:
        name, _, spec = variant.partition("=")
        base, _, config = spec.partition(":")
        agents[name] = build_agent(agent_factory(base), json.loads(config or "{}"))
    names = list(agents)
    times: dict[str, list[list[float]]] = {name: [] for name in names}
    actions: dict[str, list[list]] = {name: [] for name in names}
    split: dict[str, Counter] = {name: Counter() for name in names}
    for level in levels:
        for seed in range(args.first_seed, args.first_seed + args.seeds):
            for name, agent in agents.items():
                with _context(name):
                    episode = agent.solve(load_puzzle(level), max_attempts=10, seed=seed)
                times[name].append([a.decision_time for a in episode.attempts])
                actions[name].append([a.action for a in episode.attempts])
                split[name].update(stage_timings(episode.notes))
    print(decision_markdown({name: [e for e in eps if e] for name, eps in times.items()}))
    print()
    first = names[0]
    for name in names:
        same = sum(a == b for a, b in zip(actions[name], actions[first]))
        total = sum(sum(e) for e in times[name])
        print(f"{name}: thinking {total:.1f} s in all; {same}/{len(actions[name])} episodes "
              f"chose the same actions as {first}")
        if split[name]:
            print("    " + ", ".join(f"{k} {v:.1f} s ({100 * v / total:.0f} %)"
                                     for k, v in split[name].most_common()))


if __name__ == "__main__":
    main()
