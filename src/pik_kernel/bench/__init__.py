r"""The benchmark: agents x levels x runs, in parallel, resumable, its summary, tables and plots.

- :mod:`~pik_kernel.bench.registry`: agents by name (:data:`AGENTS`), built with JSON config
  overrides (:func:`make_agent`).
- :mod:`~pik_kernel.bench.levels`: level names and puzzle files, their order, loading them.
- :mod:`~pik_kernel.bench.store`: the JSON Lines results file (:func:`read_results`) and
  reading an attempt's action in either record format (:func:`attempt_action`).
- :mod:`~pik_kernel.bench.executors`: joblib and Ray.
- :mod:`~pik_kernel.bench.runner`: :func:`run_benchmark`, resumable.
- :mod:`~pik_kernel.bench.summary` and :mod:`~pik_kernel.bench.tables`: :func:`summarise`
  (AUCCESS per level and per agent, bootstrap CI, correlation with humans) and its tables.
- :mod:`~pik_kernel.bench.plots`: the figures; :mod:`~pik_kernel.bench.cli`: ``pik-bench``.
- :mod:`~pik_kernel.bench.manifest`: what each archived results file in ``docs/results/`` is.

Example::

    from pik_kernel.bench import run_benchmark, summarise
    from pik_kernel.bench.tables import to_markdown

    records = run_benchmark("random", ["Basic", "Gap"], runs=20, out_path="results/vt-random.jsonl")
    print(to_markdown(summarise(records)))
"""

from pik_kernel.bench.errors import BenchmarkError, ResultsFileWarning
from pik_kernel.bench.executors import EXECUTORS, RAY_MISSING
from pik_kernel.bench.levels import (
    DEFAULT_MAX_ATTEMPTS,
    family_max_attempts,
    level_order,
    level_sources,
    load_puzzle,
    resolve_levels,
)
from pik_kernel.bench.manifest import ArchiveEntry, load_manifest
from pik_kernel.bench.migrate import RECORD_FORMAT
from pik_kernel.bench.registry import (
    AGENTS,
    agent_factory,
    agent_settings,
    build_agent,
    make_agent,
    parse_config,
)
from pik_kernel.bench.runner import RunTask, run_benchmark, run_one
from pik_kernel.bench.store import attempt_action, read_results, record_key
from pik_kernel.bench.summary import AgentStats, LevelStats, Summary, summarise
from pik_kernel.bench.tables import TABLE_REFERENCES

__all__ = [
    "AGENTS", "ArchiveEntry", "DEFAULT_MAX_ATTEMPTS", "EXECUTORS", "RAY_MISSING", "RECORD_FORMAT",
    "TABLE_REFERENCES", "AgentStats", "BenchmarkError", "LevelStats", "ResultsFileWarning",
    "RunTask", "Summary", "agent_factory", "agent_settings", "attempt_action", "build_agent",
    "family_max_attempts", "level_order", "level_sources", "load_puzzle", "load_manifest",
    "make_agent", "parse_config", "read_results", "record_key", "resolve_levels", "run_benchmark",
    "run_one", "summarise",
]
