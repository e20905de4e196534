r"""Per-label statistics of stored runs: decision times, and where PHYRE runs' attempts go.

Records are grouped by their ``label``, else their agent's name. :func:`decision_markdown`
reads every attempt's ``decision_time``; the PHYRE tables read the protocol's folds
(:class:`~pik_kernel.bench.phyre.PhyreProtocol`) and the agents' notes (``"attempt k: imagined
score s"``, ``"mental rollouts: N"`` of the BO agents, ``"attempt k: N noisy rollouts"`` of
SSUP).
"""

from __future__ import annotations

import re
import statistics
from collections import defaultdict
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from pik_kernel.bench.phyre import PhyreProtocol, fold_auccess, fold_bootstrap, mean_std

__all__ = ["by_label", "decision_markdown", "decision_times", "imagination_markdown",
           "mental_rollouts", "merge_folds", "phyre_auccess_markdown", "phyre_stats_markdown",
           "rollouts_markdown", "template_markdown"]

IMAGINED = re.compile(r"attempt (\d+): imagined score ([\d.]+)")
BO_ROLLOUTS = re.compile(r"mental rollouts: (\d+).*")
SSUP_ROLLOUTS = re.compile(r"attempt \d+: (\d+) noisy rollouts.*")


def _label(record: Mapping[str, Any]) -> str:
    return record.get("label") or record["agent"]


def by_label(records: Iterable[Mapping[str, Any]]) -> dict[str, list[Mapping[str, Any]]]:
    r"""``{label: its records}``, labels in order of appearance."""
    out: dict[str, list[Mapping[str, Any]]] = defaultdict(list)
    for r in records:
        out[_label(r)].append(r)
    return dict(out)


def decision_times(records: Iterable[Mapping[str, Any]]) -> dict[str, list[list[float]]]:
    r"""``{label: one list of decision times (seconds) per episode}``; episodes without
    attempts are left out."""
    episodes: dict[str, list[list[float]]] = defaultdict(list)
    for r in records:
        times = [a["decision_time"] for a in r["attempts"]]
        if times:
            episodes[_label(r)].append(times)
    return dict(episodes)


def decision_markdown(episodes: Mapping[str, list[list[float]]]) -> str:
    r"""Per label (``episodes``: as :func:`decision_times`), the number of decisions, their
    median, the median of first and of later decisions, and the median total decision time per
    episode, as a Markdown table."""
    lines = ["| agent | decisions | median (s) | first decisions (s) | later decisions (s) | "
             "thinking per episode, median (s) |", "|---|---|---|---|---|---|"]
    for label, eps in episodes.items():
        every = [t for e in eps for t in e]
        later = [t for e in eps for t in e[1:]] or [float("nan")]
        lines.append(f"| {label} | {len(every)} | {statistics.median(every):.3f} | "
                     f"{statistics.median(e[0] for e in eps):.3f} | "
                     f"{statistics.median(later):.3f} | "
                     f"{statistics.median(sum(e) for e in eps):.2f} |")
    return "\n".join(lines)


def mental_rollouts(record: Mapping[str, Any]) -> int:
    r"""Noisy mental rollouts of an episode, from its notes (the BO agents' total, or the sum
    of SSUP's per attempt); 0 when the notes say none."""
    total = 0
    for n in record.get("notes", []):
        if m := BO_ROLLOUTS.fullmatch(n):
            return int(m.group(1))
        if m := SSUP_ROLLOUTS.fullmatch(n):
            total += int(m.group(1))
    return total


def phyre_auccess_markdown(records: list[Mapping[str, Any]], protocol: PhyreProtocol,
                           per_fold: Mapping[str, str] | None = None) -> str:
    r"""Per label: tasks run, and AUCCESS at 100 and at 10 attempts (mean and standard deviation
    across folds, and the 95 % bootstrap interval of the mean, resampling each fold's tasks).
    ``per_fold`` makes one row of each fold's own model's runs (see
    :func:`~pik_kernel.bench.phyre.fold_auccess`)."""
    cells = {k: (fold_auccess(records, protocol, k, per_fold),
                 fold_bootstrap(records, protocol, k, per_fold=per_fold)) for k in (100, 10)}
    tasks_of = {label: {r["puzzle"] for r in recs}
                for label, recs in by_label(merge_folds(records, per_fold, protocol.folds)).items()}
    lines = ["| agent | tasks | K=100: mean ± std | 95% CI | K=10: mean ± std | 95% CI |",
             "|---|---:|---:|---:|---:|---:|"]
    for label in cells[100][0]:
        row = [label, str(len(tasks_of[label]))]
        for k in (100, 10):
            m, sd = mean_std(list(cells[k][0][label].values()))
            lo, hi = cells[k][1][label]
            row += [f"{m:.1f} ± {sd:.1f}", f"[{lo:.1f}, {hi:.1f}]"]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def merge_folds(records: Iterable[Mapping[str, Any]], per_fold: Mapping[str, str] | None,
                folds: Iterable[int]) -> list[Mapping[str, Any]]:
    r"""The records with each ``per_fold`` pattern's labels (``causal-pik-fold{fold}-net`` at
    each of ``folds``) renamed to its row's name, so that the per-episode tables pool the folds'
    own models' runs (a task of two folds' test sets counts once per fold)."""
    folds = list(folds)
    owner = {pattern.format(fold=k): row for row, pattern in (per_fold or {}).items()
             for k in folds}
    return [{**r, "label": owner[_label(r)]} if _label(r) in owner else r for r in records]


