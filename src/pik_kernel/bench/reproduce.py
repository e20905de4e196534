r"""Replaying archived runs: does today's code make the same attempts?

A results record names its agent (``agent_key``), the agent's whole config (``settings``),
level, seed and attempt budget, so it can be run again. :func:`replay` does that and compares
the attempts: the action, whether it solved and its score must be identical (decision times are
not compared). A record of an earlier format is first read as today's
(:func:`~pik_kernel.bench.migrate.migrate_record`). A refactor shows it changed no behaviour by
replaying the archives in ``docs/results/``.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from pik_kernel.bench.levels import load_puzzle
from pik_kernel.bench.migrate import migrate_record
from pik_kernel.bench.registry import make_agent
from pik_kernel.bench.store import attempt_action
from puzzles.families import DEFAULT_FAMILY
from puzzles.puzzle import Puzzle

__all__ = ["Replay", "attempt_key", "rebuild", "replay", "replay_all"]


def attempt_key(attempt: Mapping[str, Any]) -> tuple:
    r"""What must reproduce of one attempt record: its action, whether it solved, its score."""
    action = attempt_action(attempt)
    key = json.dumps(action, sort_keys=True) if not isinstance(action, dict) else \
        tuple(sorted(action.items()))
    return key, bool(attempt["solved"]), float(attempt["score"])


@dataclass(frozen=True)
class Replay:
    r"""One archived run run again: where the attempts first differ (empty: identical)."""

    label: str
    puzzle: str
    seed: int
    differences: tuple[str, ...]

    @property
    def identical(self) -> bool:
        return not self.differences


def rebuild(record: Mapping[str, Any]) -> tuple[Any, Puzzle]:
    r"""The agent and the puzzle of a results record, as its run had them.

    The agent is built from the record's ``settings`` (its whole config) read as today's
    (:func:`~pik_kernel.bench.migrate.migrate_record`), or, for an agent without a config
    (``settings`` null), from its ``config`` overrides.

    Args:
        record: a results record of any format (with ``agent_key``, ``settings`` and
            ``puzzle``; ``puzzle_file`` and ``family`` if it has them).

    Raises:
        BenchmarkError: the record's agent is unknown or refuses its settings (a removed
            option that the run used), or its puzzle is unknown.
    """
    record = migrate_record(record)
    settings = record.get("settings")
    agent = make_agent(record["agent_key"],
                       settings if settings is not None else record.get("config") or None)
    puzzle = load_puzzle(record.get("puzzle_file") or record["puzzle"],
                         record.get("family", DEFAULT_FAMILY))
    return agent, puzzle


def replay(record: Mapping[str, Any]) -> Replay:
    r"""Run an archived record's agent (:func:`rebuild`), level and seed again and compare the
    attempts.

    Args:
        record: a results record of any format (with ``agent_key``, ``settings``, ``puzzle``,
            ``seed``, ``max_attempts`` and ``attempts``; ``puzzle_file`` and ``family`` if it
            has them).

    Returns:
        The :class:`Replay`; its ``differences`` name the first attempt that differs and a
        different number of attempts.
    """
    agent, puzzle = rebuild(record)
    episode = agent.solve(puzzle, record["max_attempts"], record["seed"])
    new = [attempt_key(a) for a in episode.to_dict()["attempts"]]
    old = [attempt_key(a) for a in record["attempts"]]
    diffs = [f"attempt {i}: archived {a}, now {b}"
             for i, (a, b) in enumerate(zip(old, new), 1) if a != b][:1]
    if len(old) != len(new):
        diffs.append(f"{len(old)} attempts archived, {len(new)} now")
    label = str(record.get("label") or record["agent"])
    return Replay(label, str(record["puzzle"]), int(record["seed"]), tuple(diffs))


def replay_all(records: Iterable[Mapping[str, Any]], n_jobs: int = -1) -> list[Replay]:
    r""":func:`replay` of many records, in parallel (joblib), in their order."""
    from joblib import Parallel, delayed

    return Parallel(n_jobs=n_jobs)(delayed(replay)(r) for r in records)


def select(records: Iterable[Mapping[str, Any]], seeds: Sequence[int] | None = None,
           levels: Sequence[str] | None = None) -> list[Mapping[str, Any]]:
    r"""The records of the given seeds and levels (``None``: all)."""
    return [r for r in records if (seeds is None or int(r["seed"]) in seeds)
            and (levels is None or r["puzzle"] in levels)]
