r"""Paired comparisons of stored runs: AUCCESS and its difference on the same levels and seeds.

Every agent draws its episode from its seed, so on the seeds two result sets share the per-run
score differences cancel the spread that levels and seeds have in common. Virtual Tools pairs by
``(level, seed)`` (:func:`paired_difference`: the mean over levels of the per-run differences,
with a bootstrap interval that resamples each level's runs); PHYRE pairs by task within each
fold (:func:`~pik_kernel.bench.phyre.fold_paired_difference`, used by
:func:`phyre_comparison_markdown`).

A run's score is its AUCCESS contribution (:func:`~pik_kernel.auccess.run_scores`): the mean of
a level's run scores is its AUCCESS.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from pik_kernel.auccess import run_scores
from pik_kernel.bench.phyre import PhyreProtocol, fold_paired_difference
from pik_kernel.bench.store import attempts_to_solve
from pik_kernel.bench.summary import bootstrap_ci

RunScores = dict[tuple[str, int], float]
"""``{(level, run): score}``: a run's AUCCESS contribution, runs counted from the first seed."""

__all__ = ["RESAMPLE", "Estimate", "RunScores", "auccess_estimate", "complete_runs",
           "file_comparison_markdown", "paired_difference", "per_level",
           "phyre_comparison_markdown", "run_scores_by_level"]


@dataclass(frozen=True)
class Estimate:
    r"""A mean over levels with its bootstrap interval, on ``runs`` runs per level."""

    mean: float
    low: float
    high: float
    runs: int


def run_scores_by_level(records: Iterable[Mapping[str, Any]], levels: Sequence[str],
                        first_seed: int = 0, runs: int | None = None) -> RunScores:
    r"""Per ``(level, seed - first_seed)``, the run's score, for the records of ``levels`` with
    ``first_seed <= seed < first_seed + runs`` (``runs=None``: no upper bound).

    A later record of the same level and seed replaces an earlier one.
    """
    wanted = set(levels)
    scores: RunScores = {}
    for r in records:
        seed = int(r["seed"])
        if r["puzzle"] in wanted and seed >= first_seed and (runs is None
                                                             or seed < first_seed + runs):
            scores[(r["puzzle"], seed - first_seed)] = float(run_scores([attempts_to_solve(r)])[0])
    return scores


def complete_runs(scores: RunScores, levels: Sequence[str], runs: int) -> int:
    r"""The largest ``k <= runs`` with runs ``0..k-1`` on every one of ``levels``."""
    k = 0
    while k < runs and all((level, k) in scores for level in levels):
        k += 1
    return k


def per_level(scores: RunScores, levels: Sequence[str], runs: int) -> list[np.ndarray]:
    r"""Per level (in the order of ``levels``), the scores of runs ``0..runs-1``: ``len(levels)``
    arrays of shape ``runs``. Raises ``KeyError`` for a missing run (see :func:`complete_runs`).
    """
    return [np.array([scores[(level, s)] for s in range(runs)]) for level in levels]


RESAMPLE = ("runs", "levels")
"""What a bootstrap interval resamples: each level's runs (the levels fixed), or the levels
(for one run per level, as on Virtual Tools' variations)."""


def auccess_estimate(scores: RunScores, levels: Sequence[str], runs: int, boot: int,
                     rng: np.random.Generator, ci: float = 0.95,
                     resample: str = "runs") -> Estimate:
    r"""AUCCESS (the mean over levels of each level's mean run score) on runs ``0..runs-1``,
    with its bootstrap interval (``boot`` resamples, drawn from ``rng``, of each level's runs
    or, with ``resample="levels"``, of the levels' mean scores)."""
    if resample not in RESAMPLE:
        raise ValueError(f"resample must be one of {list(RESAMPLE)}, got {resample!r}")
    arrays = per_level(scores, levels, runs)
    means = np.array([a.mean() for a in arrays])
    low, high = bootstrap_ci(arrays if resample == "runs" else [means], boot, ci, rng)
    return Estimate(float(means.mean()), low, high, runs)