def template_markdown(records: list[Mapping[str, Any]]) -> str:
    r"""Per PHYRE template (a task's first five characters) and label: the share of tasks solved
    within the runs' attempts, solved at the first attempt, and the median attempts to solve."""
    groups = by_label(records)
    lines = ["| template | " + " | ".join(groups) + " |", "|---|" + "---:|" * len(groups)]
    for t in sorted({r["puzzle"][:5] for r in records}):
        row = [t]
        for recs in groups.values():
            n = [r.get("attempts_to_solve") for r in recs if r["puzzle"][:5] == t]
            solved = [x for x in n if x is not None]
            med = f"{np.median(solved):.0f}" if solved else "–"
            row.append(f"{100 * len(solved) / max(len(n), 1):.0f}% / "
                       f"{100 * sum(x == 1 for x in solved) / max(len(n), 1):.0f}% / {med}")
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def imagination_markdown(records: list[Mapping[str, Any]], act_threshold: float = 0.99) -> str:
    r"""Per label that notes imagined scores: executed attempts imagined at ``act_threshold``
    or more and how many solved for real, against those imagined below it."""
    lines = ["| agent | executed at >= threshold | solved for real | executed below | solved |",
             "|---|---:|---:|---:|---:|"]
    for label, recs in by_label(records).items():
        hi = lo = hi_ok = lo_ok = 0
        for r in recs:
            imagined = {int(a): float(s) for n in r.get("notes", [])
                        if (m := IMAGINED.fullmatch(n)) for a, s in [m.groups()]}
            for i, att in enumerate(r["attempts"], 1):
                if i not in imagined:
                    continue
                if imagined[i] >= act_threshold:
                    hi, hi_ok = hi + 1, hi_ok + bool(att["solved"])
                else:
                    lo, lo_ok = lo + 1, lo_ok + bool(att["solved"])
        if hi + lo:
            lines.append(f"| {label} | {hi} | {100 * hi_ok / max(hi, 1):.0f}% | {lo} | "
                         f"{100 * lo_ok / max(lo, 1):.1f}% |")
    return "\n".join(lines)


def rollouts_markdown(records: list[Mapping[str, Any]]) -> str:
    r"""Per label that imagined: noisy mental rollouts per episode (mean) and per real attempt."""
    lines = ["| agent | per episode (mean) | per attempt |", "|---|---:|---:|"]
    for label, recs in by_label(records).items():
        rollouts = [mental_rollouts(r) for r in recs]
        attempts = sum(len(r["attempts"]) for r in recs)
        if sum(rollouts):
            lines.append(f"| {label} | {np.mean(rollouts):.0f} | {sum(rollouts) / attempts:.1f} |")
    return "\n".join(lines)


def phyre_stats_markdown(records: Iterable[Mapping[str, Any]], protocol: PhyreProtocol,
                         act_threshold: float = 0.99,
                         per_fold: Mapping[str, str] | None = None) -> str:
    r"""Every PHYRE table of this module, with their headings, as one Markdown text
    (``per_fold``: rows of each fold's own model, :func:`merge_folds`)."""
    records = list(records)
    auccess_table = phyre_auccess_markdown(records, protocol, per_fold)
    records = merge_folds(records, per_fold, protocol.folds)
    return "\n".join([
        auccess_table,
        "\nPer template: solved within 100 attempts / at the first / median attempts to solve\n",
        template_markdown(records),
        f"\nImagination against reality (executed attempts; imagined score >= "
        f"{act_threshold} or below)\n",
        imagination_markdown(records, act_threshold),
        "\nImagination's budget: noisy mental rollouts per episode and per real attempt "
        "(the warm-up's included)\n",
        rollouts_markdown(records),
    ])
