r"""Action spaces: how puzzle actions become GP inputs, and where candidate actions come from.

Bayesian optimisation works on tensors, a puzzle on actions. An :class:`ActionSpace` is the
seam between the two: it encodes actions as rows of an ``n x d`` tensor, decodes rows back,
says which columns are categorical (for mixed-variable GPs such as botorch's
``MixedSingleTaskGP``) and draws quasi-random candidate actions for the acquisition function.

:class:`VTActionSpace` fills the seam for Virtual Tools: a row is
``[x / width, y / height, tool_index]`` (``d = 3``; column 2 is categorical). A PHYRE action
space would subclass :class:`ActionSpace` the same way with three continuous columns
``[x, y, radius]`` in ``[0, 1]`` and ``cat_dims = []``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any

import numpy as np
import torch
from torch import Tensor
from torch.quasirandom import SobolEngine

from puzzles import Action, Puzzle
from puzzles.families.vt.placement import snap_vertical

__all__ = ["ActionSpace", "VTActionSpace"]


class ActionSpace(ABC):
    r"""Encoding of a puzzle's actions as ``n x d`` tensors, and quasi-random candidates.

    Attributes:
        dim: ``d``, the number of columns of an encoded action.
        cat_dims: Indices of the categorical columns (integer-valued codes); every other column
            is continuous in ``[0, 1]``.
        dtype: The dtype of encoded tensors (double, as botorch prefers).
    """

    dim: int
    cat_dims: list[int]
    dtype: torch.dtype = torch.double

    @abstractmethod
    def encode(self, actions: Sequence[Any]) -> Tensor:
        r"""Encode actions.

        Args:
            actions: ``n`` actions (anything the puzzle accepts).

        Returns:
            An ``n x d`` tensor.
        """

    @abstractmethod
    def decode(self, X: Tensor) -> list[Any]:
        r"""Decode rows back into actions.

        Args:
            X: An ``n x d`` tensor (or a single ``d`` row).

        Returns:
            ``n`` actions.
        """

    @abstractmethod
    def legal_mask(self, actions: Sequence[Any]) -> np.ndarray:
        r"""Boolean array: which of ``actions`` are legal."""

    def snap(self, actions: Sequence[Any], max_shift: float) -> list[Any | None]:
        r"""Move illegal actions to a nearby legal one where the space knows how.

        Args:
            actions: ``n`` actions.
            max_shift: How far an action may move (the space's units).

        Returns:
            ``n`` entries: the action if legal, else a legal replacement or ``None``. The base
            class, and any space with ``max_shift <= 0``, only drops illegal actions.
        """
        mask = self.legal_mask(actions)
        return [a if ok else None for a, ok in zip(actions, mask, strict=True)]

    @abstractmethod
    def _sobol_to_actions(self, U: Tensor) -> list[Any]:
        r"""Map ``n x sobol_dim`` points of the unit cube to actions."""

    @property
    @abstractmethod
    def sobol_dim(self) -> int:
        r"""Dimension of the unit cube that :meth:`sobol_candidates` draws from."""

    @property
    def cont_dims(self) -> list[int]:
        r"""Indices of the continuous columns."""
        return [i for i in range(self.dim) if i not in self.cat_dims]

    def encode_one(self, action: Any) -> Tensor:
        r"""Encode one action as a ``d`` row."""
        return self.encode([action])[0]

    def sobol_candidates(self, n: int, seed: int = 0, legal_only: bool = True,
                         skip: int = 0, snap: float = 0.0) -> tuple[list[Any], Tensor]:
        r"""Quasi-random candidate actions from a scrambled Sobol sequence.

        Args:
            n: Number of points *drawn*. With ``legal_only`` the illegal ones are dropped, so
                fewer than ``n`` candidates may be returned.
            seed: Seed of the Sobol scrambling.
            legal_only: Drop illegal candidates (default True).
            skip: Fast-forward the sequence by this many points first (to draw a fresh,
                non-overlapping set from the same scrambled sequence).
            snap: With ``legal_only``, move illegal points by up to this much to a legal one
                (:meth:`snap`) instead of dropping them; 0 drops them.

        Returns:
            The candidate actions and their ``m x d`` encoding (``m <= n``).
        """
        if n < 1:
            raise ValueError(f"n must be positive, got {n!r}")
        engine = SobolEngine(self.sobol_dim, scramble=True, seed=int(seed))
        if skip:
            engine.fast_forward(int(skip))
        U = engine.draw(int(n), dtype=torch.double)
        actions = self._sobol_to_actions(U)
        if legal_only:
            actions = [a for a in self.snap(actions, snap) if a is not None]
        X = self.encode(actions) if actions else torch.zeros(0, self.dim, dtype=self.dtype)
        return actions, X


class VTActionSpace(ActionSpace):
    r"""Virtual Tools actions ``(tool, x, y)`` as rows ``[x / width, y / height, tool_index]``.

    Column 2 is categorical: the tool's index in ``puzzle.tool_names``. Sobol candidates use a
    three-dimensional scrambled Sobol sequence: the first two coordinates are the position in
    the world and the third, cut into ``len(tool_names)`` equal intervals, is the tool (so tools
    are stratified like positions).

    Args:
        puzzle: The puzzle whose actions are encoded.
    """

    dim = 3
    cat_dims = [2]

    def __init__(self, puzzle: Puzzle) -> None:
        self.puzzle = puzzle
        self.tools = list(puzzle.tool_names)
        self.width = float(puzzle.width)
        self.height = float(puzzle.height)

    def __repr__(self) -> str:
        return f"VTActionSpace({self.puzzle.name!r}, tools={self.tools})"

    @property
    def sobol_dim(self) -> int:
        return 3

    @property
    def num_tools(self) -> int:
        return len(self.tools)

    def encode(self, actions: Sequence[Any]) -> Tensor:
        rows = []
        for action in actions:
            a = Action.coerce(action)
            if a.tool not in self.tools:
                raise ValueError(f"unknown tool {a.tool!r}; tools are {self.tools}")
            rows.append((a.x / self.width, a.y / self.height, float(self.tools.index(a.tool))))
        if not rows:
            return torch.zeros(0, self.dim, dtype=self.dtype)
        return torch.tensor(rows, dtype=self.dtype)

    def decode(self, X: Tensor) -> list[Action]:
        X = X.detach().reshape(-1, self.dim).cpu().double().numpy()
        out = []
        for x, y, k in X:
            tool = self.tools[int(np.clip(round(float(k)), 0, self.num_tools - 1))]
            out.append(Action(tool, float(x) * self.width, float(y) * self.height))
        return out

    def legal_mask(self, actions: Sequence[Any]) -> np.ndarray:
        if len(actions) == 0:
            return np.zeros(0, dtype=bool)
        return self.puzzle.legal_mask(actions)

    def snap(self, actions: Sequence[Any], max_shift: float) -> list[Action | None]:
        r"""Illegal placements move vertically onto the nearest surface
        (:func:`puzzles.families.vt.placement.snap_vertical`, ``max_shift`` in px; 0 drops them)."""
        return snap_vertical(self.puzzle, actions, max_shift=max_shift)

    def _sobol_to_actions(self, U: Tensor) -> list[Action]:
        U = U.numpy()
        k = np.minimum((U[:, 2] * self.num_tools).astype(int), self.num_tools - 1)
        return [Action(self.tools[t], float(u[0]) * self.width, float(u[1]) * self.height)
                for u, t in zip(U, k, strict=True)]
