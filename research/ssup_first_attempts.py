"""An agent's first attempts against the published SSUP's, per level: success, tools, positions.

    python -m research.ssup_first_attempts [--agent ssup] [--config JSON] [--seeds 0-39]
        [--levels all] [--jobs 2] [--reference ../shared/reference] [--csv FILE]
    python -m research.ssup_first_attempts --results results/vt-ssup-published-100.jsonl

For every level and seed the agent decides its first attempt only (the first decision does
not depend on the attempt cap), and the attempt is run in the true engine; or, with
``--results``, the first attempts are read from a benchmark's results file. Against the
published SSUP runs (``ssup_full.csv`` of virtual-tools-backbone, 250-260 per level) it prints,
per level:

* first-attempt success: ours, and the published runs' own (``TotalAttempts == 1``), with the
  two-proportion z statistic (``|z| < 1.96``: within the published figures' sampling error);
* the tools chosen: the total variation distance between the two tool distributions;
* the positions: the mean placement of each side (x, y; px) and the energy distance between
  the two clouds of placement points (px; 0 when they are the same distribution).

The summary line counts the levels within sampling error. ``--csv`` also writes every first
attempt (level, seed, tool, x, y, solved) to a file.
"""

from __future__ import annotations

import argparse
import csv
import math
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np
from joblib import Parallel, delayed

from pik_kernel.bench import agent_factory, build_agent, parse_config, read_results
from puzzles.families.vt.library import ORIGINAL_LEVELS, load_puzzle, reference_dir
from research.published_first_attempts import SSUP_CSV, published_first_runs


def _first_attempts(agent_name: str, overrides: dict, level: str, seeds: list[int]) -> list:
    agent = build_agent(agent_factory(agent_name), overrides)
    puzzle = load_puzzle(level)
    out = []
    for seed in seeds:
        episode = agent.solve(puzzle, max_attempts=1, seed=seed)
        a = episode.attempts[0]
        out.append((a.action.tool, float(a.action.x), float(a.action.y), bool(a.solved)))
    return out


def _recorded_first_attempts(path: Path, levels: list[str]) -> tuple[list[int], list[list]]:
    """(seeds, per level the first attempts) of a results file (every seed it holds)."""
    by_level: dict[str, dict[int, tuple]] = defaultdict(dict)
    for r in read_results(path):
        if r["attempts"]:
            a = r["attempts"][0]
            act = a.get("action", a)  # pik-bench/2 records nest the action
            tool, x, y = act["tool"], act["x"], act["y"]
            by_level[r["puzzle"]][r["seed"]] = (tool, float(x), float(y), bool(a["solved"]))
    seeds = sorted(set.intersection(*(set(by_level[lv]) for lv in levels)))
    return seeds, [[by_level[lv][s] for s in seeds] for lv in levels]


def two_proportion_z(k1: int, n1: int, k2: int, n2: int) -> float:
    """The pooled two-proportion z statistic (0 when both proportions are 0 or 1)."""
    p = (k1 + k2) / (n1 + n2)
    se = math.sqrt(p * (1 - p) * (1 / n1 + 1 / n2))
    return 0.0 if se == 0 else (k1 / n1 - k2 / n2) / se


def energy_distance(a: np.ndarray, b: np.ndarray) -> float:
    r"""Energy distance ``2 E|X-Y| - E|X-X'| - E|Y-Y'|`` (px) of two ``n x 2`` point clouds:
    0 for the same distribution, about the distance between them for two tight clouds."""
    def mean_dist(u, v):
        return float(np.linalg.norm(u[:, None] - v[None], axis=-1).mean())
    return max(0.0, 2 * mean_dist(a, b) - mean_dist(a, a) - mean_dist(b, b))


def tool_tv(a: list[str], b: list[str]) -> float:
    """Total variation distance between the tool frequencies of two lists of choices."""
    ca, cb = Counter(a), Counter(b)
    return 0.5 * sum(abs(ca[t] / len(a) - cb[t] / len(b)) for t in set(ca) | set(cb))


def _seeds(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agent", default="ssup")
    ap.add_argument("--config", default=None, help="agent config overrides (JSON or a file)")
    ap.add_argument("--seeds", default="0-39")
    ap.add_argument("--levels", default="all")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--reference", type=Path, default=reference_dir())
    ap.add_argument("--csv", type=Path, default=None)
    ap.add_argument("--results", type=Path, default=None,
                    help="read the first attempts from this results file instead")
    args = ap.parse_args()
    if args.reference is None or not (args.reference / SSUP_CSV).is_file():
        raise SystemExit(f"no {SSUP_CSV} under --reference {args.reference}")
    published = published_first_runs(args.reference)
    levels = list(ORIGINAL_LEVELS) if args.levels == "all" else args.levels.split(",")
    if args.results is not None:
        seeds, results = _recorded_first_attempts(args.results, levels)
    else:
        seeds, overrides = _seeds(args.seeds), parse_config(args.config)
        results = Parallel(n_jobs=args.jobs)(
            delayed(_first_attempts)(args.agent, overrides, lv, seeds) for lv in levels)
    print("| level | first solved: ours | published | z | tools TV | mean x, y: ours | "
          "published | energy dist. (px) |")
    print("|---|---|---|---|---|---|---|---|")
    within, rows = 0, []
    for level, ours in zip(levels, results):
        pub = published[level]
        k1, k2 = sum(r[3] for r in ours), sum(r[3] for r in pub)
        z = two_proportion_z(k1, len(ours), k2, len(pub))
        within += abs(z) < 1.96
        p_ours, p_pub = (np.array([[r[1], r[2]] for r in rs]) for rs in (ours, pub))
        print(f"| {level} | {100 * k1 / len(ours):.0f} % | {100 * k2 / len(pub):.0f} % | "
              f"{z:+.1f} | {tool_tv([r[0] for r in ours], [r[0] for r in pub]):.2f} | "
              f"{p_ours[:, 0].mean():.0f}, {p_ours[:, 1].mean():.0f} | "
              f"{p_pub[:, 0].mean():.0f}, {p_pub[:, 1].mean():.0f} | "
              f"{energy_distance(p_ours, p_pub):.0f} |", flush=True)
        rows += [(level, s, *r) for s, r in zip(seeds, ours)]
    mean_ours = np.mean([sum(r[3] for r in o) / len(o) for o in results])
    mean_pub = np.mean([sum(r[3] for r in published[lv]) / len(published[lv]) for lv in levels])
    print(f"\n{within}/{len(levels)} levels within sampling error (|z| < 1.96); mean first-attempt "
          f"success {100 * mean_ours:.1f} % (published {100 * mean_pub:.1f} %), "
          f"{len(seeds)} runs per level")
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["level", "seed", "tool", "x", "y", "solved"])
            w.writerows(rows)


if __name__ == "__main__":
    main()
