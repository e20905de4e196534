r"""SSUP's policy (:class:`GaussianMixturePolicy`) and the running reward statistics that give
its updates their baseline (:class:`RunningStats`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["GaussianMixturePolicy", "RunningStats"]


class RunningStats:
    r"""Running mean and standard deviation (Welford) of the rewards seen: the baseline."""

    def __init__(self) -> None:
        self.n = 0
        self.mean = 0.0
        self._m2 = 0.0

    def add(self, x: float) -> None:
        """Include one reward."""
        self.n += 1
        d = x - self.mean
        self.mean += d / self.n
        self._m2 += d * (x - self.mean)

    @property
    def std(self) -> float:
        """Population standard deviation (0 with fewer than two rewards)."""
        return math.sqrt(self._m2 / self.n) if self.n > 1 else 0.0

    def advantage(self, r: float, min_std: float, clip: float) -> float:
        """``(r - mean) / max(std, min_std)``, clipped to ``[-clip, clip]`` (0 if empty)."""
        if self.n == 0:
            return 0.0
        return float(np.clip((r - self.mean) / max(self.std, min_std), -clip, clip))


class GaussianMixturePolicy:
    r"""SSUP's policy: a softmax over categories (tools) and, per category, a diagonal
    Gaussian over the action's continuous values (the placement point).

    ``pi(k, v) = softmax(logits)[k] * N(v; mean[k], diag(std[k]^2))``.

    Args:
        categories: the category names (one component each).
        means: ``K x c`` initial means (world units).
        stds: ``K x c`` initial standard deviations, or one number for all.
        bounds: upper bounds of the continuous values (means are kept inside
            ``[lower, bounds]``).
        min_std: lower bound of the standard deviations (one number, or one per value).
        max_std: upper bound of the standard deviations (one number, or one per value).
        lower: lower bounds of the continuous values (default 0).
    """

    def __init__(self, categories: list[Any], means: np.ndarray, stds: np.ndarray | float,
                 bounds: Any, min_std: Any = 5.0, max_std: Any = 150.0,
                 lower: Any = 0.0):
        self.categories = list(categories)
        k = len(self.categories)
        self.means = np.array(means, dtype=float).reshape(k, -1)
        c = self.means.shape[1]
        self.stds = np.broadcast_to(np.asarray(stds, dtype=float), (k, c)).copy()
        self.logits = np.zeros(k)
        self.upper = np.broadcast_to(np.asarray(bounds, dtype=float), (c,)).copy()
        self.lower = np.broadcast_to(np.asarray(lower, dtype=float), (c,)).copy()
        self.min_std = np.broadcast_to(np.asarray(min_std, dtype=float), (c,)).copy()
        self.max_std = np.broadcast_to(np.asarray(max_std, dtype=float), (c,)).copy()
        self.stds = np.clip(self.stds, self.min_std, self.max_std)

    @property
    def probs(self) -> np.ndarray:
        """Category probabilities ``softmax(logits)``."""
        z = np.exp(self.logits - self.logits.max())
        return z / z.sum()

    def log_prob(self, k: int, values: np.ndarray) -> float:
        """``log pi(k, values)``."""
        z = (np.asarray(values, dtype=float) - self.means[k]) / self.stds[k]
        return float(np.log(self.probs[k]) - 0.5 * z @ z - 0.5 * len(z) * np.log(2 * np.pi)
                     - np.log(self.stds[k]).sum())

    def sample_category(self, rng: np.random.Generator) -> int:
        return int(rng.choice(len(self.categories), p=self.probs))

    def sample_points(self, k: int, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n x c`` continuous values drawn from component ``k``'s Gaussian."""
        return self.means[k] + self.stds[k] * rng.standard_normal((n, self.means.shape[1]))

    def update(self, k: int, values: np.ndarray, advantage: float, lr: float) -> None:
        r"""One REINFORCE step on ``log pi(k, values)`` scaled by ``lr * advantage``.

        Natural-gradient (Fisher-preconditioned) form, so steps do not depend on the units:

        * mean of component ``k``: ``mu += s * (a - mu)`` with ``s = lr * advantage`` clipped
          to ``[-1, 1]`` (a positive advantage pulls the mean toward ``a``, never past it; a
          negative one pushes it away);
        * log standard deviation of that component, per axis:
          ``log sd += s / 2 * (min(z^2, 9) - 1)`` with ``z = (a - mu) / sd`` (before the mean
          step): a rewarded point far from the mean widens the Gaussian, a rewarded point near
          it narrows it, and the opposite for a negative advantage;
        * logits: ``logits += lr * advantage * (onehot(k) - softmax(logits))``.

        Means are then kept inside the bounds and standard deviations in
        ``[min_std, max_std]``.
        """
        if advantage == 0 or lr == 0:
            return
        a = np.asarray(values, dtype=float)
        step = float(np.clip(lr * advantage, -1.0, 1.0))
        z2 = np.minimum(((a - self.means[k]) / self.stds[k]) ** 2, 9.0)
        self.means[k] = np.clip(self.means[k] + step * (a - self.means[k]), self.lower,
                                self.upper)
        self.stds[k] = np.clip(self.stds[k] * np.exp(0.5 * step * (z2 - 1.0)), self.min_std,
                               self.max_std)
        onehot = np.zeros(len(self.categories))
        onehot[k] = 1.0
        self.logits += lr * advantage * (onehot - self.probs)
