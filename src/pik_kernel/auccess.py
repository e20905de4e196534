r"""AUCCESS: the area under the success-by-attempts curve, as PHYRE defines it.

Let ``s_k`` be the fraction of runs solved within ``k`` attempts and ``w_k = log(k + 1) - log(k)``.
Then

    AUCCESS = 100 · Σ_{k=1..K} w_k s_k / Σ_{k=1..K} w_k,

with ``K = 10`` for Virtual Tools and ``K = 100`` for PHYRE (Bakhtin et al., 2019). Solving at
the first attempt is worth most; a run solved after ``K`` attempts, or never, counts zero.

Because ``s_k`` is a mean of indicators, AUCCESS is the mean over runs of a per-run score:
a run solved at attempt ``a ≤ K`` scores ``100 · (1 - log(a) / log(K + 1))`` (see
:func:`run_scores`), which makes bootstrapping over runs cheap.

The published Virtual Tools runs these are compared with are read by
:mod:`pik_kernel.published`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

__all__ = ["VT_MAX_ATTEMPTS", "auccess", "auccess_from_curve", "auccess_weights", "run_scores",
           "success_curve"]

VT_MAX_ATTEMPTS = 10


def auccess_weights(max_attempts: int = VT_MAX_ATTEMPTS) -> np.ndarray:
    r"""The weights ``w_k = log(k + 1) - log(k)``, ``k = 1..K``.

    Args:
        max_attempts: ``K``.

    Returns:
        Array of ``K`` weights; they sum to ``log(K + 1)``.
    """
    if int(max_attempts) < 1:
        raise ValueError(f"max_attempts must be at least 1, got {max_attempts}")
    k = np.arange(1, int(max_attempts) + 1, dtype=float)
    return np.log(k + 1) - np.log(k)


def _first_solves(attempts_to_solve: Iterable[int | None], max_attempts: int) -> np.ndarray:
    r"""Attempts to solve as an int array, with ``K + 1`` for unsolved (or solved after ``K``)."""
    out = []
    for a in attempts_to_solve:
        if a is None:
            out.append(max_attempts + 1)
            continue
        if isinstance(a, float) and not a.is_integer():
            raise ValueError(f"attempts to solve must be whole numbers, got {a}")
        a = int(a)
        if a < 1:
            raise ValueError(f"attempts to solve are 1-based, got {a}")
        out.append(min(a, max_attempts + 1))
    return np.asarray(out, dtype=int)


def success_curve(attempts_to_solve: Sequence[int | None],
                  max_attempts: int = VT_MAX_ATTEMPTS) -> np.ndarray:
    r"""The success curve ``s_k``: fraction of runs solved within ``k`` attempts, ``k = 1..K``.

    Args:
        attempts_to_solve: per run, the 1-based attempt that solved it, or ``None`` if unsolved.
            Values above ``max_attempts`` count as unsolved.
        max_attempts: ``K``.

    Returns:
        Array of ``K`` non-decreasing fractions in ``[0, 1]``.

    Raises:
        ValueError: no runs, or an attempt number below 1.
    """
    a = _first_solves(attempts_to_solve, int(max_attempts))
    if a.size == 0:
        raise ValueError("success_curve needs at least one run")
    k = np.arange(1, int(max_attempts) + 1)
    return (a[None, :] <= k[:, None]).mean(axis=1)


def auccess_from_curve(curve: Sequence[float]) -> float:
    r"""AUCCESS of a success curve ``s_1..s_K`` (``K = len(curve)``).

    Args:
        curve: fractions solved within ``k`` attempts.

    Returns:
        AUCCESS in ``[0, 100]``.
    """
    s = np.asarray(curve, dtype=float)
    w = auccess_weights(len(s))
    return float(100.0 * np.dot(w, s) / w.sum())


def auccess(attempts_to_solve: Sequence[int | None], max_attempts: int = VT_MAX_ATTEMPTS) -> float:
    r"""AUCCESS over runs, PHYRE's definition (``100 · Σ w_k s_k / Σ w_k``).

    Args:
        attempts_to_solve: per run, the 1-based attempt that solved it, or ``None`` if unsolved.
            Values above ``max_attempts`` count as unsolved.
        max_attempts: ``K`` (10 for Virtual Tools, 100 for PHYRE).

    Returns:
        AUCCESS in ``[0, 100]``: 100 when every run is solved at its first attempt, 0 when none
        is solved within ``K``.

    Raises:
        ValueError: no runs, or an attempt number below 1.

    Example:
        >>> round(auccess([1, 2, None, None], max_attempts=10), 2)
        42.77
    """
    return auccess_from_curve(success_curve(attempts_to_solve, max_attempts))


def run_scores(attempts_to_solve: Sequence[int | None],
               max_attempts: int = VT_MAX_ATTEMPTS) -> np.ndarray:
    r"""Per-run AUCCESS contributions; their mean is :func:`auccess`.

    A run solved at attempt ``a ≤ K`` scores ``100 · (1 - log(a) / log(K + 1))``, any other 0.

    Args:
        attempts_to_solve: per run, the solving attempt or ``None``.
        max_attempts: ``K``.

    Returns:
        Array of per-run scores in ``[0, 100]``.
    """
    a = _first_solves(attempts_to_solve, int(max_attempts)).astype(float)
    scores = 100.0 * (1.0 - np.log(a) / math.log(max_attempts + 1))
    scores[a > max_attempts] = 0.0
    return scores
