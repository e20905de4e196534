r"""AUCCESS (pik_kernel.auccess): hand-computed values and its properties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pik_kernel.auccess import auccess, auccess_weights, run_scores, success_curve

LOG11 = math.log(11)


def test_auccess_hand_computed():
    w = auccess_weights(10)
    assert np.allclose(w, [math.log((k + 1) / k) for k in range(1, 11)])
    assert math.isclose(w.sum(), LOG11)
    # s = [1/4, 1/2, 1/2, ...]: 100 * (w1/4 + (log 11 - w1)/2) / log 11
    expected = 100 * (math.log(2) / 4 + (LOG11 - math.log(2)) / 2) / LOG11
    assert math.isclose(auccess([1, 2, None, None], 10), expected)
    assert math.isclose(auccess([1, 2, None, None], 10), 42.7733793, rel_tol=1e-7)
    assert math.isclose(auccess([10], 10), 100 * math.log(11 / 10) / LOG11)
    assert auccess([11, 12, None], 10) == 0.0  # beyond K counts as unsolved
    assert math.isclose(auccess([3], 100), 100 * (1 - math.log(3) / math.log(101)))
    assert np.allclose(success_curve([1, 3, None, 12], 4), [0.25, 0.25, 0.5, 0.5])
    with pytest.raises(ValueError):
        auccess([], 10)
    with pytest.raises(ValueError):
        auccess([0], 10)


runs_st = st.lists(st.one_of(st.none(), st.integers(1, 14)), min_size=1, max_size=40)


@settings(max_examples=200, deadline=None)
@given(runs_st, st.integers(1, 12))
def test_auccess_properties(runs, k_max):
    a = auccess(runs, k_max)
    assert 0.0 <= a <= 100.0
    assert math.isclose(a, run_scores(runs, k_max).mean(), abs_tol=1e-9)
    curve = success_curve(runs, k_max)
    assert np.all(np.diff(curve) >= 0) and 0 <= curve[0] and curve[-1] <= 1
    assert auccess([1] * len(runs), k_max) == pytest.approx(100.0)
    assert auccess([None] * len(runs), k_max) == 0.0


@settings(max_examples=200, deadline=None)
@given(runs_st, st.data())
def test_auccess_monotone(runs, data):
    i = data.draw(st.integers(0, len(runs) - 1))
    old = runs[i]
    new = data.draw(st.integers(1, 14 if old is None else old))  # solve earlier (or at all)
    better = [*runs[:i], new, *runs[i + 1:]]
    assert auccess(better, 10) >= auccess(runs, 10) - 1e-9
