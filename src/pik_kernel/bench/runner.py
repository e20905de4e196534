r"""The benchmark runner: one agent x levels x runs, in parallel, resumable.

:func:`run_benchmark` runs every ``(level, seed)`` pair of one agent, in parallel (joblib
processes on one machine, or Ray tasks on a cluster: :mod:`pik_kernel.bench.executors`), and
appends each finished run to a JSON Lines file the moment it ends (:mod:`pik_kernel.bench.store`):
one line per run, written by the parent process, flushed and fsynced. Started again on the same
file it skips the ``(label, puzzle, seed)`` triples already there, so an interrupted benchmark
resumes and loses nothing; a last line cut short by a crash is ignored with a warning (and that
run is done again). An example is in :mod:`pik_kernel.bench`.
"""

from __future__ import annotations

import functools
import gc
import json
import platform
import socket
import time
import traceback
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from pik_kernel.bench.errors import BenchmarkError, BenchmarkInterrupted
from pik_kernel.bench.executors import check_executor, executor_results, import_ray
from pik_kernel.bench.levels import family_max_attempts, level_sources, load_puzzle
from pik_kernel.bench.migrate import RECORD_FORMAT
from pik_kernel.bench.registry import agent_factory, agent_settings, build_agent, parse_config
from pik_kernel.bench.store import Appender, json_default, read_results, record_key
from puzzles.families import DEFAULT_FAMILY
from puzzles.paths import OutputPathError, check_output_file


@dataclass(frozen=True)
class RunTask:
    r"""One run: an agent (factory + config) on one level with one seed.

    Attributes:
        label: the agent's name in the results.
        agent_key: its name in :data:`~pik_kernel.bench.registry.AGENTS`.
        factory: the callable building it.
        config: the config overrides (plain JSON data).
        puzzle: the level's name (the record's ``puzzle``).
        seed: the run's seed.
        max_attempts: attempts allowed.
        source: where the worker loads the level from (:func:`~pik_kernel.bench.levels.
            load_puzzle`): a puzzle file's path, or ``None`` for the family's puzzle ``puzzle``.
        family: the benchmark family (a registry name or ``"module:attribute"``).
    """

    label: str
    agent_key: str
    factory: Callable[..., Any]
    config: dict
    puzzle: str
    seed: int
    max_attempts: int
    source: str | None = None
    family: str = DEFAULT_FAMILY


def _freeze_long_lived_objects() -> None:
    r"""Move every object alive so far (modules, torch, the first agent) out of reach of
    Python's cyclic collector (``gc.freeze``), unless the process has frozen objects already:
    so once per process.

    An episode allocates many short-lived objects, and each collection of the oldest
    generation would otherwise also traverse the quarter of a million objects that the
    imports and the first agent leave alive. Collection only decides when garbage is freed,
    so no result changes; frozen objects that later become garbage are never freed.
    """
    if gc.get_freeze_count() == 0:
        gc.collect()
        gc.freeze()


def run_one(task: RunTask) -> dict:
    r"""Run one task (in a worker) and return its record, or ``{"error": ...}`` if it failed.

    The record is the agent's :meth:`Episode.to_dict` (``puzzle`` and ``seed`` are the task's)
    plus ``label``, ``agent_key``, ``config`` (the overrides), ``settings`` (the agent's full
    dataclass config, if it has one), ``wall_time`` (seconds in ``solve``),
    ``finished_at``, ``host``, ``platform`` (:func:`platform_signature`) and ``format``; a level
    loaded from a file adds ``puzzle_file`` (its path).

    Args:
        task: the run.

    Returns:
        The record, or ``{"error": traceback, "label", "puzzle", "seed"}``.
    """
    try:
        puzzle = load_puzzle(task.source or task.puzzle, task.family)
        agent = build_agent(task.factory, task.config)
        _freeze_long_lived_objects()
        t0 = time.perf_counter()
        episode = agent.solve(puzzle, max_attempts=task.max_attempts, seed=task.seed)
        wall = time.perf_counter() - t0
        rec = episode.to_dict() if hasattr(episode, "to_dict") else dict(episode)
    except Exception:  # noqa: BLE001 - reported by the parent, the run is retried on restart
        return failed_run(task, traceback.format_exc())
    rec.update(
        puzzle=task.puzzle, seed=task.seed, label=task.label, agent_key=task.agent_key,
        config=task.config, settings=agent_settings(agent), wall_time=wall,
        finished_at=datetime.now(timezone.utc).isoformat(timespec="seconds"),
        host=socket.gethostname(), platform=dict(platform_signature()), format=RECORD_FORMAT,
    )
    if task.source is not None:
        rec["puzzle_file"] = task.source
    if task.family != DEFAULT_FAMILY:
        rec["family"] = task.family
    rec.setdefault("agent", task.label)
    rec.setdefault("max_attempts", task.max_attempts)
    return rec


