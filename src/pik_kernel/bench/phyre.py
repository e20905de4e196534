r"""PHYRE's evaluation protocol: which test tasks of which folds, and AUCCESS per fold.

PHYRE reports AUCCESS over the test tasks of each of its 10 folds (``phyre.get_fold(setup,
seed)``, stored with the family) as a mean and standard deviation across folds. Running every
test task (500 per cross-template fold, 100 attempts each) is days of CPU, so the protocol is
a parameter: the first ``tasks_per_template`` tasks (in PHYRE's order) of every test template
of each fold, ``runs`` seeds each. A task in the test set of several folds is run once and
counts in each of them (the agents here learn nothing across tasks, so its outcome does not
depend on the fold; a per-fold learned model is the exception and is labelled per fold).

The agents' PHYRE settings are presets (:data:`PRESETS`). ``"imagine"`` (the default) is the
paper's Algorithm 1, the same loop as on Virtual Tools: the BO agents warm up on prior actions
scored in imagination (not attempts), simulate the best UCB candidates before each attempt, and
only valid real attempts count. ``"real-only"`` is Bayesian optimisation on real outcomes alone
(no imagination), the protocol of the runs archived before imagination was on.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from pik_kernel.auccess import auccess
from pik_kernel.bench.store import attempts_to_solve
from pik_kernel.bench.summary import _dedupe
from puzzles.families.phyre import tasks

__all__ = ["BO_AGENTS", "NETWORK_LABEL", "PHYRE_NOISE", "PRESETS", "PUBLISHED", "SSUP_PHYRE",
           "PhyreProtocol", "attempt_caps", "fold_auccess", "fold_network_runs",
           "uses_fold_networks", "fold_bootstrap", "fold_cells", "fold_markdown",
           "fold_paired_difference", "mean_std",
           "phyre_agent_config"]

BO_AGENTS = ("causal-pik", "causal-pik-oracle", "causal-pik-paper", "rbf", "rbf-paper")
"""Agents whose PHYRE config turns mental simulation off."""

PUBLISHED = {
    "RAND": 13.0, "MEM": 18.5, "DQN": 36.8, "RBF-kernel BO": 27.7,
    "Causal-PIK": 41.6, "RPIN (10k actions)": 42.2,
}
"""Published cross-template AUCCESS (100 attempts): Bakhtin et al. 2019 (RAND, MEM, DQN),
Qi et al. 2021 (RPIN), Parés-Morlans et al. 2025 (RBF-kernel BO, Causal-PIK 41.6 +/- 9.3);
humans (10 attempts, the Causal-PIK paper's study): 36.6, Causal-PIK at 10 attempts 24.8."""


@dataclass(frozen=True)
class PhyreProtocol:
    r"""Which tasks an evaluation runs.

    Attributes:
        setup: ``"cross"`` (cross-template) or ``"within"`` (within-template).
        folds: the fold seeds, 0-9.
        tasks_per_template: tasks per test template of a fold, the first in PHYRE's order
            (``None``: all of them, PHYRE's full protocol).
    """

    setup: str = "cross"
    folds: tuple[int, ...] = tuple(range(10))
    tasks_per_template: int | None = 2

    def __post_init__(self) -> None:
        if self.setup not in tasks.SETUPS:
            raise ValueError(f"unknown PHYRE setup {self.setup!r}; setups are "
                             f"{list(tasks.SETUPS)}")
        bad = [k for k in self.folds if k not in tasks.SEEDS]
        if bad or not self.folds:
            raise ValueError(f"fold seeds must be 0-9, got {list(self.folds)}")
        n = self.tasks_per_template
        if n is not None and (isinstance(n, bool) or not isinstance(n, int) or n < 1):
            raise ValueError(f"tasks_per_template must be None or an integer >= 1, got {n!r}")

    def fold_tasks(self, fold: int) -> list[str]:
        r"""The task ids fold ``fold`` evaluates on."""
        by_template: dict[str, list[str]] = defaultdict(list)
        for task in tasks.fold(self.setup, fold)["test"]:
            by_template[task.partition(":")[0]].append(task)
        n = self.tasks_per_template
        return [t for tpl in sorted(by_template) for t in by_template[tpl][:n]]

    def all_tasks(self) -> list[str]:
        r"""Every task of the chosen folds, each once, in fold order."""
        seen: dict[str, None] = {}
        for fold in self.folds:
            seen.update(dict.fromkeys(self.fold_tasks(fold)))
        return list(seen)


SSUP_PHYRE = {"deliberation": {"first_max_sims": 20, "max_sims_per_attempt": 5}}
"""SSUP's budget on PHYRE (ours, not the paper's): at most 20 simulated candidates before the
first attempt and 5 before each later one (Virtual Tools: 273 and 20). With 100 attempts of
1000-step noisy rollouts, VT's budget is about 400 s of CPU per episode here."""

PHYRE_NOISE = {"position_static": 1.25, "position_moving": 1.25, "collision_direction": 0.1,
               "collision_elasticity": 0.1, "gravity": 0.05, "density": 0.05,
               "friction": 0.05, "elasticity": 0.05}
r"""The mental noise on PHYRE: half of every level of the agents' Virtual Tools default
(:func:`~pik_kernel.agents.mental.mental_noise`). A PHYRE solution's region is a few pixels
wide, smaller in proportion than Virtual Tools', and the noise is scaled down with it
(``research/phyre_imagination.py`` compares the levels; ``docs/phyre.md`` has the figures)."""

BO_IMAGINE = {"deliberation": {"act_on_imagined": True}, "mental": {"noise": PHYRE_NOISE},
              "effects": {"noise": {**PHYRE_NOISE, "collision_direction": 0.0,
                                    "collision_elasticity": 0.0}}}
r"""The BO agents' PHYRE loop (preset ``"imagine"``): the defaults' imagination in
:data:`PHYRE_NOISE`, with every imagined solution eligible to act on; the oracle's fixed noisy
scene has the same scene noise (collision noise off, as on Virtual Tools)."""

PRESETS: dict[str, dict[str, Mapping[str, Any]]] = {
    "imagine": {**dict.fromkeys(BO_AGENTS, BO_IMAGINE),
                "ssup": {**SSUP_PHYRE, "mental": {"noise": PHYRE_NOISE}}},
    "real-only": {**dict.fromkeys(BO_AGENTS, {"deliberation": {"simulate": False}}),
                  "ssup": SSUP_PHYRE},
}
"""The agents' PHYRE settings by preset name: ``{preset: {agent: config overrides}}``."""


def phyre_agent_config(agent: str, overrides: Mapping[str, Any] | None,
                       preset: str = "imagine") -> dict[str, Any] | None:
    r"""The agent's config overrides on PHYRE: the preset's (:data:`PRESETS`), under whatever
    the user sets (``overrides`` win).

    Raises:
        ValueError: an unknown preset (names the presets).
    """
    if preset not in PRESETS:
        raise ValueError(f"unknown PHYRE preset {preset!r}; presets are {list(PRESETS)}")
    base = {k: dict(v) for k, v in PRESETS[preset].get(agent, {}).items()}
    for key, value in (overrides or {}).items():
        if isinstance(value, Mapping) and isinstance(base.get(key), Mapping):
            base[key] = {**base[key], **value}
        else:
            base[key] = value
    return base or None


NETWORK_LABEL = "{label}-fold{fold}-net"
"""The label of an agent's runs with fold ``fold``'s network (:func:`fold_network_runs`)."""


def uses_fold_networks(agent: str, overrides: Mapping[str, Any] | None) -> bool:
    r"""Whether ``agent`` with ``overrides`` compares actions by the learned network with no
    weights of the user's choosing: then each fold is run with its own network."""
    from pik_kernel.bench.registry import make_agent

    effects = getattr(getattr(make_agent(agent, dict(overrides or {})), "config", None),
                      "effects", None)
    return getattr(effects, "model", None) == "learned" and "weights" not in effects.options


def fold_network_runs(protocol: PhyreProtocol, overrides: Mapping[str, Any] | None,
                      label: str) -> list[tuple[list[str], dict[str, Any], str]]:
    r"""``[(tasks, overrides, label)]``, one per fold: the fold's test tasks, ``overrides``
    with the fold's shipped network (``phyre-<setup>-<K>``) and the label
    :data:`NETWORK_LABEL` (a task in two folds' test sets runs once with each network).

    Raises:
        ValueError: a fold whose network is not shipped (names the shipped ones).
    """
    from pik_kernel.dynamics.weights import shipped_names, weights_name

    runs = []
    for k in protocol.folds:
        weights = weights_name("phyre", f"{protocol.setup}:{k}:train")
        if weights not in shipped_names():
            raise ValueError(f"no shipped network for {protocol.setup}-template fold {k} "
                             f"({weights}); shipped: {shipped_names()}")
        base = dict(overrides or {})
        effects = dict(base.get("effects") or {})
        effects["options"] = {**(effects.get("options") or {}), "weights": weights}
        runs.append((protocol.fold_tasks(k), {**base, "effects": effects},
                     NETWORK_LABEL.format(label=label, fold=k)))
    return runs


def fold_auccess(records: Iterable[Mapping[str, Any]], protocol: PhyreProtocol,
                 max_attempts: int = 100,
                 per_fold: Mapping[str, str] | None = None) -> dict[str, dict[int, float]]:
    r"""``{agent label: {fold: AUCCESS (0-100) over the fold's tasks}}`` (records are grouped
    by their ``label``, else their agent's name).

    A task's AUCCESS is over its runs; a fold's is the mean over its tasks that have runs
    (a fold with none is left out). ``max_attempts`` below the runs' cap reads the first
    attempts only (AUCCESS at 10). ``per_fold`` maps a row name to a label pattern with
    ``{fold}`` (``{"causal-pik, per-fold network": "causal-pik-fold{fold}-net"}``): fold ``K``
    of that row is the runs labelled with the pattern at ``K`` (an agent whose model was
    trained for that fold alone), and those labels get no rows of their own."""
    solves = _task_auccess(records, max_attempts)

    def fold_score(by_task: Mapping[str, float], fold: int) -> float | None:
        scores = [by_task[t] for t in protocol.fold_tasks(fold) if t in by_task]
        return float(np.mean(scores)) if scores else None

    scores = {row: {k: fold_score(by_task, k) for k, by_task in by_fold.items()}
              for row, by_fold in _fold_rows(solves, protocol, per_fold).items()}
    return {row: {k: v for k, v in per.items() if v is not None} for row, per in scores.items()}


def _task_auccess(records: Iterable[Mapping[str, Any]],
                  max_attempts: int) -> dict[str, dict[str, float]]:
    r"""``{label: {task: AUCCESS over its runs}}``, reading the first ``max_attempts``."""
    solves: dict[str, dict[str, list[int | None]]] = defaultdict(lambda: defaultdict(list))
    for r in _dedupe(records):
        n = attempts_to_solve(r)
        solves[r.get("label") or r["agent"]][r["puzzle"]].append(
            n if n is not None and n <= max_attempts else None)
    return {label: {t: auccess(v, max_attempts) for t, v in by_task.items()}
            for label, by_task in solves.items()}


def fold_paired_difference(records: Iterable[Mapping[str, Any]], protocol: PhyreProtocol,
                           first: str, second: str, max_attempts: int = 100,
                           draws: int = 2000, seed: int = 0,
                           level: float = 0.95) -> tuple[float, float, float]:
    r"""``(difference, low, high)``: the mean over folds of ``first``'s AUCCESS minus
    ``second``'s on the tasks both ran, with a percentile bootstrap interval that resamples
    each fold's tasks (the same draw for both labels: a paired comparison).

    A label with ``{fold}`` (:data:`NETWORK_LABEL`'s ``"causal-pik-fold{fold}-net"``) names
    fold ``K``'s runs by the label filled in with ``K``: a model trained for each fold.

    Raises:
        ValueError: a label without runs, or no fold where both have tasks.
    """
    per = _task_auccess(records, max_attempts)

    def runs(label: str, fold: int) -> dict[str, float]:
        return per.get(label.format(fold=fold), {})

    for label in (first, second):
        if not any(runs(label, k) for k in protocol.folds):
            raise ValueError(f"no runs labelled {label!r}; labels are {sorted(per)}")
    folds = []
    for k in protocol.folds:
        a, b = runs(first, k), runs(second, k)
        folds.append(np.array([a[t] - b[t] for t in protocol.fold_tasks(k) if t in a and t in b]))
    folds = [f for f in folds if len(f)]
    if not folds:
        raise ValueError(f"{first!r} and {second!r} share no task of the protocol")
    rng = np.random.default_rng(seed)
    means = [np.mean([f[rng.integers(len(f), size=len(f))].mean() for f in folds])
             for _ in range(draws)]
    tail = 100 * (1 - level) / 2
    return (float(np.mean([f.mean() for f in folds])), float(np.percentile(means, tail)),
            float(np.percentile(means, 100 - tail)))


def fold_bootstrap(records: Iterable[Mapping[str, Any]], protocol: PhyreProtocol,
                   max_attempts: int = 100, draws: int = 2000, seed: int = 0,
                   level: float = 0.95,
                   per_fold: Mapping[str, str] | None = None) -> dict[str, tuple[float, float]]:
    r"""``{label: (low, high)}``: a percentile bootstrap interval of the mean over folds of
    AUCCESS, resampling each fold's tasks with replacement (``draws`` times).

    Args:
        records: the runs (grouped by ``label``, else agent, as :func:`fold_auccess`).
        protocol: the folds and their tasks.
        max_attempts: AUCCESS's ``K`` (the first ``K`` attempts are read).
        draws: bootstrap resamples.
        seed: the resampling's seed.
        level: the interval's coverage.
        per_fold: rows whose fold ``K`` is the runs of a label pattern at ``K``, as for
            :func:`fold_auccess`.
    """
    rng = np.random.default_rng(seed)
    out = {}
    for label, by_fold in _fold_rows(_task_auccess(records, max_attempts), protocol,
                                     per_fold).items():
        folds = [np.array([by_task[t] for t in protocol.fold_tasks(k) if t in by_task])
                 for k, by_task in by_fold.items()]
        folds = [f for f in folds if len(f)]
        means = [np.mean([f[rng.integers(len(f), size=len(f))].mean() for f in folds])
                 for _ in range(draws)]
        tail = 100 * (1 - level) / 2
        out[label] = (float(np.percentile(means, tail)), float(np.percentile(means, 100 - tail)))
    return out


def _fold_rows(solves: Mapping[str, Mapping[str, float]], protocol: PhyreProtocol,
               per_fold: Mapping[str, str] | None) -> dict[str, dict[int, Mapping[str, float]]]:
    r"""``{row: {fold: {task: AUCCESS}}}``: every label's tasks for every fold, except labels a
    ``per_fold`` pattern owns, whose fold ``K`` is its own row's fold ``K``."""
    patterns = dict(per_fold or {})
    owned = {p.format(fold=k) for p in patterns.values() for k in tasks.SEEDS}
    rows = {label: {k: by_task for k in protocol.folds}
            for label, by_task in solves.items() if label not in owned}
    for row, pattern in patterns.items():
        rows[row] = {k: solves[pattern.format(fold=k)] for k in protocol.folds
                     if pattern.format(fold=k) in solves}
    return rows


def mean_std(values: Sequence[float]) -> tuple[float, float]:
    r"""Mean and (population) standard deviation across folds, as PHYRE reports them."""
    v = np.asarray(values, dtype=float)
    return float(v.mean()), float(v.std())


def attempt_caps(records: Iterable[Mapping[str, Any]]) -> tuple[int, ...]:
    r"""The ``K`` of AUCCESS the runs support: their attempt cap (the largest
    ``max_attempts``, PHYRE's 100 by default), and 10 (the humans' figure) when below it."""
    cap = max((int(r.get("max_attempts") or 100) for r in records), default=100)
    return (cap, 10) if cap > 10 else (cap,)


def fold_cells(records: Iterable[Mapping[str, Any]], protocol: PhyreProtocol,
               per_fold: Mapping[str, str] | None = None) -> tuple[list[str], list[list[str]]]:
    r"""``(head, rows)`` of the per-fold table: each agent's AUCCESS per fold at the runs'
    attempt cap ``K`` (:func:`attempt_caps`, 100 for PHYRE's protocol), how many folds it has
    runs in, and the mean and standard deviation across those folds at ``K`` and at 10
    attempts (``per_fold`` as in :func:`fold_auccess`)."""
    records = list(records)
    caps = attempt_caps(records)
    at = {k: fold_auccess(records, protocol, k, per_fold) for k in caps}
    head = ["agent", *map(str, protocol.folds), "folds",
            *(f"K={k}: mean ± std" for k in caps)]
    rows = []
    for agent, scores in at[caps[0]].items():
        stats = [mean_std(list(at[k][agent].values())) for k in caps]
        rows.append([agent, *(f"{scores[k]:.1f}" if k in scores else "–" for k in protocol.folds),
                     str(len(scores)), *(f"{m:.1f} ± {sd:.1f}" for m, sd in stats)])
    return head, rows


def fold_markdown(records: Iterable[Mapping[str, Any]], protocol: PhyreProtocol,
                  per_fold: Mapping[str, str] | None = None) -> str:
    r"""The per-fold table (:func:`fold_cells`) as Markdown."""
    head, rows = fold_cells(records, protocol, per_fold)
    lines = ["| " + " | ".join(head) + " |",
             "|" + "|".join([":---"] + ["---:"] * (len(head) - 1)) + "|"]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])
