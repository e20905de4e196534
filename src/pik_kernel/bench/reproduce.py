r"""Replaying archived runs: does today's code make the same attempts?

A results record names its agent (``agent_key``), config overrides, level, seed and attempt
budget, so it can be run again. :func:`replay` does that and compares the attempts: the action,
whether it solved and its score must be identical (decision times are not compared). A refactor
shows it changed no behaviour by replaying the archives in ``docs/results/``.
"""

from __future__ import annotations

import dataclasses
import json
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from pik_kernel.bench.levels import DEFAULT_FAMILY, load_level
from pik_kernel.bench.registry import make_agent
from pik_kernel.bench.store import attempt_action

__all__ = ["Replay", "attempt_key", "replay", "replay_all"]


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


def _pin_simulator_effects(agent: Any, record: Mapping[str, Any]) -> None:
    r"""Records of format ``pik-bench/1`` were made when Causal-PIK's default effect model was
    the simulator: an agent replaying one gets that model back (its config names none)."""
    config = getattr(agent, "config", None)
    if record.get("format", "pik-bench/1") != "pik-bench/1" or not hasattr(config, "effects"):
        return
    agent.config = dataclasses.replace(
        config, effects=dataclasses.replace(config.effects, model="simulator"))


def replay(record: Mapping[str, Any]) -> Replay:
    r"""Run an archived record's agent, level and seed again and compare the attempts.

    Args:
        record: a results record (with ``agent_key``, ``config``, ``puzzle``, ``seed``,
            ``max_attempts`` and ``attempts``; ``puzzle_file`` and ``family`` if it has them).

    Returns:
        The :class:`Replay`; its ``differences`` name the first attempt that differs and a
        different number of attempts.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # archives hold flat configs
        agent = make_agent(record["agent_key"], record.get("config") or None)
    _pin_simulator_effects(agent, record)
    puzzle = load_level(record.get("puzzle_file") or record["puzzle"],
                        record.get("family", DEFAULT_FAMILY))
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
