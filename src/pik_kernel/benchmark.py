r"""The benchmark runner: agents x levels x runs, in parallel, resumable, and its summary.

:func:`run_benchmark` runs every ``(level, seed)`` pair of one agent, in parallel (joblib
processes on one machine, or Ray tasks on a cluster), and appends each finished run to a JSON
Lines file the moment it ends: one line per run, written by the parent process, flushed and
fsynced. Started again on the same file it skips the ``(label, puzzle, seed)`` triples already
there, so an interrupted benchmark resumes and loses nothing; a last line cut short by a crash is
ignored with a warning (and that run is done again).

:func:`summarise` turns result records (:func:`read_results`) into a :class:`Summary`: per level
AUCCESS per agent, the mean ± std over levels with a bootstrap confidence interval (runs
resampled within each level), the per-level Pearson correlation with humans' AUCCESS (the
published data, :mod:`pik_kernel.auccess`), the median decision time and the runs per level.

Example::

    from pik_kernel.benchmark import run_benchmark, summarise

    records = run_benchmark("random", ["Basic", "Gap"], runs=20, out_path="results/vt-random.jsonl")
    print(summarise(records).to_markdown())

Agents are built by name from :data:`AGENTS`. An entry is a ``"module:attribute"`` string or
any callable returning an agent; the import happens only when the agent is used. Config
overrides (JSON) are applied to the agent's dataclass ``config`` or passed as keyword arguments
(:func:`build_agent`).
"""

from __future__ import annotations

import dataclasses
import gzip
import importlib
import inspect
import json
import math
import os
import socket
import time
import traceback
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from pik_kernel.auccess import (
    VT_MAX_ATTEMPTS,
    auccess,
    reference_auccess,
    run_scores,
    success_curve,
)

RECORD_FORMAT = "pik-bench/1"
EXECUTORS = ("joblib", "ray")
TABLE_REFERENCES = ("humans", "ssup")
AGENTS: dict[str, str | Callable[..., Any]] = {
    "random": "pik_kernel.agents.random_agent:RandomAgent",
    "ssup": "pik_kernel.agents.ssup:SSUPAgent",
    "causal-pik": "pik_kernel.agents.causal_pik:CausalPIKAgent",
    "rbf": "pik_kernel.agents.causal_pik:RBFBOAgent",
    "causal-pik-paper": "pik_kernel.agents.causal_pik:paper_causal_pik",
    "rbf-paper": "pik_kernel.agents.causal_pik:paper_rbf",
}
RAY_MISSING = ("the Ray executor needs Ray, which is not installed: "
               "pip install ray  (or: pip install 'pik-kernel[ray]')")


class BenchmarkError(Exception):
    r"""A user error: unknown agent or level, bad config, inconsistent results file."""


class ResultsFileWarning(UserWarning):
    r"""A line of a results file could not be read and was ignored."""


# ---------------------------------------------------------------------------------------------
# Agents


def agent_factory(name: str) -> Callable[..., Any]:
    r"""The factory (usually a class) registered under ``name`` in :data:`AGENTS`.

    Args:
        name: a registry name, e.g. ``"causal-pik"``.

    Returns:
        A callable taking the config overrides as keyword arguments and returning an agent.

    Raises:
        BenchmarkError: unknown name, or the agent's code is not importable (yet).
    """
    if name not in AGENTS:
        raise BenchmarkError(f"unknown agent {name!r}; agents are: {', '.join(AGENTS)}")
    spec = AGENTS[name]
    if callable(spec):
        return spec
    try:
        module, _, attr = spec.partition(":")
        return getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as err:
        raise BenchmarkError(f"agent {name!r} ({spec}) is not available: {err!r}") from err


