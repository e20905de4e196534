r"""RAND: the random baseline. Every attempt is a uniformly random legal action.

The tool is uniform over the puzzle's tools and the placement point uniform over the world;
illegal draws are redrawn (by the puzzle's own legality) and are never attempts. The agent
learns nothing from its failures: it is the "guessing" reference of Virtual Tools.
"""

from __future__ import annotations

import numpy as np

from pik_kernel.agents.base import Attempt, Episode, Stopwatch
from puzzles import Puzzle
from puzzles.families.vt.priors import uniform_legal
from puzzles.score import score


def check_max_attempts(max_attempts: int) -> int:
    """Validate the attempt budget of an episode.

    Raises:
        ValueError: ``max_attempts`` is not a positive integer.
    """
    if isinstance(max_attempts, bool) or not isinstance(max_attempts, (int, np.integer)) \
            or max_attempts < 1:
        raise ValueError(f"max_attempts must be a positive integer, got {max_attempts!r}")
    return int(max_attempts)


def check_seed(seed: int) -> int:
    """Validate an episode seed.

    Raises:
        ValueError: ``seed`` is not a non-negative integer.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return int(seed)


class RandomAgent:
    r"""Uniformly random legal actions, one per attempt, until solved or out of attempts.

    Attributes:
        name: ``"random"``.
    """

    name = "random"

    def solve(self, puzzle: Puzzle, max_attempts: int = 10, seed: int = 0) -> Episode:
        r"""Attempt a puzzle with random legal actions.

        Args:
            puzzle: the puzzle.
            max_attempts: at most this many real attempts; the episode stops at the first
                success.
            seed: the episode's random seed (the same seed gives the same episode).

        Returns:
            The episode; each attempt's ``score`` is :func:`puzzles.score.score` of its real
            rollout and ``decision_time`` the seconds spent drawing it.

        Raises:
            ValueError: a bad ``max_attempts`` or ``seed``.
        """
        max_attempts, seed = check_max_attempts(max_attempts), check_seed(seed)
        rng = np.random.default_rng(np.random.SeedSequence([seed, 0x5A4D]))
        episode = Episode(self.name, puzzle.name, seed, max_attempts)
        watch = Stopwatch()
        for _ in range(max_attempts):
            action = uniform_legal(puzzle, rng)
            decision_time = watch.lap()
            rollout = puzzle.run(action)
            episode.attempts.append(Attempt(action.tool, action.x, action.y, rollout.solved,
                                            score(puzzle, rollout), decision_time))
            watch.lap()  # the real run is not decision time
            if rollout.solved:
                break
        return episode