def paired_difference(a: RunScores, b: RunScores, levels: Sequence[str], runs: int, boot: int,
                      rng: np.random.Generator, ci: float = 0.95,
                      resample: str = "runs") -> Estimate:
    r"""AUCCESS of ``a`` minus ``b``, paired by ``(level, run)``, on the runs both have complete
    (at most ``runs`` per level), with its bootstrap interval (``resample`` as for
    :func:`auccess_estimate`). Raises ``ValueError`` when they share no complete run."""
    k = min(complete_runs(a, levels, runs), complete_runs(b, levels, runs))
    if k == 0:
        raise ValueError("the two result sets share no seed run on every level")
    diff = {key: a[key] - b[key] for key in a if key[1] < k}
    return auccess_estimate(diff, levels, k, boot, rng, ci, resample)


def file_comparison_markdown(named: Mapping[str, RunScores], levels: Sequence[str], runs: int,
                             boot: int = 2000, show_levels: bool = False, seed: int = 0,
                             resample: str = "runs") -> str:
    r"""Two result sets side by side (``named``: exactly two, ``{name: scores}``): each one's
    AUCCESS with its interval, then their paired difference; ``show_levels`` adds each level's
    AUCCESS in both and its paired difference with the interval of that level's runs.

    One generator seeded with ``seed`` draws every interval, in the order printed; ``resample``
    says what the overall intervals resample (:func:`auccess_estimate`).
    """
    if len(named) != 2:
        raise ValueError(f"a comparison needs exactly two result sets, got {len(named)}")
    rng = np.random.default_rng(seed)
    lines = ["| file | runs per level | AUCCESS | 95 % CI |", "|---|---|---|---|"]
    for name, scores in named.items():
        k = complete_runs(scores, levels, runs)
        if k == 0:
            raise ValueError(f"{name}: no seed run on every level of {list(levels)}")
        e = auccess_estimate(scores, levels, k, boot, rng, resample=resample)
        lines.append(f"| `{name}` | {k} | {e.mean:.1f} | [{e.low:.1f}, {e.high:.1f}] |")
    (name_a, a), (name_b, b) = named.items()
    d = paired_difference(a, b, levels, runs, boot, rng, resample=resample)
    lines += ["", f"{name_a} - {name_b}, paired on {d.runs} runs per level: {d.mean:+.1f} "
                  f"[{d.low:+.1f}, {d.high:+.1f}]"]
    if show_levels:
        diff = {key: a[key] - b[key] for key in a if key[1] < d.runs}
        lines += ["", "| level | A | B | A - B | 95 % CI |", "|---|---|---|---|---|"]
        for level, x, y, z in zip(levels, per_level(a, levels, d.runs),
                                  per_level(b, levels, d.runs), per_level(diff, levels, d.runs)):
            low, high = bootstrap_ci([z], boot, 0.95, rng)
            lines.append(f"| {level} | {x.mean():.1f} | {y.mean():.1f} | {z.mean():+.1f} "
                         f"| [{low:+.1f}, {high:+.1f}] |")
    return "\n".join(lines)


def phyre_comparison_markdown(records: Iterable[Mapping[str, Any]], protocol: PhyreProtocol,
                              first: str,
                              second: str, caps: Sequence[int] = (100, 10),
                              boot: int = 2000) -> str:
    r"""Lines of ``first``'s AUCCESS minus ``second``'s at each attempt cap of ``caps``, paired
    on the tasks both ran (:func:`~pik_kernel.bench.phyre.fold_paired_difference`; a label with
    ``{fold}`` names each fold's runs, e.g. ``causal-pik-fold{fold}-net``)."""
    records = list(records)
    lines = []
    for k in caps:
        d, low, high = fold_paired_difference(records, protocol, first, second, k, draws=boot)
        lines.append(f"{first} - {second}, K={k}: {d:+.1f} [{low:+.1f}, {high:+.1f}] (paired, "
                     "95% bootstrap over each fold's tasks)")
    return "\n".join(lines)
