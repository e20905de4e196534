r"""How often a solution exists among the BO agents' candidates on PHYRE, against how often
the agents solve.

The Causal-PIK and RBF agents execute only actions of their episode's candidate set (Sobol
points and ball-prior draws, drawn once per episode) or of their warm-up, so a task none of
whose candidates solves cannot be solved, whatever the kernel. For each task of the protocol
(default: the first 10 test tasks of every test template of the 10 cross-template folds), the
candidates and warm-up actions are drawn exactly as an agent's episode draws them (seed 0,
the ``rbf`` agent's PHYRE preset: the draws do not depend on the kernel), and each is run in
the real engine (``--split`` and ``--candidates``: another task set, e.g. a training fold,
and other candidate settings). The table gives, per template: the share of tasks with a
solving candidate (the agents' ceiling), the mean number of solving candidates, and, from
archived runs (``--runs``), the share each agent solved within 100 attempts.

    python -m research.phyre_candidates --runs \
        docs/results/phyre/phyre-cross-{causal-pik-oracle,rbf,ssup}.jsonl.gz
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict

import numpy as np

from pik_kernel.bench.phyre import PhyreProtocol, phyre_agent_config
from pik_kernel.bench.registry import make_agent
from pik_kernel.bench.store import read_results
from puzzles.families.phyre import FAMILY
from puzzles.families.phyre.tasks import first_tasks


def candidate_solutions(task: str, seed: int, candidates: dict | None = None) -> tuple[int, int]:
    r"""``(candidates, solving)``: the episode's candidate and warm-up actions, and how many
    of them solve for real (``candidates``: overrides of the agents' candidate settings)."""
    agent = make_agent("rbf", phyre_agent_config("rbf", {"candidates": candidates or {}}))
    puzzle = FAMILY.load_puzzle(task)
    state = agent.begin(puzzle, seed, []).state
    actions = list(dict.fromkeys([*state.cand_actions, *state.prior_actions]))
    return len(actions), sum(puzzle.run(a, record=False).solved for a in actions)


def solved_tasks(paths: list[str]) -> dict[str, set[str]]:
    r"""``{label: tasks solved within 100 attempts}`` of archived runs."""
    out: dict[str, set[str]] = defaultdict(set)
    for path in paths:
        for r in read_results(path):
            label = r.get("label") or r["agent"]
            out.setdefault(label, set())
            if r.get("attempts_to_solve") is not None and r["attempts_to_solve"] <= 100:
                out[label].add(r["puzzle"].removeprefix("phyre:"))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tasks-per-template", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--runs", nargs="*", default=[], help="archived PHYRE runs to compare")
    ap.add_argument("--split", default=None, help="a split's tasks instead (e.g. "
                    "cross:0:train), the first --tasks-per-template of each template")
    ap.add_argument("--candidates", default="{}", help="candidate settings, JSON (e.g. "
                    '\'{"num_candidates": 1000, "prior_candidates": 1000}\')')
    args = ap.parse_args()
    tasks = (first_tasks(args.split, args.tasks_per_template) if args.split else
             PhyreProtocol(tasks_per_template=args.tasks_per_template).all_tasks())
    settings = json.loads(args.candidates)
    found = {t: candidate_solutions(t, args.seed, settings) for t in tasks}
    solved = solved_tasks(args.runs)
    by_template: dict[str, list[str]] = defaultdict(list)
    for t in tasks:
        by_template[t.partition(":")[0]].append(t)
    labels = sorted(solved)
    print(f"{len(tasks)} tasks; candidates per task {np.mean([n for n, _ in found.values()]):.0f}"
          f" (seed {args.seed})\n")
    print("| template | tasks | a solving candidate | solving candidates (mean) | "
          + " | ".join(f"{x} solved" for x in labels) + " |")
    print("|---|---:|---:|---:|" + "---:|" * len(labels))
    for tpl, ts in [*sorted(by_template.items()), ("all", tasks)]:
        exists = [t for t in ts if found[t][1] > 0]
        cells = [f"{100 * len(solved[x] & set(ts)) / len(ts):.0f}%" for x in labels]
        print(f"| {tpl} | {len(ts)} | {100 * len(exists) / len(ts):.0f}% | "
              f"{np.mean([found[t][1] for t in ts]):.1f} | " + " | ".join(cells) + " |")
    for x in labels:
        beyond = solved[x] & set(tasks) - {t for t in tasks if found[t][1] > 0}
        print(f"\n{x}: solved {len(solved[x] & set(tasks))} tasks, of which {len(beyond)} "
              "without a solving candidate in seed 0's draw")


if __name__ == "__main__":
    main()