@functools.cache
def platform_signature() -> dict[str, Any]:
    r"""What decides the last bits of a run's floating point, beside the code and the seed.

    Runs replay action for action on a machine like the one that made them; on a CPU whose
    vector extensions differ, numpy's and torch's kernels may round differently in the last
    bit, and a later decision can then go another way (docs/results-history.md, "Replays across
    machines"). Records carry this so that such a difference can be told from a change.

    Returns:
        ``{"machine", "cpu", "numpy", "numpy_simd", "torch", "torch_cpu"}``: the architecture,
        the CPU's model name (where ``/proc/cpuinfo`` gives it), numpy's release and the SIMD
        extensions it found, torch's release and its CPU capability (e.g. ``"AVX2"``).
    """
    import numpy as np
    import torch

    try:
        simd = np.show_config(mode="dicts")["SIMD Extensions"]["found"]
    except (TypeError, KeyError):  # numpy < 1.25 has no mode="dicts"
        simd = None
    return {"machine": platform.machine(), "cpu": _cpu_model(), "numpy": np.__version__,
            "numpy_simd": simd, "torch": torch.__version__,
            "torch_cpu": torch.backends.cpu.get_cpu_capability()}


def _cpu_model() -> str | None:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            return next((line.split(":", 1)[1].strip() for line in f
                         if line.startswith("model name")), None)
    except OSError:  # not Linux
        return platform.processor() or None


def failed_run(task: RunTask, error: str) -> dict:
    r"""The result of a run that failed: ``{"error": error, "label", "puzzle", "seed"}``."""
    return {"error": error, "label": task.label, "puzzle": task.puzzle, "seed": task.seed}


def _settings_diff(old: Any, new: Any, where: str = "") -> list[str]:
    r"""Dotted names of the fields where two ``agent_settings`` values differ."""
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
        diff = _settings_diff(json.loads(json.dumps(rec.get("settings"), default=json_default)),
                              settings) if "settings" in rec else []
        if diff:
            raise BenchmarkError(
                f"{path} already holds runs of {label!r} made with other agent settings "
                f"(differing: {', '.join(diff[:6])}{' ...' if len(diff) > 6 else ''}); "
                f"use another --out or --label")