def parse_config(config: str | Mapping[str, Any] | None) -> dict[str, Any]:
    r"""Agent config overrides from a mapping, a JSON object string, or a JSON file path.

    Args:
        config: ``None``, a dict, ``'{"n_samples": 5}'``, or a path (optionally ``@path``).

    Returns:
        A plain dict (empty for ``None``).

    Raises:
        BenchmarkError: not JSON, or not a JSON object.
    """
    if config is None:
        return {}
    if isinstance(config, Mapping):
        return dict(config)
    text = config.strip()
    path = Path(text[1:] if text.startswith("@") else text)
    if text.startswith("@") or (not text.startswith("{") and path.is_file()):
        try:
            text = path.read_text()
        except OSError as err:
            raise BenchmarkError(f"cannot read agent config file {str(path)!r}: {err}") from err
    try:
        value = json.loads(text)
    except json.JSONDecodeError as err:
        raise BenchmarkError(f"agent config is not valid JSON ({err}): {config!r}") from err
    if not isinstance(value, dict):
        raise BenchmarkError(f"agent config must be a JSON object, got {config!r}")
    return value


def _merge(base: Any, value: Any, where: str) -> Any:
    if dataclasses.is_dataclass(base) and not isinstance(base, type) and isinstance(value, dict):
        names = {f.name for f in dataclasses.fields(base)}
        unknown = sorted(set(value) - names)
        if unknown:
            raise BenchmarkError(f"unknown config field(s) {', '.join(unknown)} of {where} "
                                 f"({type(base).__name__}); fields are: {', '.join(sorted(names))}")
        return dataclasses.replace(base, **{k: _merge(getattr(base, k), v, f"{where}.{k}")
                                            for k, v in value.items()})
    if isinstance(base, tuple) and isinstance(value, list):
        return tuple(value)
    return value


def build_agent(factory: Callable[..., Any], overrides: Mapping[str, Any] | None = None) -> Any:
    r"""Build an agent from its factory and JSON-style config overrides.

    Overrides that name keyword parameters of the factory are passed as such. Otherwise, if the
    factory takes a dataclass ``config`` (as the project's agents do), the overrides are applied
    to the default agent's config (nested dataclasses take nested objects; ``{"config": {...}}``
    also works) and the agent is built with ``config=``.

    Args:
        factory: a class or callable returning an agent.
        overrides: e.g. ``{"num_candidates": 200, "noise": {"ball_noise": 0.1}}``.

    Returns:
        The agent.

    Raises:
        BenchmarkError: an override the agent does not have, or a value it rejects.
    """
    overrides = dict(overrides or {})
    where = getattr(factory, "__name__", repr(factory))
    try:
        if not overrides:
            return factory()
        try:
            params = inspect.signature(factory).parameters
        except (TypeError, ValueError):
            params = {}
        takes_kwargs = any(p.kind is p.VAR_KEYWORD for p in params.values())
        if "config" in params and not (set(overrides) <= set(params) - {"config"}):
            if set(overrides) == {"config"} and isinstance(overrides["config"], dict):
                overrides = overrides["config"]
            base = getattr(factory(), "config", None)
            if dataclasses.is_dataclass(base):
                return factory(config=_merge(base, overrides, where))
        if not takes_kwargs and not set(overrides) <= set(params):
            unknown = sorted(set(overrides) - set(params))
            raise BenchmarkError(f"{where} has no parameter(s) {', '.join(unknown)}; "
                                 f"parameters are: {', '.join(params) or 'none'}")
        return factory(**overrides)
    except BenchmarkError:
        raise
    except (TypeError, ValueError) as err:
        raise BenchmarkError(f"{where} rejects config {overrides}: {err}") from err


def make_agent(name: str, config: str | Mapping[str, Any] | None = None) -> Any:
    r"""Build the agent registered under ``name`` with config overrides (see :func:`build_agent`).

    Raises:
        BenchmarkError: unknown agent, bad config, or the agent rejects the overrides.
    """
    return build_agent(agent_factory(name), parse_config(config))


def agent_settings(agent: Any) -> Any:
    r"""The agent's effective configuration as plain data (its dataclass ``config``), or None."""
    cfg = getattr(agent, "config", None)
    if dataclasses.is_dataclass(cfg) and not isinstance(cfg, type):
        return dataclasses.asdict(cfg)
    return None


