r"""The archive manifest: what each archived results file in ``docs/results/`` is.

``docs/results/MANIFEST.json`` maps each archive's label to an entry: its file, the agent
(registry key), the config overrides its runs were made with, the runs per level and the
seeds, the commit that last wrote the file, the ``pik-bench vt`` command that makes it again
under the defaults of that commit (it may pin fields the archived ``config`` lacks: options
that did not exist, or had other defaults, when it ran; its ``--config`` is in today's
sections and names, as the records' configs are since their migration,
:func:`~pik_kernel.bench.migrate.migrate_record`), and a one-sentence note.

Example::

    from pik_kernel.bench.manifest import load_manifest

    entry = load_manifest()["causal-pik-first10"]
    entry.file, entry.config, entry.runs  # "vt-causal-pik-first10.jsonl.gz", {...}, 50
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pik_kernel.bench.errors import BenchmarkError
from pik_kernel.bench.store import record_key

RESULTS_DIR = Path(__file__).resolve().parents[3] / "docs" / "results"
MANIFEST_NAME = "MANIFEST.json"
ARCHIVE_GLOB = "*.jsonl.gz"


@dataclass(frozen=True)
class ArchiveEntry:
    r"""One archived results file.

    Attributes:
        label: the runs' ``label``.
        file: the file's name in ``docs/results/``.
        agent: the registry key (the records' ``agent_key``).
        config: the config overrides the runs were made with (the records' ``config``); a
            list of them, in seed order, for a file whose seeds were run in pieces with
            different overrides of the same agent (a setting pinned after its default
            changed).
        runs: runs per level.
        seeds: the first and last seed.
        commit: the (short) commit that last wrote the file.
        command: the ``pik-bench vt`` command of ``scripts/make_results.sh`` that makes it.
        note: what the row is.
    """

    label: str
    file: str
    agent: str
    config: dict[str, Any] | list[dict[str, Any]]
    runs: int
    seeds: tuple[int, int]
    commit: str
    command: str
    note: str


def load_manifest(path: str | Path | None = None) -> dict[str, ArchiveEntry]:
    r"""The archive manifest.

    Args:
        path: the manifest file (default ``docs/results/MANIFEST.json`` of this checkout).

    Returns:
        ``{label: ArchiveEntry}`` in the file's order.

    Raises:
        FileNotFoundError: no manifest (an installed package has no ``docs/``).
        BenchmarkError: an entry lacks a field or has an unknown one.
    """
    path = Path(path) if path is not None else RESULTS_DIR / MANIFEST_NAME
    data = json.loads(path.read_text())
    out: dict[str, ArchiveEntry] = {}
    for label, entry in data.items():
        try:
            first, last = entry["seeds"]
            out[label] = ArchiveEntry(label=label, **{**entry, "seeds": (int(first), int(last))})
        except (TypeError, KeyError, ValueError) as err:
            raise BenchmarkError(f"{path}: bad entry {label!r}: {err}") from None
    return out


def describe_records(records: Iterable[Mapping[str, Any]]) -> dict[str, Any]:
    r"""What a results file's records say about themselves, in the manifest's terms.

    Args:
        records: the records of one file (one label).

    Returns:
        ``{"label", "agent", "config", "runs", "seeds"}``; ``runs`` is the number of seeds if
        every level has the same seeds, else ``None``; ``label`` and ``agent`` are ``None`` if
        the records disagree; ``config`` is the records' one config, or the list of their
        distinct configs in order of their first seed.
    """
    recs = list(records)

    def one(values: Iterable[Any]) -> Any:
        distinct = {json.dumps(v, sort_keys=True) for v in values}
        return json.loads(distinct.pop()) if len(distinct) == 1 else None

    keys = [record_key(r) for r in recs]
    by_level: dict[str, set[int]] = {}
    for _, lvl, seed in keys:
        by_level.setdefault(lvl, set()).add(seed)
    seed_sets = {frozenset(s) for s in by_level.values()}
    seeds = sorted({s for _, _, s in keys})
    return {
        "label": one(k[0] for k in keys),
        "agent": one(r.get("agent_key") for r in recs),
        "config": _configs(recs, [k[2] for k in keys]),
        "runs": len(seeds) if len(seed_sets) == 1 else None,
        "seeds": (seeds[0], seeds[-1]) if seeds else None,
    }


def _configs(records: list[Mapping[str, Any]],
             seeds: list[int]) -> dict[str, Any] | list[dict[str, Any]]:
    """The records' config, or their distinct configs in order of their first seed (``seeds``:
    each record's)."""
    distinct: dict[str, dict[str, Any]] = {}
    for i in sorted(range(len(records)), key=seeds.__getitem__):
        config = records[i].get("config", {})
        distinct.setdefault(json.dumps(config, sort_keys=True), config)
    configs = list(distinct.values())
    return configs[0] if len(configs) == 1 else configs
