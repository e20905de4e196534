"""The ablation ladder: from the paper's loop to the defaults one change at a time, then each
change removed from the defaults, every row on the same levels and seeds.

    python benchmarks/ablation_ladder.py [--runs 50] [--boot 2000] [--results DIR ...]

(``scripts/make_results.sh`` makes the rows that are not archives of earlier defaults.)

Each row is a results file (an archive in ``docs/results`` or a file of ``--results``
folders, found by name). For each: AUCCESS over 10 attempts on the seeds ``0..k-1`` it has
for all 20 original levels (``k <= --runs``), with its bootstrap 95 % CI (runs resampled
within levels), and the change against the row it is compared with, *paired* by (level,
seed) on the seeds both have: the mean over levels of the per-run score differences, with
its bootstrap CI. Every agent of a row draws its episode
from the same seed, so pairing removes the part of the spread that the levels and seeds
share. Below the table, the settings that differ between each pair of rows, read from the
runs' own ``settings`` field, so the table states what each step changed.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import Any, get_type_hints

import numpy as np

from pik_kernel.agents.bo_config import CausalPIKConfig
from pik_kernel.auccess import run_scores
from pik_kernel.bench import read_results
from pik_kernel.bench.store import attempts_to_solve
from pik_kernel.bench.summary import bootstrap_ci
from puzzles.families.vt.library import ORIGINAL_LEVELS

ARCHIVE = Path(__file__).resolve().parents[1] / "docs" / "results"

# A flat (older) settings key -> its place in today's sections.
_SECTION_OF = {f.name: f"{name}.{f.name}"
               for name, section in get_type_hints(CausalPIKConfig).items()
               if is_dataclass(section) for f in fields(section)}
# The ladder's own knobs that some earlier rows' settings lack (they did not exist yet): shown
# when a row has them and the row it is compared with does not. An absent ``settle`` means
# every rollout ran to the time limit; absent candidate fields meant no prior candidates and
# no snapping.
LADDER_FIELDS = ("candidates.prior_candidates", "candidates.snap", "candidates.prior.snap",
                 "deliberation.learn_from_mental", "deliberation.act_threshold",
                 "deliberation.first_mental_rounds", "mental.settle")

# (row, results file, the row it is compared with). The first block climbs from the paper's
# loop to the defaults; the second removes one change from the defaults at a time.
CLIMB = [
    ("the paper's loop", "vt-causal-pik-paper", None),
    ("+ candidates and prior where the objects are", "vt-ladder-paper-plus-candidates",
     "the paper's loop"),
    ("+ mental estimates join the GP's data", "vt-causal-pik-1round",
     "+ candidates and prior where the objects are"),
    ("+ up to 4 rounds before the first attempt", "vt-causal-pik-5px",
     "+ mental estimates join the GP's data"),
    ("+ half SSUP's position noise", "vt-causal-pik-first4",
     "+ up to 4 rounds before the first attempt"),
    ("+ up to 10 rounds", "vt-causal-pik-first10", "+ half SSUP's position noise"),
    ("+ up to 20 rounds, and settled rollouts stop: the defaults", "vt-causal-pik-oracle",
     "+ up to 10 rounds"),
]
DEFAULTS = "+ up to 20 rounds, and settled rollouts stop: the defaults"
REMOVE = [
    ("defaults - candidates and prior where the objects are", "vt-ladder-minus-candidates"),
    ("defaults - mental estimates as data", "vt-ladder-minus-learn"),
    ("defaults - rounds before the first attempt (1 round)", "vt-ladder-minus-rounds"),
    ("defaults - half position noise (SSUP's 5 px)", "vt-ladder-minus-halfpos"),
]
# Our reading of the paper's loop (CausalPIKConfig.paper_reading): the paper's numbers with
# the defaults' deliberation, against the paper's loop as written.
READING = ("the paper's numbers, the defaults' deliberation (`causal-pik-paper-reading`)",
           "vt-ladder-paper-reading", "the paper's loop")


def find(stem: str, folders: list[Path]) -> Path | None:
    r"""The results file ``stem`` (``.jsonl`` or ``.jsonl.gz``) in the first folder holding it."""
    for folder in folders:
        for suffix in (".jsonl", ".jsonl.gz"):
            if (folder / (stem + suffix)).exists():
                return folder / (stem + suffix)
    return None


def read_row(path: Path, runs: int) -> tuple[dict[tuple[str, int], float], dict[str, Any]]:
    r"""(per (level, seed) score, the flattened settings of the row's first run) of seeds
    below ``runs``."""
    scores: dict[tuple[str, int], float] = {}
    settings: dict[str, Any] = {}
    for r in read_results(path):
        if r["seed"] < runs and r["puzzle"] in ORIGINAL_LEVELS:
            scores[(r["puzzle"], r["seed"])] = float(run_scores([attempts_to_solve(r)])[0])
            settings = settings or flatten(r.get("settings") or {})
    return scores, settings


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    r"""Settings as ``{"mental.noise.position_static": 2.5, ...}``, whichever layout the run
    wrote: the older flat one (``candidate_snap``, ``noise``) is mapped onto today's sections
    (``candidates.snap``, ``mental.noise``)."""
    out: dict[str, Any] = {}
    for k, v in tree.items():
        name = prefix + k if prefix else CausalPIKConfig.RENAMED.get(k, _SECTION_OF.get(k, k))
        if isinstance(v, Mapping):
            out.update(flatten(v, name + "."))
        else:
            out[name] = v
    return out


def per_level(scores: dict[tuple[str, int], float], runs: int) -> list[np.ndarray]:
    r"""Per level, the scores of seeds ``0..runs-1``."""
    return [np.array([scores[(lv, s)] for s in range(runs)]) for lv in ORIGINAL_LEVELS]


def complete_runs(scores: dict[tuple[str, int], float], runs: int) -> int:
    r"""The largest ``k <= runs`` with seeds ``0..k-1`` done on every level."""
    k = 0
    while k < runs and all((lv, k) in scores for lv in ORIGINAL_LEVELS):
        k += 1
    return k


def describe(a: dict[str, Any], b: dict[str, Any]) -> str:
    r"""The settings ``b`` changes from ``a`` (keys in both; keys one side lacks are fields
    that did not exist when that row ran)."""
    diff = [f"{k}: {a[k]!r} -> {b[k]!r}" for k in sorted(set(a) & set(b)) if a[k] != b[k]]
    diff += [f"{k} (a field the earlier row lacks): {b[k]!r}" for k in sorted(set(b) - set(a))
             if k.startswith(LADDER_FIELDS) and b[k] is not None]
    return "; ".join(diff) or "(no setting differs)"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=50, help="seeds 0..runs-1 of every row")
    ap.add_argument("--boot", type=int, default=2000)
    ap.add_argument("--results", type=Path, nargs="*", default=[Path("results")],
                    help="folders searched before docs/results")
    args = ap.parse_args()
    folders = [*args.results, ARCHIVE]
    rows = [(name, stem, ref) for name, stem, ref in CLIMB]
    rows += [(name, stem, DEFAULTS) for name, stem in REMOVE] + [READING]
    data: dict[str, tuple[dict, dict]] = {}
    for name, stem, _ in rows:
        path = find(stem, folders)
        if path is not None:
            data[name] = read_row(path, args.runs)
    rng = np.random.default_rng(0)
    print("| row | file | runs per level | AUCCESS | 95 % CI | change against | paired on "
          "runs | paired change | 95 % CI |")
    print("|---|---|---|---|---|---|---|---|---|")
    notes = []
    for name, stem, ref in rows:
        scores, settings = data.get(name, ({}, {}))
        k = complete_runs(scores, args.runs)
        if k == 0:
            print(f"| {name} | `{stem}` | not run ({len(scores)} runs in all) | | | | | | |")
            continue
        mean = float(np.mean([s.mean() for s in per_level(scores, k)]))
        lo, hi = bootstrap_ci(per_level(scores, k), args.boot, 0.95, rng)
        cells = f"| {name} | `{stem}` | {k} | {mean:.1f} | [{lo:.1f}, {hi:.1f}] |"
        kr = min(k, complete_runs(data[ref][0], args.runs)) if ref in data else 0
        if kr:
            diff = {key: scores[key] - data[ref][0][key] for key in scores if key[1] < kr}
            d = float(np.mean([s.mean() for s in per_level(diff, kr)]))
            dlo, dhi = bootstrap_ci(per_level(diff, kr), args.boot, 0.95, rng)
            cells += f" {ref} | {kr} | {d:+.1f} | [{dlo:+.1f}, {dhi:+.1f}] |"
            notes.append(f"- {name}: {describe(data[ref][1], settings)}")
        else:
            cells += " | | | |"
        print(cells)
    print("\nSettings each row changes from the row it is compared with:\n")
    print("\n".join(notes))


if __name__ == "__main__":
    main()