def resolve_levels(levels: str | Sequence[str] | None) -> list[str]:
    r"""Validated level names: ``None``/``"original"``/``"all"`` = the 20 original levels.

    Args:
        levels: names (library names of originals or variations), or a comma-separated string.

    Raises:
        BenchmarkError: an unknown level name, or no levels.
    """
    from puzzles.families.vt.library import ORIGINAL_LEVELS, load_puzzle_spec

    if levels is None:
        return list(ORIGINAL_LEVELS)
    if isinstance(levels, str):
        levels = [s.strip() for s in levels.split(",") if s.strip()]
    out: list[str] = []
    for lvl in levels:
        if lvl in ("original", "all"):
            out += [x for x in ORIGINAL_LEVELS if x not in out]
            continue
        try:
            load_puzzle_spec(lvl)
        except KeyError:
            raise BenchmarkError(
                f"unknown level {lvl!r}; original levels are: {', '.join(ORIGINAL_LEVELS)} "
                "(see `puzzles list --set variations` for the variations)") from None
        if lvl not in out:
            out.append(lvl)
    if not out:
        raise BenchmarkError("no levels given")
    return out


# ---------------------------------------------------------------------------------------------
# Results file


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (Path, set, frozenset)):
        return str(obj) if isinstance(obj, Path) else sorted(obj, key=repr)
    return repr(obj)


def record_key(record: Mapping[str, Any]) -> tuple[str, str, int]:
    r"""``(label, puzzle, seed)`` of a result record (``label`` falls back to ``agent``)."""
    return (str(record.get("label") or record["agent"]), str(record["puzzle"]),
            int(record["seed"]))


def _parse_lines(data: bytes, source: str) -> list[dict]:
    records: list[dict] = []
    lines = data.split(b"\n")
    complete = data.endswith(b"\n")
    for i, raw in enumerate(lines, 1):
        if not raw.strip():
            continue
        last = i == len(lines) and not complete
        try:
            rec = json.loads(raw)
            if not isinstance(rec, dict):
                raise ValueError("not a JSON object")
            record_key(rec)
        except (ValueError, KeyError, TypeError) as err:
            what = ("truncated last line (a run cut short while being written; it will be run "
                    "again)" if last else f"unreadable line ({err})")
            warnings.warn(f"{source}:{i}: {what}; ignored", ResultsFileWarning, stacklevel=3)
            continue
        records.append(rec)
    return records


def read_results(paths: str | Path | Iterable[str | Path]) -> list[dict]:
    r"""Result records from one or more JSON Lines files.

    Unreadable lines (a truncated last line after a crash, say) are skipped with a
    :class:`ResultsFileWarning`. Files ending in ``.gz`` are read gzip-compressed (the archived
    results in ``docs/results/``).

    Args:
        paths: a file or several.

    Returns:
        The records in file order (duplicates are kept; :func:`summarise` drops them).

    Raises:
        FileNotFoundError: a file does not exist.
    """
    if isinstance(paths, (str, Path)):
        paths = [paths]
    out: list[dict] = []
    for p in paths:
        p = Path(p)
        data = p.read_bytes()
        out += _parse_lines(gzip.decompress(data) if p.suffix == ".gz" else data, str(p))
    return out


def _repair_tail(path: Path, quiet: bool = False) -> None:
    r"""Make ``path`` end with a newline before appending: cut a truncated last line off."""
    if not path.exists() or path.stat().st_size == 0:
        return
    data = path.read_bytes()
    if data.endswith(b"\n"):
        return
    cut = data.rfind(b"\n") + 1
    tail = data[cut:]
    try:
        json.loads(tail)
    except ValueError:
        if not quiet:
            warnings.warn(f"{path}: truncated last line ({len(tail)} bytes) removed; that run "
                          "will be run again", ResultsFileWarning, stacklevel=3)
        with path.open("r+b") as f:
            f.truncate(cut)
            f.flush()
            os.fsync(f.fileno())
        return
    with path.open("ab") as f:  # a complete record lacking its newline
        f.write(b"\n")
        f.flush()
        os.fsync(f.fileno())


