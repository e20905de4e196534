r"""The ablation ladder: from the paper's loop to Causal-PIK's defaults one change at a time, then
each change removed from the defaults, every row on the same levels and seeds.

Each row is a results file, found by its stem (``vt-causal-pik-paper``) in the first folder
holding ``<stem>.jsonl`` or ``<stem>.jsonl.gz``. For each: AUCCESS over 10 attempts on the
seeds ``0..k-1`` it has for all of the family's test levels (``k <= runs``), with its bootstrap
95 % CI, and the change against the row it is compared with, paired by ``(level, seed)`` on the
seeds both have (:mod:`pik_kernel.bench.compare`). Below the table, the settings that differ
between each pair of rows, read from the runs' own ``settings`` field, so the table states what
each step changed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pik_kernel.bench.compare import RunScores, auccess_estimate, complete_runs, per_level
from pik_kernel.bench.compare import run_scores_by_level as _scores
from pik_kernel.bench.store import read_results
from pik_kernel.bench.summary import bootstrap_ci

__all__ = ["DEFAULTS", "LADDER", "LadderRow", "describe", "find", "flatten", "ladder_markdown",
           "read_row"]


@dataclass(frozen=True)
class LadderRow:
    r"""A row: its name, the stem of its results file, and the row it is compared with."""

    name: str
    stem: str
    against: str | None


DEFAULTS = "+ up to 20 rounds, and settled rollouts stop: the defaults"
"""The row of Causal-PIK's defaults (simulator effects), which the removal rows compare with."""

# The first block climbs from the paper's loop to the defaults; the second removes one change
# from the defaults at a time; the last is our reading of the paper's loop
# (CausalPIKConfig.paper_reading: the paper's numbers with the defaults' deliberation).
LADDER = (
    LadderRow("the paper's loop", "vt-causal-pik-paper", None),
    LadderRow("+ candidates and prior where the objects are", "vt-ladder-paper-plus-candidates",
              "the paper's loop"),
    LadderRow("+ mental estimates join the GP's data", "vt-causal-pik-one-round",
              "+ candidates and prior where the objects are"),
    LadderRow("+ up to 4 rounds before the first attempt", "vt-causal-pik-5px",
              "+ mental estimates join the GP's data"),
    LadderRow("+ half SSUP's position noise", "vt-causal-pik-first4",
              "+ up to 4 rounds before the first attempt"),
    LadderRow("+ up to 10 rounds", "vt-causal-pik-first10", "+ half SSUP's position noise"),
    LadderRow(DEFAULTS, "vt-causal-pik-oracle", "+ up to 10 rounds"),
    LadderRow("defaults - candidates and prior where the objects are",
              "vt-ladder-minus-candidates", DEFAULTS),
    LadderRow("defaults - mental estimates as data", "vt-ladder-minus-learn", DEFAULTS),
    LadderRow("defaults - rounds before the first attempt (1 round)", "vt-ladder-minus-rounds",
              DEFAULTS),
    LadderRow("defaults - half position noise (SSUP's 5 px)", "vt-ladder-minus-halfpos",
              DEFAULTS),
    LadderRow("the paper's numbers, the defaults' deliberation (`causal-pik-paper-reading`)",
              "vt-ladder-paper-reading", "the paper's loop"),
)
"""The rows, in the order printed."""

# The ladder's own knobs that some earlier rows' settings lack (they did not exist yet): shown
# when a row has them and the row it is compared with does not. An absent ``settle`` means
# every rollout ran to the time limit; absent candidate fields meant no prior candidates and
# no snapping.
LADDER_FIELDS = ("candidates.prior_candidates", "candidates.snap", "candidates.prior.snap",
                 "deliberation.learn_from_mental", "deliberation.act_threshold",
                 "deliberation.first_mental_rounds", "mental.settle")


