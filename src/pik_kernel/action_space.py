r"""A puzzle's action space as tensors: the thin adapter between puzzles and BoTorch.

Bayesian optimisation works on tensors, a puzzle on actions. :class:`TensorActionSpace` wraps
a puzzle's :class:`~puzzles.actions.ActionSpace` (numpy) and gives what BoTorch needs:

* :meth:`~TensorActionSpace.encode` / :meth:`~TensorActionSpace.decode` between actions and
  ``n x d`` double tensors of the unit encoding;
* :meth:`~TensorActionSpace.bounds`, the ``2 x d`` tensor ``optimize_acqf`` takes, and
  :attr:`~TensorActionSpace.cat_dims` for ``MixedSingleTaskGP`` / ``optimize_acqf_mixed``;
* :meth:`~TensorActionSpace.sobol_candidates`, quasi-random candidate actions from torch's
  scrambled Sobol sequence, illegal ones snapped or dropped.

For Virtual Tools a row is ``[x / width, y / height, tool_index]`` (``d = 3``, column 2
categorical); a PHYRE ball would be ``[x, y, radius]`` in ``[0, 1]`` with ``cat_dims = []``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import torch
from torch import Tensor
from torch.quasirandom import SobolEngine

from puzzles.actions import ActionSpace as _PuzzleActionSpace
from puzzles.puzzle import Puzzle

__all__ = ["TensorActionSpace"]


class TensorActionSpace:
    r"""Encoding of a puzzle's actions as ``n x d`` tensors, and quasi-random candidates.

    Args:
        space: a puzzle (its :attr:`~puzzles.puzzle.Puzzle.action_space` is used) or an
            action space.

    Attributes:
        space: the wrapped :class:`~puzzles.actions.ActionSpace`.
        dim: ``d``, the number of columns of an encoded action.
        cat_dims: indices of the categorical columns (integer-valued codes); every other column
            is continuous in ``[0, 1]``.
        dtype: the dtype of encoded tensors (double, as BoTorch prefers).
    """

    dtype: torch.dtype = torch.double

    def __init__(self, space: Puzzle | _PuzzleActionSpace) -> None:
        self.space = space.action_space if isinstance(space, Puzzle) else space
        self.puzzle = self.space.puzzle
        self.dim = self.space.dim
        self.cat_dims = list(self.space.cat_dims)

    def __repr__(self) -> str:
        return f"TensorActionSpace({self.space!r})"

    def __getattr__(self, name: str) -> Any:
        # Everything else (categories, lower, upper, split, join, ...) is the wrapped space's.
        if name == "space":
            raise AttributeError(name)
        return getattr(self.space, name)

    @property
    def cont_dims(self) -> list[int]:
        r"""Indices of the continuous columns."""
        return self.space.cont_dims

    def bounds(self) -> Tensor:
        r"""``2 x d`` bounds of the encoding, as BoTorch's ``optimize_acqf`` takes them."""
        return torch.tensor(self.space.bounds(), dtype=self.dtype)

    def encode(self, actions: Sequence[Any]) -> Tensor:
        r"""``n x d`` encoding of ``n`` actions (anything the space accepts)."""
        if len(actions) == 0:
            return torch.zeros(0, self.dim, dtype=self.dtype)
        return torch.tensor(self.space.to_unit(actions), dtype=self.dtype)

    def encode_one(self, action: Any) -> Tensor:
        r"""Encode one action as a ``d`` row."""
        return self.encode([action])[0]

    def decode(self, X: Tensor) -> list[Any]:
        r"""Actions of an ``n x d`` tensor (or a single ``d`` row)."""
        return self.space.from_unit(X.detach().reshape(-1, self.dim).cpu().double().numpy())

    def legal_mask(self, actions: Sequence[Any]) -> np.ndarray:
        r"""Boolean array: which of ``actions`` are legal (fast check)."""
        return self.space.legal_mask(actions)

    def snap(self, actions: Sequence[Any], max_shift: float) -> list[Any | None]:
        r"""Each action if legal, else a legal one nearby (the space's rule) or ``None``."""
        return self.space.snap(actions, max_shift)

    def sobol_candidates(self, n: int, seed: int = 0, legal_only: bool = True,
                         skip: int = 0, snap: float = 0.0) -> tuple[list[Any], Tensor]:
        r"""Quasi-random candidate actions from a scrambled Sobol sequence.

        Args:
            n: number of points *drawn*. With ``legal_only`` the illegal ones are dropped, so
                fewer than ``n`` candidates may be returned.
            seed: seed of the Sobol scrambling.
            legal_only: drop illegal candidates (default True).
            skip: fast-forward the sequence by this many points first (to draw a fresh,
                non-overlapping set from the same scrambled sequence).
            snap: with ``legal_only``, move illegal points by up to this much to a legal one
                (:meth:`snap`) instead of dropping them; 0 drops them.

        Returns:
            The candidate actions and their ``m x d`` encoding (``m <= n``).
        """
        if n < 1:
            raise ValueError(f"n must be positive, got {n!r}")
        engine = SobolEngine(self.space.cube_dim, scramble=True, seed=int(seed))
        if skip:
            engine.fast_forward(int(skip))
        actions = self.space.from_cube(engine.draw(int(n), dtype=torch.double).numpy())
        if legal_only:
            actions = [a for a in self.snap(actions, snap) if a is not None]
        return actions, self.encode(actions)


