"""Snapping placements onto surfaces, and the priors and candidates that use it."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pik_kernel.action_space import TensorActionSpace
from puzzles import Action
from puzzles.families.vt.library import load_puzzle
from puzzles.priors import ObjectPrior
from puzzles.snap import snap_vertical


@pytest.fixture(scope="module")
def bridge():
    return load_puzzle("Bridge")


def test_point_in_the_floor_rests_on_it(bridge):
    # obj1 on Bridge is legal from y = 46.5 up at x = 283 (it then rests on the floor).
    [snapped] = snap_vertical(bridge, [Action("obj1", 283.0, 30.0)], margin=0.5)
    assert snapped.tool == "obj1" and snapped.x == 283.0
    assert 46.5 <= snapped.y <= 47.5
    assert bridge.is_legal(snapped)
    assert not bridge.legal_mask([Action("obj1", 283.0, snapped.y - 1.5)])[0]


def test_legal_actions_are_unchanged_and_hopeless_ones_dropped(bridge):
    legal = Action("obj1", 283.0, 300.0)
    deep = Action("obj1", 283.0, 30.0)
    out = snap_vertical(bridge, [legal, deep], max_shift=8.0, step=4.0)
    assert out[0] == legal
    assert out[1] is None  # the floor's surface is more than 8 px above
    assert snap_vertical(bridge, [legal, deep], max_shift=0.0) == [legal, None]  # drop only


def test_bad_arguments_name_the_value(bridge):
    with pytest.raises(ValueError, match="step"):
        snap_vertical(bridge, [Action("obj1", 1.0, 1.0)], step=0.0)
    with pytest.raises(ValueError, match="max_shift"):
        snap_vertical(bridge, [Action("obj1", 1.0, 1.0)], max_shift=2.0, step=4.0)
    with pytest.raises(ValueError, match="margin"):
        snap_vertical(bridge, [Action("obj1", 1.0, 1.0)], margin=-1.0)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(st.lists(st.tuples(st.sampled_from(["obj1", "obj2", "obj3"]),
                          st.floats(1, 599), st.floats(1, 599)), min_size=1, max_size=12),
       st.floats(4, 80))
def test_snapped_actions_are_legal_vertical_moves(bridge, raw, max_shift):
    actions = [Action(t, x, y) for t, x, y in raw]
    out = snap_vertical(bridge, actions, max_shift=max_shift)
    assert len(out) == len(actions)
    legal_before = bridge.legal_mask(actions)
    for a, b, was_legal in zip(actions, out, legal_before, strict=True):
        if was_legal:
            assert b == a
        elif b is not None:
            assert b.tool == a.tool and b.x == a.x
            assert 0 < abs(b.y - a.y) <= max_shift + 0.5 + 1e-9
    kept = [b for b in out if b is not None]
    assert bridge.legal_mask(kept).all() if kept else True


def _first_legal_offsets_checking_all(puzzle, actions, max_shift, step):
    """The nearest-first search done the plain way: every offset of every action checked."""
    offs = np.stack([k := np.arange(1, int(max_shift // step) + 1) * step, -k], 1).ravel()
    ok = puzzle.legal_mask([Action(a.tool, a.x, a.y + d) for a in actions for d in offs])
    ok = ok.reshape(len(actions), len(offs))
    return [offs[row.argmax()] if row.any() else None for row in ok]


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(st.lists(st.tuples(st.sampled_from(["obj1", "obj2", "obj3"]),
                          st.floats(1, 599), st.floats(1, 599)), min_size=1, max_size=12),
       st.sampled_from([8.0, 20.0, 60.0]))
def test_snapping_finds_the_offset_that_checking_every_offset_finds(bridge, raw, max_shift):
    # The search checks offsets one at a time for the actions still without a legal one;
    # with refine=0 and margin=0 the result is the first legal offset itself.
    actions = [a for a in (Action(t, x, y) for t, x, y in raw)
               if not bridge.legal_mask([a])[0]]
    out = snap_vertical(bridge, actions, max_shift=max_shift, step=4.0, margin=0.0, refine=0)
    expected = _first_legal_offsets_checking_all(bridge, actions, max_shift, 4.0)
    assert [None if b is None else b.y - a.y for a, b in zip(actions, out, strict=True)] == [
        None if d is None else pytest.approx(d, abs=1e-9) for d in expected]


def test_snapped_candidates_add_surface_placements(bridge):
    space = TensorActionSpace(bridge)
    dropped, _ = space.sobol_candidates(300, seed=1)
    snapped, X = space.sobol_candidates(300, seed=1, snap=60.0)
    assert len(snapped) > len(dropped)
    assert set(dropped) <= set(snapped)
    assert X.shape == (len(snapped), 3)
    assert bridge.legal_mask(snapped).all()


def test_extent_prior_covers_a_long_object(bridge):
    # BridgeL spans x = 122..299 (centre 210): the extent prior reaches its ends, a Gaussian
    # around the centre with the same jitter does not.
    rng = np.random.default_rng(0)
    extent = ObjectPrior(sigma=5.0, mode="extent", snap=60.0).sample_many(bridge, 200, rng)
    band = ObjectPrior(sigma=5.0, mode="band").sample_many(bridge, 200, np.random.default_rng(0))
    assert all(bridge.is_legal(a) for a in extent[:20])

    def near_right_end(actions):
        return sum(260 < a.x < 300 for a in actions)

    assert near_right_end(extent) >= 10
    assert near_right_end(band) == 0


def test_prior_rejects_bad_snap():
    with pytest.raises(ValueError, match="snap"):
        ObjectPrior(snap=-1.0)

