r"""RAND: the random baseline. Every attempt is a uniformly random legal action.

The category (the tool, in Virtual Tools) is uniform and the continuous values uniform over the
action space's bounds; illegal draws are redrawn
(:meth:`~puzzles.actions.ActionSpace.sample_legal`) and are never attempts. The agent learns
nothing from its failures: it is the "guessing" reference of Virtual Tools.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pik_kernel.agents.base import BaseAgent
from pik_kernel.episode import check_max_attempts, check_seed
from puzzles.actions import ActionSpace
from puzzles.puzzle import Puzzle
from puzzles.rollout import Rollout

__all__ = ["RandomAgent", "check_max_attempts", "check_seed"]


class RandomAgent(BaseAgent):
    r"""Uniformly random legal actions, one per attempt, until solved or out of attempts.

    Attributes:
        name: ``"random"``.
    """

    name = "random"

    def begin(self, puzzle: Puzzle, seed: int, notes: list[str]) -> _Guesses:
        rng = np.random.default_rng(np.random.SeedSequence([seed, 0x5A4D]))
        return _Guesses(puzzle.action_space, rng)


class _Guesses:
    """One episode of guessing."""

    def __init__(self, space: ActionSpace, rng: np.random.Generator) -> None:
        self.space, self.rng = space, rng

    def decide(self, attempt: int) -> Any:
        return self.space.sample_legal(self.rng)

    def observe(self, attempt: int, action: Any, rollout: Rollout | None,
                value: float | None) -> None:
        pass  # nothing to learn