def find(stem: str, folders: Sequence[Path]) -> Path | None:
    r"""The results file ``stem`` (``.jsonl`` or ``.jsonl.gz``) in the first folder holding it,
    or None."""
    for folder in folders:
        for suffix in (".jsonl", ".jsonl.gz"):
            if (folder / (stem + suffix)).exists():
                return folder / (stem + suffix)
    return None


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    r"""Settings by their dotted paths, ``{"mental.noise.position_static": 2.5, ...}`` (records
    are read in today's sections: :func:`~pik_kernel.bench.store.read_results` migrates older
    ones)."""
    out: dict[str, Any] = {}
    for k, v in tree.items():
        name = prefix + k
        if isinstance(v, Mapping):
            out.update(flatten(v, name + "."))
        else:
            out[name] = v
    return out


def read_row(path: Path, levels: Sequence[str], runs: int) -> tuple[RunScores, dict[str, Any]]:
    r"""``(scores, settings)``: per ``(level, seed)`` the run's score for seeds below ``runs``,
    and the flattened settings of the first such run."""
    records = [r for r in read_results(path)
               if int(r["seed"]) < runs and r["puzzle"] in set(levels)]
    settings = next((flatten(r["settings"]) for r in records if r.get("settings")), {})
    return _scores(records, levels, 0, runs), settings


def describe(a: Mapping[str, Any], b: Mapping[str, Any]) -> str:
    r"""The settings ``b`` changes from ``a`` (keys in both; keys one side lacks are fields
    that did not exist when that row ran)."""
    diff = [f"{k}: {a[k]!r} -> {b[k]!r}" for k in sorted(set(a) & set(b)) if a[k] != b[k]]
    diff += [f"{k} (a field the earlier row lacks): {b[k]!r}" for k in sorted(set(b) - set(a))
             if k.startswith(LADDER_FIELDS) and b[k] is not None]
    return "; ".join(diff) or "(no setting differs)"


def ladder_markdown(folders: Sequence[Path], levels: Sequence[str], runs: int = 50,
                    boot: int = 2000, rows: Sequence[LadderRow] = LADDER) -> str:
    r"""The ladder's table and the settings each row changes, as Markdown. A row whose file no
    folder holds, or that has no seed run on every level, is listed as not run."""
    data: dict[str, tuple[RunScores, dict[str, Any]]] = {}
    for row in rows:
        path = find(row.stem, folders)
        if path is not None:
            data[row.name] = read_row(path, levels, runs)
    rng = np.random.default_rng(0)  # one generator draws every interval, in the order printed
    lines = ["| row | file | runs per level | AUCCESS | 95 % CI | change against | paired on "
             "runs | paired change | 95 % CI |", "|---|---|---|---|---|---|---|---|---|"]
    notes = []
    for row in rows:
        scores, settings = data.get(row.name, ({}, {}))
        k = complete_runs(scores, levels, runs)
        if k == 0:
            lines.append(f"| {row.name} | `{row.stem}` | not run ({len(scores)} runs in all) "
                         "| | | | | | |")
            continue
        e = auccess_estimate(scores, levels, k, boot, rng)
        cells = f"| {row.name} | `{row.stem}` | {k} | {e.mean:.1f} | [{e.low:.1f}, {e.high:.1f}] |"
        ref = data.get(row.against) if row.against else None
        kr = min(k, complete_runs(ref[0], levels, runs)) if ref else 0
        if kr:
            diff = {key: scores[key] - ref[0][key] for key in scores if key[1] < kr}
            arrays = per_level(diff, levels, kr)
            low, high = bootstrap_ci(arrays, boot, 0.95, rng)
            d = float(np.mean([a.mean() for a in arrays]))
            cells += f" {row.against} | {kr} | {d:+.1f} | [{low:+.1f}, {high:+.1f}] |"
            notes.append(f"- {row.name}: {describe(ref[1], settings)}")
        else:
            cells += " | | | |"
        lines.append(cells)
    lines += ["", "Settings each row changes from the row it is compared with:", "", *notes]
    return "\n".join(lines)