def run_benchmark(agent_factory_name: str, levels: str | Sequence[str] | None = None,
                  runs: int = 10, out_path: str | Path = "results/vt.jsonl",
                  max_attempts: int | None = None, n_jobs: int = -1,
                  executor: str = "joblib", seed0: int = 0, progress: bool = True, *,
                  agent_config: str | Mapping[str, Any] | None = None, label: str | None = None,
                  ray_address: str | None = None, family: str = DEFAULT_FAMILY,
                  notify: Callable[[str], None] | None = None) -> list[dict]:
    r"""Run an agent on levels x runs, appending each run to ``out_path`` as it ends; resumable.

    Run ``r`` of every level uses seed ``seed0 + r``. Runs already in ``out_path`` (same
    ``label``, puzzle and seed) are skipped, so calling this again after an interruption does
    only what is missing. Tasks are ordered run-major (every level's run 0 first), so a partial
    benchmark covers all levels evenly.

    Args:
        agent_factory_name: a name in :data:`AGENTS` (``"random"``, ``"ssup"``, ``"causal-pik"``,
            ``"rbf"``).
        levels: level names, level files (the project's format or a Virtual Tools level
            file; the level is named by the file's puzzle) and folders of them, a
            comma-separated string of them, or ``None`` for the 20 original levels
            (:func:`~pik_kernel.bench.levels.level_sources`).
        runs: runs per level.
        out_path: the JSON Lines results file (created with its folder if missing).
        max_attempts: attempts per run (default: the family's cap, 10 for Virtual Tools).
        n_jobs: parallel workers (joblib convention: -1 = all cores, 1 = in this process; for Ray,
            the most tasks in flight, -1 = no limit); 0 is refused.
        executor: ``"joblib"`` (processes on this machine) or ``"ray"`` (Ray tasks: the cluster
            at ``ray_address``/``RAY_ADDRESS``/``"auto"``, else a local Ray).
        seed0: the first seed.
        progress: show a progress bar (rich, on stderr).
        agent_config: config overrides for the agent factory (dict, JSON string or JSON file).
        label: the agent's name in the results (default ``agent_factory_name``); runs of the
            same agent with different configs need different labels or files.
        ray_address: address for ``ray.init``.
        family: the benchmark family: a registry name (``"vt"``) or ``"module:attribute"``
            naming a :class:`~puzzles.families.Family` (imported by every worker).
        notify: called with a line for the person running the benchmark when it resumes
            (``"resuming: K of N runs already in FILE"``) or finds every run done.

    Returns:
        The records of every requested run (those found in the file and the new ones).

    Raises:
        BenchmarkInterrupted: Ctrl-C (a :class:`KeyboardInterrupt` saying how many runs the
            file holds); running again resumes.
        BenchmarkError: unknown agent, level or executor; ``n_jobs == 0``; a bad level file;
            bad config; an ``out_path`` that cannot be written (checked before any run,
            :func:`puzzles.paths.check_output_file`); Ray missing; the file holds runs of this
            label with another config; or some runs failed (the others are saved, and running
            again retries the failed ones).
    """
    check_executor(executor, n_jobs)
    if max_attempts is None:
        max_attempts = family_max_attempts(family)
    if runs < 1 or max_attempts < 1:
        raise BenchmarkError("runs and max_attempts must be at least 1")
    if executor == "ray":
        import_ray()
    factory = agent_factory(agent_factory_name)
    config = json.loads(json.dumps(parse_config(agent_config), default=json_default))
    settings = json.loads(json.dumps(agent_settings(build_agent(factory, config)),
                                     default=json_default))  # a bad config fails here
    sources = level_sources(levels, family)
    level_names = list(sources)
    label = label or agent_factory_name
    out_path = Path(out_path)
    try:
        check_output_file(out_path, "results file")
    except OutputPathError as err:
        raise BenchmarkError(str(err)) from None

    appender = Appender(out_path)  # locked until the end
    new: list[dict] = []
    errors: list[dict] = []
    have: dict[tuple[str, str, int], dict] = {}
    wanted: set[tuple[str, str, int]] = set()
    try:
        existing = read_results(out_path)  # warns of a truncated last line
        _check_consistent(existing, label, config, max_attempts, out_path, settings)
        wanted = {(label, lvl, seed0 + r) for lvl in level_names for r in range(runs)}
        for rec in existing:
            k = record_key(rec)
            if k in wanted:
                have.setdefault(k, rec)
        tasks = [RunTask(label, agent_factory_name, factory, config, lvl, seed0 + r,
                         max_attempts, None if sources[lvl] == lvl else sources[lvl], family)
                 for r in range(runs) for lvl in level_names
                 if (label, lvl, seed0 + r) not in have]
        if have and notify is not None:
            notify(f"resuming: {len(have)} of {len(wanted)} runs already in {out_path}" if tasks
                   else f"all {len(wanted)} runs already in {out_path}: nothing to run")
        if tasks:
            appender.repair()
            results = executor_results(executor, run_one, tasks, n_jobs, ray_address,
                                       on_failure=failed_run)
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
    except KeyboardInterrupt:
        raise BenchmarkInterrupted(out_path, len(have) + len(new), len(wanted)) from None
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
    r"""A rich progress bar on stderr (or nothing): runs done of the total, and failures."""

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