class _Appender:
    r"""Append records to a JSON Lines file, each flushed and fsynced at once.

    The file is locked (``flock``, where available) while open, so two benchmarks cannot write
    to it at once.
    """

    def __init__(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self._f = path.open("a", encoding="utf-8")
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX: no lock
            return
        try:
            fcntl.flock(self._f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._f.close()
            raise BenchmarkError(f"{path} is being written by another benchmark (it holds the "
                                 "file's lock); wait for it to end or use another --out") from None

    def repair(self) -> None:
        r"""Cut a truncated last line off before the first append."""
        _repair_tail(self.path, quiet=True)  # read_results has warned

    def write(self, record: Mapping[str, Any]) -> None:
        self._f.write(json.dumps(record, default=_json_default, separators=(",", ":")) + "\n")
        self._f.flush()
        os.fsync(self._f.fileno())

    def close(self) -> None:
        self._f.close()


# ---------------------------------------------------------------------------------------------
# Running


@dataclass(frozen=True)
class RunTask:
    r"""One run: an agent (factory + config) on one level with one seed."""

    label: str
    agent_key: str
    factory: Callable[..., Any]
    config: dict
    puzzle: str
    seed: int
    max_attempts: int


def run_one(task: RunTask) -> dict:
    r"""Run one task (in a worker) and return its record, or ``{"error": ...}`` if it failed.

    The record is the agent's :meth:`Episode.to_dict` (``puzzle`` and ``seed`` are the task's)
    plus ``label``, ``agent_key``, ``config`` (the overrides), ``settings`` (the agent's full
    dataclass config, if it has one), ``wall_time`` (seconds in ``solve``),
    ``finished_at``, ``host`` and ``format``.
    """
    from puzzles.families.vt.library import load_puzzle

    try:
        puzzle = load_puzzle(task.puzzle)
        agent = build_agent(task.factory, task.config)
        t0 = time.perf_counter()
        episode = agent.solve(puzzle, max_attempts=task.max_attempts, seed=task.seed)
        wall = time.perf_counter() - t0
        rec = episode.to_dict() if hasattr(episode, "to_dict") else dict(episode)
    except Exception:  # noqa: BLE001 - reported by the parent, the run is retried on restart
        return {"error": traceback.format_exc(), "label": task.label, "puzzle": task.puzzle,
                "seed": task.seed}
    rec.update(
        puzzle=task.puzzle, seed=task.seed, label=task.label, agent_key=task.agent_key,
        config=task.config, settings=agent_settings(agent), wall_time=wall,
        finished_at=datetime.now(timezone.utc).isoformat(timespec="seconds"),
        host=socket.gethostname(), format=RECORD_FORMAT,
    )
    rec.setdefault("agent", task.label)
    rec.setdefault("max_attempts", task.max_attempts)
    return rec


def _joblib_results(tasks: list[RunTask], n_jobs: int) -> Iterator[dict]:
    if n_jobs == 1:  # in-process: easiest to debug and to profile
        for t in tasks:
            yield run_one(t)
        return
    from joblib import Parallel, delayed

    jobs = (delayed(run_one)(t) for t in tasks)
    try:
        parallel = Parallel(n_jobs=n_jobs, batch_size=1, return_as="generator_unordered")
    except ValueError:  # joblib < 1.4
        parallel = Parallel(n_jobs=n_jobs, batch_size=1, return_as="generator")
    yield from parallel(jobs)


def _import_ray() -> Any:
    try:
        import ray
    except ImportError as err:
        raise BenchmarkError(RAY_MISSING) from err
    return ray


def _ray_results(tasks: list[RunTask], n_jobs: int, address: str | None) -> Iterator[dict]:
    ray = _import_ray()
    if not ray.is_initialized():
        address = address or os.environ.get("RAY_ADDRESS")
        if address:
            ray.init(address=address)
        else:
            try:
                ray.init(address="auto")  # a running cluster
            except (ConnectionError, RuntimeError):
                ray.init()  # none: a local one
    remote = ray.remote(num_cpus=1)(run_one)
    todo = list(tasks)
    limit = len(todo) if n_jobs is None or n_jobs < 1 else n_jobs
    pending: list = []
    try:
        while todo or pending:
            while todo and len(pending) < limit:
                pending.append(remote.remote(todo.pop(0)))
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                yield ray.get(ref)
    finally:
        for ref in pending:
            ray.cancel(ref)


def _settings_diff(old: Any, new: Any, where: str = "") -> list[str]:
    """Dotted names of the fields where two ``agent_settings`` values differ."""
    if isinstance(old, dict) and isinstance(new, dict):
        return [d for k in sorted(set(old) | set(new))
                for d in _settings_diff(old.get(k), new.get(k), f"{where}{k}.")]
    return [] if old == new else [where.rstrip(".") or "settings"]


def _check_consistent(existing: list[dict], label: str, config: dict, max_attempts: int,
                      path: Path, settings: Any = None) -> None:
    for rec in existing:
        if str(rec.get("label") or rec.get("agent")) != label:
            continue
        if rec.get("config", {}) != config or int(rec.get("max_attempts", max_attempts)) != \
                max_attempts:
            raise BenchmarkError(
                f"{path} already holds runs of {label!r} with config {rec.get('config', {})} and "
                f"max_attempts {rec.get('max_attempts')}, not config {config} and max_attempts "
                f"{max_attempts}; use another --out or --label")
        # Same overrides but other defaults (the package changed): resuming would mix agents.
        diff = _settings_diff(json.loads(json.dumps(rec.get("settings"), default=_json_default)),
                              settings) if "settings" in rec else []
        if diff:
            raise BenchmarkError(
                f"{path} already holds runs of {label!r} made with other agent settings "
                f"(differing: {', '.join(diff[:6])}{' ...' if len(diff) > 6 else ''}); "
                f"use another --out or --label")


def run_benchmark(agent_factory_name: str, levels: str | Sequence[str] | None = None,
                  runs: int = 10, out_path: str | Path = "results/vt.jsonl",
                  max_attempts: int = VT_MAX_ATTEMPTS, n_jobs: int = -1,
                  executor: str = "joblib", seed0: int = 0, progress: bool = True, *,
                  agent_config: str | Mapping[str, Any] | None = None, label: str | None = None,
                  ray_address: str | None = None) -> list[dict]:
    r"""Run an agent on levels x runs, appending each run to ``out_path`` as it ends; resumable.

    Run ``r`` of every level uses seed ``seed0 + r``. Runs already in ``out_path`` (same
    ``label``, puzzle and seed) are skipped, so calling this again after an interruption does
    only what is missing. Tasks are ordered run-major (every level's run 0 first), so a partial
    benchmark covers all levels evenly.

    Args:
        agent_factory_name: a name in :data:`AGENTS` (``"random"``, ``"ssup"``, ``"causal-pik"``,
            ``"rbf"``).
        levels: level names, a comma-separated string, or ``None`` for the 20 original levels.
        runs: runs per level.
        out_path: the JSON Lines results file (created with its folder if missing).
        max_attempts: attempts per run (10 for Virtual Tools).
        n_jobs: parallel workers (joblib convention: -1 = all cores, 1 = in this process; for Ray,
            the most tasks in flight, -1 = no limit).
        executor: ``"joblib"`` (processes on this machine) or ``"ray"`` (Ray tasks: the cluster
            at ``ray_address``/``RAY_ADDRESS``/``"auto"``, else a local Ray).
        seed0: the first seed.
        progress: show a progress bar (rich, on stderr).
        agent_config: config overrides for the agent factory (dict, JSON string or JSON file).
        label: the agent's name in the results (default ``agent_factory_name``); runs of the
            same agent with different configs need different labels or files.
        ray_address: address for ``ray.init``.

    Returns:
        The records of every requested run (those found in the file and the new ones).

    Raises:
        BenchmarkError: unknown agent, level or executor; bad config; Ray missing; the file holds
            runs of this label with another config; or some runs failed (the others are saved,
            and running again retries the failed ones).
    """
    if executor not in EXECUTORS:
        raise BenchmarkError(
            f"unknown executor {executor!r}; executors are: {', '.join(EXECUTORS)}")
    if runs < 1 or max_attempts < 1:
        raise BenchmarkError("runs and max_attempts must be at least 1")
    if executor == "ray":
        _import_ray()
    factory = agent_factory(agent_factory_name)
    config = json.loads(json.dumps(parse_config(agent_config), default=_json_default))
    settings = json.loads(json.dumps(agent_settings(build_agent(factory, config)),
                                     default=_json_default))  # a bad config fails here
    level_names = resolve_levels(levels)
    label = label or agent_factory_name
    out_path = Path(out_path)

    appender = _Appender(out_path)  # locked until the end
    new: list[dict] = []
    errors: list[dict] = []
    try:
        existing = read_results(out_path)  # warns of a truncated last line
        _check_consistent(existing, label, config, max_attempts, out_path, settings)
        wanted = {(label, lvl, seed0 + r) for lvl in level_names for r in range(runs)}
        have: dict[tuple[str, str, int], dict] = {}
        for rec in existing:
            k = record_key(rec)
            if k in wanted:
                have.setdefault(k, rec)
        tasks = [RunTask(label, agent_factory_name, factory, config, lvl, seed0 + r,
                         max_attempts)
                 for r in range(runs) for lvl in level_names
                 if (label, lvl, seed0 + r) not in have]
        if tasks:
            appender.repair()
            results = (_ray_results(tasks, n_jobs, ray_address) if executor == "ray"
                       else _joblib_results(tasks, n_jobs))
            bar = _Progress(progress, label, len(wanted), len(have))
            try:
                for rec in results:
                    if "error" in rec:
                        errors.append(rec)
                        warnings.warn(f"{label} on {rec['puzzle']} seed {rec['seed']} failed:\n"
                                      f"{rec['error']}", RuntimeWarning, stacklevel=2)
                    else:
                        appender.write(rec)
                        new.append(rec)
                    bar.advance(failed=len(errors))
            finally:
                bar.close()
                if hasattr(results, "close"):
                    results.close()
    finally:
        appender.close()
    if errors:
        first = errors[0]
        raise BenchmarkError(
            f"{len(errors)} of {len(tasks)} runs failed ({len(new)} new runs saved to {out_path}; "
            f"run again to retry the failed ones). First failure, {first['puzzle']} seed "
            f"{first['seed']}:\n{first['error']}")
    done = {**have, **{record_key(r): r for r in new}}
    return [done[(label, lvl, seed0 + r)] for r in range(runs) for lvl in level_names
            if (label, lvl, seed0 + r) in done]


class _Progress:
    r"""A rich progress bar (or nothing)."""

    def __init__(self, enabled: bool, label: str, total: int, completed: int) -> None:
        self._p = None
        if not enabled:
            return
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self._p = Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                           MofNCompleteColumn(), TextColumn("{task.fields[failed]}"),
                           TimeElapsedColumn(), TimeRemainingColumn(),
                           console=Console(stderr=True))
        self._p.start()
        self._task = self._p.add_task(label, total=total, completed=completed, failed="")

    def advance(self, failed: int = 0) -> None:
        if self._p is not None:
            self._p.update(self._task, advance=1, failed=f"{failed} failed" if failed else "")

    def close(self) -> None:
        if self._p is not None:
            self._p.stop()


# ---------------------------------------------------------------------------------------------
# Summary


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


def _pearson(xs: Sequence[float], ys: Sequence[float]) -> tuple[float | None, float | None]:
    from scipy.stats import pearsonr

    if len(xs) < 3 or np.ptp(xs) == 0 or np.ptp(ys) == 0:
        return None, None
    r = pearsonr(xs, ys)
    return float(r[0]), float(r[1])


def _fmt(x: float | None, digits: int = 1) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    return f"{x:.{digits}f}"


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

    def _agent_cells(self) -> tuple[list[str], list[list[str]]]:
        pct = f"{round(self.ci * 100)}% CI"
        head = ["agent", "levels", "runs", "AUCCESS", pct, "solved", "r humans", "p",
                "s/attempt", "s/run"]
        rows = []
        for r in self.rows:
            runs = str(r.runs_min) if r.runs_min == r.runs_max else f"{r.runs_min}–{r.runs_max}"
            rows.append([r.agent, str(r.n_levels), runs,
                         f"{_fmt(r.auccess_mean)} ± {_fmt(r.auccess_std)}",
                         f"[{_fmt(r.ci_low)}, {_fmt(r.ci_high)}]", f"{r.solve_rate:.0%}",
                         _fmt(r.pearson_r, 2), "–" if r.pearson_p is None else f"{r.pearson_p:.2g}",
                         _fmt(r.median_decision_time, 3), _fmt(r.median_run_time, 2)])
        humans = self.reference.get("humans", {})
        means = self.reference_means()
        for src in TABLE_REFERENCES:
            if src not in means:
                continue
            m, sd, n = means[src]
            lv = [lvl for lvl in self.levels if lvl in self.reference[src] and lvl in humans]
            r_h, p_h = (None, None) if src == "humans" else _pearson(
                [self.reference[src][x] for x in lv], [humans[x] for x in lv])
            rows.append([f"{src} (published)", str(n), "", f"{_fmt(m)} ± {_fmt(sd)}", "", "",
                         _fmt(r_h, 2), "–" if p_h is None else f"{p_h:.2g}", "", ""])
        return head, rows

    _NOTE = ("AUCCESS: mean ± std across levels; CI: bootstrap over runs within levels; r, p: "
             "Pearson correlation of per-level AUCCESS with humans'; s/attempt, s/run: median "
             "decision time per attempt and time per run (seconds). Published: Allen, Smith & "
             "Tenenbaum (2020), data of virtual-tools-backbone, over the same levels.")

    def _level_cells(self) -> tuple[list[str], list[list[str]]]:
        refs = [s for s in ("humans", "ssup") if s in self.reference]
        head = ["level", *self.agents, *[f"{s} (published)" for s in refs]]
        rows = []
        for lvl in self.levels:
            cells = [lvl]
            for a in self.agents:
                st = self.per_level[a].get(lvl)
                cells.append("–" if st is None else f"{st.auccess:.1f} (n={st.n_runs})")
            cells += [_fmt(self.reference[s].get(lvl)) for s in refs]
            rows.append(cells)
        return head, rows

    def table(self) -> Any:
        r"""The per-agent table as a :class:`rich.table.Table`."""
        return _rich_table(f"AUCCESS (K={self.max_attempts}), mean over levels",
                           *self._agent_cells(), caption=self._NOTE)

    def level_table(self) -> Any:
        r"""The per-level AUCCESS table as a :class:`rich.table.Table`."""
        return _rich_table(f"AUCCESS per level (K={self.max_attempts})", *self._level_cells())

    def to_markdown(self) -> str:
        r"""Both tables as GitHub Markdown."""
        def md(head: list[str], rows: list[list[str]]) -> str:
            lines = ["| " + " | ".join(head) + " |",
                     "|" + "|".join([":---"] + ["---:"] * (len(head) - 1)) + "|"]
            lines += ["| " + " | ".join(r) + " |" for r in rows]
            return "\n".join(lines)

        pct = round(self.ci * 100)
        return "\n".join([
            f"## AUCCESS (K = {self.max_attempts}), mean over levels", "",
            md(*self._agent_cells()), "", self._NOTE.replace("CI:", f"{pct}% CI:"), "",
            "## AUCCESS per level", "", md(*self._level_cells()), "",
        ])


def _attempts_to_solve(record: Mapping[str, Any]) -> int | None:
    if "attempts_to_solve" in record:
        return record["attempts_to_solve"]
    for i, a in enumerate(record.get("attempts", []), 1):
        if a.get("solved"):
            return i
    return None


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


def summarise(results: Iterable[Mapping[str, Any]], max_attempts: int = VT_MAX_ATTEMPTS,
              reference: Mapping[str, Mapping[str, float]] | None = None, n_boot: int = 2000,
              ci: float = 0.95, seed: int = 0) -> Summary:
    r"""Summarise result records: per-level AUCCESS per agent and one row per agent.

    Args:
        results: records as written by :func:`run_benchmark` (agent label, puzzle, seed,
            ``attempts_to_solve``, ``attempts`` with ``decision_time``, ``wall_time``); a later
            duplicate of an ``(agent, puzzle, seed)`` triple is ignored with a warning.
        max_attempts: ``K``; a run solved after ``K`` attempts counts as unsolved.
        reference: published per-level AUCCESS by source (default: the packaged humans, SSUP and
            DQN figures); the correlation uses ``reference["humans"]``.
        n_boot: bootstrap resamples for the confidence interval (0 for none).
        ci: confidence level.
        seed: bootstrap seed.

    Returns:
        A :class:`Summary` (``.table()``, ``.level_table()``, ``.to_markdown()``).

    Raises:
        ValueError: no records.
    """
    from puzzles.families.vt.library import ORIGINAL_LEVELS

    recs = _dedupe(results)
    if not recs:
        raise ValueError("no results to summarise")
    if reference is None:
        reference = reference_auccess(max_attempts=min(max_attempts, VT_MAX_ATTEMPTS)) \
            if max_attempts <= VT_MAX_ATTEMPTS else {}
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
    levels = [x for x in ORIGINAL_LEVELS if x in seen_levels] + \
        sorted(seen_levels - set(ORIGINAL_LEVELS))

    humans = reference.get("humans", {})
    per_level: dict[str, dict[str, LevelStats]] = {}
    rows: list[AgentStats] = []
    for a in agents:
        stats: dict[str, LevelStats] = {}
        for lvl in levels:
            rs = groups[a].get(lvl)
            if not rs:
                continue
            ats = [_attempts_to_solve(r) for r in rs]
            curve = success_curve(ats, max_attempts)
            stats[lvl] = LevelStats(len(rs), auccess(ats, max_attempts), float(curve[-1]), curve,
                                    run_scores(ats, max_attempts))
        per_level[a] = stats
        vals = np.array([s.auccess for s in stats.values()])
        lo = hi = float("nan")
        if n_boot > 0:
            rng = np.random.default_rng([seed, *a.encode()])  # an agent's CI ignores the others
            boot = np.zeros(n_boot)
            for s in stats.values():
                idx = rng.integers(0, s.n_runs, size=(n_boot, s.n_runs))
                boot += s.scores[idx].mean(axis=1)
            boot /= len(stats)
            lo, hi = (float(q) for q in np.quantile(boot, [(1 - ci) / 2, (1 + ci) / 2]))
        corr_levels = [lvl for lvl in stats if lvl in humans]
        pr, pp = _pearson([stats[x].auccess for x in corr_levels], [humans[x] for x in corr_levels])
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


def _rich_table(title: str, head: list[str], rows: list[list[str]],
                caption: str | None = None) -> Any:
    """A right-aligned table (the first column left-aligned) for the terminal."""
    from rich import box
    from rich.table import Table

    t = Table(title=title, caption=caption, box=box.SIMPLE_HEAD)
    for i, h in enumerate(head):
        t.add_column(h, justify="left" if i == 0 else "right")
    for r in rows:
        t.add_row(*r)
    return t
