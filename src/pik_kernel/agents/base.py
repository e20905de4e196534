r"""What every agent shares: the episode records, the agent protocol and base class.

An agent faces one puzzle, makes at most ``max_attempts`` attempts in the real simulator (an
invalid action is never simulated and is not an attempt) and stops when solved. Whatever it
imagines (noisy mental simulation, effect predictions, GP fits) costs time but no attempts.
The loop itself is :func:`pik_kernel.episode.run_episode`, the same for every agent: an agent
only decides the next action and is told the outcome.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any, Protocol, runtime_checkable

from pik_kernel.agents.mental import mental_noise  # re-exported: its old home
from pik_kernel.episode import Attempt, Deliberation, Episode, Progress, Stopwatch, run_episode
from puzzles.puzzle import Puzzle

__all__ = ["Agent", "Attempt", "BaseAgent", "Episode", "Stopwatch", "mental_noise"]


@runtime_checkable
class Agent(Protocol):
    r"""Anything that can try to solve a puzzle in a few attempts."""

    name: str

    def solve(self, puzzle: Puzzle, max_attempts: int = 10, seed: int = 0) -> Episode: ...


class BaseAgent:
    r"""An agent run by :func:`~pik_kernel.episode.run_episode`: subclasses implement
    :meth:`begin` (and may wrap the episode in :meth:`context`)."""

    name = "agent"

    def begin(self, puzzle: Puzzle, seed: int, notes: list[str]) -> Deliberation:
        r"""A new episode's :class:`~pik_kernel.episode.Deliberation`."""
        raise NotImplementedError

    @contextlib.contextmanager
    def context(self, seed: int) -> Iterator[None]:
        r"""Wraps a whole episode (nothing by default)."""
        yield

    def solve(self, puzzle: Puzzle, max_attempts: int = 10, seed: int = 0, *,
              progress: Progress | None = None, verbose: bool = False,
              **options: Any) -> Episode:
        r"""Try to solve ``puzzle`` in at most ``max_attempts`` real attempts.

        Args:
            puzzle: the puzzle.
            max_attempts: real attempts allowed; the episode stops at the first success.
            seed: the episode's seed: the same seed gives the same episode.
            progress: called after each real attempt with its number (1-based) and its
                :class:`~pik_kernel.episode.Attempt`; it changes nothing in the episode.
            verbose: print one line per attempt to stderr.
            options: passed to :func:`~pik_kernel.episode.run_episode` (``max_invalid``,
                ``on_attempt``).

        Returns:
            The episode; each attempt's ``score`` is :func:`puzzles.score.score` of its real
            rollout and ``decision_time`` the seconds spent deciding on it.

        Raises:
            TypeError: ``puzzle`` is not a puzzle.
            ValueError: a bad ``max_attempts`` or ``seed``.
        """
        return run_episode(self, puzzle, max_attempts, seed, progress=progress, verbose=verbose,
                           **options)
