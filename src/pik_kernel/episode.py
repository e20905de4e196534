r"""One episode runner for every agent, after PHYRE's ``Evaluator``.

An agent only decides the next action and is told the outcome; :func:`run_episode` does the
rest, the same way for every agent:

* it validates the inputs (a :class:`~puzzles.puzzle.Puzzle`, a positive attempt budget, a
  non-negative seed), with one-line errors;
* it times each decision: everything the agent does between the end of one real attempt and
  its next action, learning from that attempt's outcome included (the first decision includes
  the agent's set-up);
* it never simulates or counts an invalid action: one that the puzzle's action space rejects,
  or an illegal placement (the puzzle reports it without simulating). The agent is told, and
  decides again; once more than ``max_invalid`` of them came, the episode ends;
* it runs each valid action in the real puzzle, scores it (:func:`puzzles.score.score`), tells
  the agent and records the :class:`Attempt`; it stops at the first
  success or when the attempt budget is spent;
* it reports each attempt, if asked (``progress``, ``verbose``), outside the decision time.

An agent implements :class:`EpisodeAgent`: ``begin`` returns a per-episode
:class:`Deliberation` with ``decide`` and ``observe``. ``context(seed)`` may wrap the episode
(Causal-PIK forks torch's generator and sets its threads there).
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any, Protocol, TextIO, runtime_checkable

import numpy as np

from puzzles.actions import ActionError
from puzzles.puzzle import Puzzle, check_instance
from puzzles.rollout import Rollout
from puzzles.score import score

__all__ = ["Attempt", "Deliberation", "Episode", "EpisodeAgent", "Progress", "Stopwatch",
           "attempt_printer", "check_max_attempts", "check_seed", "run_episode"]


@dataclass
class Attempt:
    r"""One real attempt: the action, its outcome and the seconds spent deciding on it.

    ``action`` is the puzzle's own action object (an :class:`~puzzles.actions.Action` for tool
    placements), or its record (a dict) when the attempt was read back from a results file.
    """

    action: Any
    solved: bool
    score: float
    decision_time: float


def _read_attempt(d: dict) -> Attempt:
    """An attempt record in either format: ``action`` or (before it) top-level tool, x, y."""
    if "action" in d:
        return Attempt(d["action"], d["solved"], d["score"], d["decision_time"])
    return Attempt({"tool": d["tool"], "x": d["x"], "y": d["y"]}, d["solved"], d["score"],
                   d["decision_time"])


@dataclass
class Episode:
    r"""An agent's attempts on one puzzle."""

    agent: str
    puzzle: str
    seed: int
    max_attempts: int
    attempts: list[Attempt] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def solved(self) -> bool:
        return any(a.solved for a in self.attempts)

    @property
    def attempts_to_solve(self) -> int | None:
        r"""1-based index of the solving attempt, or None."""
        for i, a in enumerate(self.attempts, 1):
            if a.solved:
                return i
        return None

    def to_dict(self) -> dict:
        r"""Plain data; each attempt's ``action`` is its record (a dataclass action's fields)."""
        return {**asdict(self), "solved": self.solved, "attempts_to_solve": self.attempts_to_solve}

    @classmethod
    def from_dict(cls, d: dict) -> Episode:
        r"""The episode of :meth:`to_dict` (or of an older record with top-level tool, x, y)."""
        return cls(d["agent"], d["puzzle"], d["seed"], d["max_attempts"],
                   [_read_attempt(a) for a in d["attempts"]], d.get("notes", []))


class Stopwatch:
    r"""Seconds since the last :meth:`lap` (decision time per attempt)."""

    def __init__(self) -> None:
        self._t = time.perf_counter()

    def lap(self) -> float:
        now = time.perf_counter()
        elapsed, self._t = now - self._t, now
        return elapsed


@runtime_checkable
class Deliberation(Protocol):
    r"""What an agent knows during one episode: it proposes actions and learns outcomes."""

    def decide(self, attempt: int) -> Any:
        r"""The action for real attempt number ``attempt`` (1-based)."""

    def observe(self, attempt: int, action: Any, rollout: Rollout | None,
                value: float | None) -> None:
        r"""The outcome of ``action``: its real rollout and score, or ``None`` for both when the
        action was invalid (not simulated, not an attempt)."""


@runtime_checkable
class EpisodeAgent(Protocol):
    r"""An agent the runner can drive."""

    name: str

    def begin(self, puzzle: Puzzle, seed: int, notes: list[str]) -> Deliberation:
        r"""Start an episode on ``puzzle``; ``notes`` collects the agent's remarks."""


def check_max_attempts(max_attempts: Any) -> int:
    r"""Validate an episode's attempt budget.

    Raises:
        ValueError: ``max_attempts`` is not a positive integer.
    """
    if isinstance(max_attempts, bool) or not isinstance(max_attempts, (int, np.integer)) \
            or max_attempts < 1:
        raise ValueError(f"max_attempts must be a positive integer, got {max_attempts!r}")
    return int(max_attempts)


