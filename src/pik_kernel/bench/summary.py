r"""The benchmark's summary: per-level AUCCESS per agent, and one row per agent.

:func:`summarise` turns result records (:func:`~pik_kernel.bench.store.read_results`) into a
:class:`Summary`: per level AUCCESS per agent, the mean ± std over levels with a bootstrap
confidence interval (runs resampled within each level), the per-level Pearson correlation with
humans' AUCCESS (the published data, :mod:`pik_kernel.published`), the median decision time and
the runs per level. The tables are in :mod:`pik_kernel.bench.tables`.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pik_kernel.auccess import auccess, run_scores, success_curve
from pik_kernel.bench.errors import ResultsFileWarning
from pik_kernel.bench.levels import (
    DEFAULT_FAMILY,
    DEFAULT_MAX_ATTEMPTS,
    level_order,
    published_auccess,
)
from pik_kernel.bench.store import attempts_to_solve, record_key


@dataclass
class LevelStats:
    r"""One agent on one level."""

    n_runs: int
    auccess: float
    solve_rate: float
    curve: np.ndarray
    scores: np.ndarray = field(repr=False)


@dataclass
class AgentStats:
    r"""One agent over the levels it ran.

    Attributes:
        agent: its label.
        n_levels: levels run.
        runs_min, runs_max: fewest and most runs on a level.
        auccess_mean: mean per-level AUCCESS.
        auccess_std: standard deviation of per-level AUCCESS across levels (ddof 1).
        ci_low, ci_high: bootstrap confidence interval of ``auccess_mean`` (runs resampled within
            each level).
        solve_rate: mean over levels of the fraction solved within ``max_attempts``.
        pearson_r, pearson_p: Pearson correlation of per-level AUCCESS with humans' (levels with
            a human figure; ``None`` with fewer than 3 or a constant side).
        n_corr_levels: levels in that correlation.
        median_decision_time: median seconds per attempt (``Attempt.decision_time``).
        median_run_time: median seconds per run in ``solve`` (``wall_time``).
    """

    agent: str
    n_levels: int
    runs_min: int
    runs_max: int
    auccess_mean: float
    auccess_std: float
    ci_low: float
    ci_high: float
    solve_rate: float
    pearson_r: float | None
    pearson_p: float | None
    n_corr_levels: int
    median_decision_time: float
    median_run_time: float


def pearson(xs: Sequence[float], ys: Sequence[float]) -> tuple[float | None, float | None]:
    r"""Pearson correlation and its p-value, if defined.

    Args:
        xs, ys: paired values.

    Returns:
        ``(r, p)``, or ``(None, None)`` with fewer than 3 pairs or a constant side.
    """
    from scipy.stats import pearsonr

    if len(xs) < 3 or np.ptp(xs) == 0 or np.ptp(ys) == 0:
        return None, None
    r = pearsonr(xs, ys)
    return float(r[0]), float(r[1])


def bootstrap_ci(scores: Sequence[np.ndarray], n_boot: int, ci: float,
                 rng: np.random.Generator) -> tuple[float, float]:
    r"""Bootstrap confidence interval of the mean over levels of the mean score per level.

    Each resample draws every level's runs with replacement (the levels themselves are kept).

    Args:
        scores: one array of per-run scores per level.
        n_boot: resamples.
        ci: confidence level.
        rng: the random generator.

    Returns:
        ``(low, high)``.
    """
    boot = np.zeros(n_boot)
    for s in scores:
        idx = rng.integers(0, len(s), size=(n_boot, len(s)))
        boot += s[idx].mean(axis=1)
    boot /= len(scores)
    lo, hi = (float(q) for q in np.quantile(boot, [(1 - ci) / 2, (1 + ci) / 2]))
    return lo, hi


@dataclass
class Summary:
    r"""Benchmark summary: per-level statistics and one row per agent.

    Attributes:
        agents: agent labels, in order of appearance.
        levels: every level run by some agent (original levels in the game's order first).
        per_level: ``per_level[agent][level]`` -> :class:`LevelStats`.
        rows: one :class:`AgentStats` per agent.
        reference: published per-level AUCCESS, ``{"humans": {...}, "ssup": {...}, ...}``.
        max_attempts: ``K`` of the AUCCESS.
        ci: confidence level of the bootstrap intervals.
    """

    agents: list[str]
    levels: list[str]
    per_level: dict[str, dict[str, LevelStats]]
    rows: list[AgentStats]
    reference: dict[str, dict[str, float]]
    max_attempts: int
    ci: float

    def row(self, agent: str) -> AgentStats:
        r"""The :class:`AgentStats` of ``agent``."""
        return next(r for r in self.rows if r.agent == agent)

    def reference_means(self) -> dict[str, tuple[float, float, int]]:
        r"""Published ``(mean, std, n_levels)`` per source, over this summary's levels."""
        out = {}
        for src, vals in self.reference.items():
            v = [vals[lvl] for lvl in self.levels if lvl in vals]
            if v:
                out[src] = (float(np.mean(v)), float(np.std(v, ddof=1)) if len(v) > 1 else 0.0,
                            len(v))
        return out

    def to_dict(self) -> dict[str, Any]:
        r"""Plain data (JSON-serialisable) of the summary."""
        return {
            "max_attempts": self.max_attempts, "ci": self.ci, "levels": self.levels,
            "agents": [vars(r) for r in self.rows],
            "per_level": {a: {lvl: {"n_runs": s.n_runs, "auccess": s.auccess,
                                    "solve_rate": s.solve_rate, "curve": s.curve.tolist()}
                              for lvl, s in d.items()} for a, d in self.per_level.items()},
            "reference": self.reference,
        }


def _dedupe(results: Iterable[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    seen: set[tuple[str, str, int]] = set()
    out, dups = [], 0
    for r in results:
        k = record_key(r)
        if k in seen:
            dups += 1
            continue
        seen.add(k)
        out.append(r)
    if dups:
        warnings.warn(f"{dups} duplicate (agent, puzzle, seed) records ignored", ResultsFileWarning,
                      stacklevel=3)
    return out


def summarise(results: Iterable[Mapping[str, Any]], max_attempts: int = DEFAULT_MAX_ATTEMPTS,
              reference: Mapping[str, Mapping[str, float]] | None = None, n_boot: int = 2000,
              ci: float = 0.95, seed: int = 0, family: str = DEFAULT_FAMILY) -> Summary:
    r"""Summarise result records: per-level AUCCESS per agent and one row per agent.

    Args:
        results: records as written by :func:`run_benchmark` (agent label, puzzle, seed,
            ``attempts_to_solve``, ``attempts`` with ``decision_time``, ``wall_time``); a later
            duplicate of an ``(agent, puzzle, seed)`` triple is ignored with a warning.
        max_attempts: ``K``; a run solved after ``K`` attempts counts as unsolved.
        reference: published per-level AUCCESS by source (default: the family's published
            figures, for Virtual Tools the packaged humans, SSUP and DQN ones); the correlation
            uses ``reference["humans"]``.
        n_boot: bootstrap resamples for the confidence interval (0 for none).
        ci: confidence level.
        seed: bootstrap seed.
        family: the runs' benchmark family (its level order and published figures).

    Returns:
        A :class:`Summary` (its tables: :mod:`pik_kernel.bench.tables`).

    Raises:
        ValueError: no records.
    """
    recs = _dedupe(results)
    if not recs:
        raise ValueError("no results to summarise")
    if reference is None:
        reference = published_auccess(family, max_attempts)
    reference = {s: dict(v) for s, v in reference.items()}
    short = sum(1 for r in recs if int(r.get("max_attempts", max_attempts)) < max_attempts)
    if short:
        warnings.warn(f"{short} runs had fewer than {max_attempts} attempts allowed; AUCCESS "
                      "treats them as unsolved after their limit", UserWarning, stacklevel=2)

    agents: list[str] = []
    groups: dict[str, dict[str, list[Mapping[str, Any]]]] = {}
    for r in recs:
        a, lvl, _ = record_key(r)
        if a not in groups:
            agents.append(a)
            groups[a] = {}
        groups[a].setdefault(lvl, []).append(r)
    seen_levels = {lvl for g in groups.values() for lvl in g}
    order = level_order(family)
    levels = [x for x in order if x in seen_levels] + sorted(seen_levels - set(order))

    humans = reference.get("humans", {})
    per_level: dict[str, dict[str, LevelStats]] = {}
    rows: list[AgentStats] = []
    for a in agents:
        stats: dict[str, LevelStats] = {}
        for lvl in levels:
            rs = groups[a].get(lvl)
            if not rs:
                continue
            ats = [attempts_to_solve(r) for r in rs]
            curve = success_curve(ats, max_attempts)
            stats[lvl] = LevelStats(len(rs), auccess(ats, max_attempts), float(curve[-1]), curve,
                                    run_scores(ats, max_attempts))
        per_level[a] = stats
        vals = np.array([s.auccess for s in stats.values()])
        lo = hi = float("nan")
        if n_boot > 0:
            rng = np.random.default_rng([seed, *a.encode()])  # an agent's CI ignores the others
            lo, hi = bootstrap_ci([s.scores for s in stats.values()], n_boot, ci, rng)
        corr_levels = [lvl for lvl in stats if lvl in humans]
        pr, pp = pearson([stats[x].auccess for x in corr_levels], [humans[x] for x in corr_levels])
        dts = [float(t["decision_time"]) for rs in groups[a].values() for r in rs
               for t in r.get("attempts", []) if t.get("decision_time") is not None]
        walls = [float(r["wall_time"]) for rs in groups[a].values() for r in rs
                 if r.get("wall_time") is not None]
        n_runs = [s.n_runs for s in stats.values()]
        rows.append(AgentStats(
            agent=a, n_levels=len(stats), runs_min=min(n_runs), runs_max=max(n_runs),
            auccess_mean=float(vals.mean()),
            auccess_std=float(vals.std(ddof=1)) if len(vals) > 1 else 0.0,
            ci_low=lo, ci_high=hi,
            solve_rate=float(np.mean([s.solve_rate for s in stats.values()])),
            pearson_r=pr, pearson_p=pp, n_corr_levels=len(corr_levels),
            median_decision_time=float(np.median(dts)) if dts else float("nan"),
            median_run_time=float(np.median(walls)) if walls else float("nan"),
        ))
    return Summary(agents, levels, per_level, rows, reference, max_attempts, ci)