def check_seed(seed: Any) -> int:
    r"""Validate an episode seed.

    Raises:
        ValueError: ``seed`` is not a non-negative integer.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return int(seed)


def check_puzzle(puzzle: Any) -> Puzzle:
    r"""Validate the puzzle of an episode.

    Raises:
        TypeError: not a :class:`~puzzles.puzzle.Puzzle` (a name says how to load one).
    """
    hint = (f"; load it first, e.g. get_family('vt').load_puzzle({puzzle!r})"
            if isinstance(puzzle, str) else "")
    return check_instance(puzzle, Puzzle, "puzzle", hint)


Progress = Callable[[int, Attempt], None]
"""A progress report: called with each real attempt's number (1-based) and its record."""


def attempt_printer(puzzle: str, max_attempts: int, stream: TextIO | None = None) -> Progress:
    r"""A :data:`Progress` report printing one line per attempt to ``stream`` (default stderr),
    e.g. ``Basic attempt 2/10: obj1 at (90.0, 400.0) solved (score 1.000, 0.41 s deciding)``."""

    def report(number: int, attempt: Attempt) -> None:
        outcome = "solved" if attempt.solved else "not solved"
        print(f"{puzzle} attempt {number}/{max_attempts}: {_action_text(attempt.action)} "
              f"{outcome} "
              f"(score {attempt.score:.3f}, {attempt.decision_time:.2f} s deciding)",
              file=stream or sys.stderr, flush=True)

    return report


def _action_text(action: Any) -> str:
    """A tool placement as ``tool at (x, y)``; any other action as itself."""
    try:
        return f"{action.tool} at ({action.x:.1f}, {action.y:.1f})"
    except (AttributeError, TypeError, ValueError):
        return str(action)


def _reports(episode: Episode, on_attempt: Callable[[Attempt], None] | None,
             progress: Progress | None, verbose: bool) -> list[Progress]:
    reports: list[Progress] = []
    if on_attempt is not None:
        reports.append(lambda number, attempt: on_attempt(attempt))
    if progress is not None:
        reports.append(progress)
    if verbose:
        reports.append(attempt_printer(episode.puzzle, episode.max_attempts))
    return reports


def run_episode(agent: EpisodeAgent, puzzle: Puzzle, max_attempts: int = 10, seed: int = 0, *,
                max_invalid: int | None = None,
                on_attempt: Callable[[Attempt], None] | None = None,
                progress: Progress | None = None, verbose: bool = False) -> Episode:
    r"""Run one episode of ``agent`` on ``puzzle``.

    Args:
        agent: the agent (:class:`EpisodeAgent`).
        puzzle: the puzzle.
        max_attempts: real attempts allowed; the episode stops at the first success.
        seed: the episode's seed (the same seed gives the same episode).
        max_invalid: invalid actions tolerated; the next one ends the episode (default
            ``10 * max_attempts``).
        on_attempt: called with each recorded attempt.
        progress: called with each recorded attempt's number (1-based) and the attempt.
        verbose: print one line per attempt to stderr (:func:`attempt_printer`).

    Reports are made after the real run and before the agent learns from it, outside the
    decision time; they change nothing in the episode.

    Returns:
        The :class:`Episode`.

    Raises:
        TypeError: ``puzzle`` is not a puzzle.
        ValueError: a bad ``max_attempts`` or ``seed``.
    """
    puzzle = check_puzzle(puzzle)
    max_attempts, seed = check_max_attempts(max_attempts), check_seed(seed)
    limit = 10 * max_attempts if max_invalid is None else max_invalid
    episode = Episode(agent.name, puzzle.name, seed, max_attempts)
    context = getattr(agent, "context", None)
    with context(seed) if context is not None else contextlib.nullcontext():
        _attempts(agent, puzzle, episode, limit,
                  _reports(episode, on_attempt, progress, verbose))
    return episode


def _attempts(agent: EpisodeAgent, puzzle: Puzzle, episode: Episode, limit: int,
              reports: list[Progress]) -> None:
    watch = Stopwatch()
    deliberation = agent.begin(puzzle, episode.seed, episode.notes)
    invalid = 0
    while len(episode.attempts) < episode.max_attempts:
        attempt = len(episode.attempts) + 1
        proposed = deliberation.decide(attempt)
        decision_time = watch.lap()
        rollout = _real_run(puzzle, proposed)
        if rollout is None or not rollout.legal:
            invalid += 1
            episode.notes.append(f"attempt {attempt}: {proposed} is invalid; not counted")
            deliberation.observe(attempt, proposed, None, None)
            if invalid > limit:
                episode.notes.append("too many invalid actions; giving up")
                break
            continue
        value = score(puzzle, rollout)
        record = Attempt(rollout.action, rollout.solved, value, decision_time)
        episode.attempts.append(record)
        for report in reports:
            report(attempt, record)
        watch.lap()  # the real rollout is not decision time; learning from it is
        deliberation.observe(attempt, rollout.action, rollout, value)
        if rollout.solved:
            break
    finish = getattr(deliberation, "finish", None)
    if finish is not None:
        finish()


def _real_run(puzzle: Puzzle, action: Any) -> Rollout | None:
    """The real rollout of ``action``, or ``None`` if the action space rejects it."""
    try:
        return puzzle.run(action)
    except ActionError:
        return None

