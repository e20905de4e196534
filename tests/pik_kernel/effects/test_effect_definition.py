r"""The one effect definition (pik_kernel.effects.definition): bitwise what the rollout
definition computed before it was written once, on real Virtual Tools and PHYRE rollouts,
absolute and counterfactual; batched tracks; gradients."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pik_kernel.effects import (
    EffectParams,
    baseline_centres,
    effects_from_rollout,
    effects_from_rollouts,
    effects_from_tracks,
    event_step,
    rollout_tracks,
)
from puzzles import Rollout, Status
from puzzles.families import get_family

VT_LEVELS = ["Basic", "Catapult", "Launch_A", "Towers_A", "Falling_A", "Shafts_B"]
PHYRE_TASKS = ["00004:063", "00008:029", "00012:002", "00013:011", "00001:004"]
ACTIONS_PER_PUZZLE = 40


def _reference_effects(rollout: Rollout, names: list[str], p: EffectParams,
                       baseline: Rollout | None) -> np.ndarray:
    r"""The rollout definition as numpy computed it before the torch one replaced it (the
    archived oracle runs were made with it): the regression oracle of the tests below."""
    out = np.zeros((len(names), 2))
    placed = rollout.placed
    if (not rollout.legal or placed is None or placed not in rollout.names
            or len(rollout.times) == 0 or not names):
        return out

    def centres(r: Rollout) -> np.ndarray:
        if p.use_box_centres:
            return (r.boxes[..., 0:2] + r.boxes[..., 2:4]) / 2.0
        return r.positions

    def step_of(r: Rollout) -> float:
        return float(r.times[1] - r.times[0]) if len(r.times) > 1 else 0.1

    c = centres(rollout)
    searched = c
    if p.horizon is not None:
        last = int(np.searchsorted(rollout.times, p.horizon + 1e-9, side="right"))
        searched = c[:max(last, 1)]
    idx = [rollout.index(n) for n in names]
    dist = np.linalg.norm(searched[:, idx] - searched[:, [rollout.index(placed)]], axis=-1)
    steps = dist.argmin(axis=0)
    close = dist[steps, np.arange(len(idx))] < p.threshold
    t0 = int(steps[close].min()) if close.any() else 0
    step = step_of(rollout)
    span = int(round(p.window / step))
    t1 = min(t0 + span, len(rollout.times) - 1)
    change = c[t1, idx] - c[t0, idx]
    if p.counterfactual:
        at = rollout.times[t0] + np.array([0.0, span * step])
        k = np.clip(np.rint(at / step_of(baseline)).astype(int), 0, len(baseline.times) - 1)
        b = centres(baseline)[k][:, [baseline.index(n) for n in names]]
        change = change - (b[1] - b[0])
    moved = np.linalg.norm(change, axis=-1) >= p.min_change
    out[moved] = change[moved] / p.window
    return out / p.scale


def _real_rollouts(family: str, names: list[str], seed: int):
    r"""``(puzzle, rollouts)`` per puzzle: random legal actions run for the effects' 6 s (as
    the simulator model runs them) and to the time limit (solved runs stop early: rollouts of
    several lengths), and the no-action run (nothing placed: no effects)."""
    fam = get_family(family)
    rng = np.random.default_rng(seed)
    for name in names:
        puzzle = fam.load_puzzle(name)
        short = puzzle.with_time_limit(6.0)
        actions = [puzzle.action_space.sample_legal(rng) for _ in range(ACTIONS_PER_PUZZLE)]
        yield puzzle, [(puzzle if k % 5 == 0 else short).run(a) for k, a in enumerate(actions)
                       ] + [short.run(None)]


DEFINITIONS = [
    EffectParams(),
    EffectParams(counterfactual=True),
    EffectParams(horizon=None, threshold=60.0, min_change=3.0),
    EffectParams(use_box_centres=False, counterfactual=True, window=1.0, scale=1.0),
]


@pytest.mark.parametrize("family, names", [("vt", VT_LEVELS), ("phyre", PHYRE_TASKS)])
def test_real_rollouts_give_bitwise_the_numpy_definitions_effects(family, names):
    seen = moved = 0
    for puzzle, rollouts in _real_rollouts(family, names, seed=len(names)):
        objects = list(puzzle.dynamic_objects())
        assert len({len(r.times) for r in rollouts}) > 1
        for p in [*DEFINITIONS, EffectParams(**get_family(family).effect_defaults)]:
            baseline = puzzle.baseline if p.counterfactual else None
            batch = effects_from_rollouts(rollouts, objects, p, baseline)  # as the simulator's
            assert batch.dtype == torch.float64
            for rollout, got in zip(rollouts, batch, strict=True):
                want = _reference_effects(rollout, objects, p, baseline)
                assert np.array_equal(got.numpy(), want), (puzzle.name, p)
                assert torch.equal(effects_from_rollout(rollout, objects, p, baseline), got)
                seen += 1
                moved += bool(np.any(want != 0))
    assert moved > seen // 4  # the comparison is not one of zeros


def _fake(c: np.ndarray, placed: bool = True, dt: float = 0.1) -> Rollout:
    T, n, _ = c.shape
    names = [f"o{i}" for i in range(n - 1)] + (["PLACED"] if placed else [])
    c = c if placed else c[:, :-1]
    return Rollout(None, Status.UNSOLVED, names=names, times=np.arange(T) * dt, positions=c,
                   angles=np.zeros(c.shape[:2]), velocities=np.zeros_like(c),
                   boxes=np.concatenate([c - 5.0, c + 5.0], -1),
                   placed="PLACED" if placed else None)


# Coordinates in whole hundredths keep the tracks on the scale of a scene; ties in the closest
# approach are frequent (steps in a row at the same place) and must go to the first step.
coordinates = st.integers(0, 60000).map(lambda v: v / 100)


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, (41, 3, 2), elements=coordinates),
       arrays(np.float64, (61, 2, 2), elements=coordinates),
       st.integers(1, 41), st.floats(20, 300), st.floats(0, 20), st.booleans(),
       st.sampled_from([None, 1.0, 4.0]))
def test_random_tracks_give_bitwise_the_numpy_definitions_effects(c, b, T, threshold,
                                                                    min_change, counterfactual,
                                                                    horizon):
    c = c[:T]
    c[T // 2:] = c[T // 2]  # a run that comes to rest
    p = EffectParams(threshold=threshold, min_change=min_change, horizon=horizon,
                     counterfactual=counterfactual)
    baseline = _fake(np.concatenate([b, b[:, :1]], 1), placed=False) if counterfactual else None
    got = effects_from_rollout(_fake(c), ["o0", "o1"], p, baseline).numpy()
    assert np.array_equal(got, _reference_effects(_fake(c), ["o0", "o1"], p, baseline))


def test_a_batch_of_tracks_gives_each_tracks_effects():
    puzzle = get_family("phyre").load_puzzle(PHYRE_TASKS[0])
    objects = list(puzzle.dynamic_objects())
    p = EffectParams(**get_family("phyre").effect_defaults)
    rng = np.random.default_rng(1)
    runs = [puzzle.with_time_limit(6.0).run(puzzle.action_space.sample_legal(rng))
            for _ in range(6)]
    obj, tool, times = rollout_tracks(runs, objects)
    step = float(times[1] - times[0])
    base = torch.from_numpy(baseline_centres(puzzle.baseline, objects,
                                             np.arange(len(times) + 120) * step))
    batch = effects_from_tracks(obj, tool, step, p, base, times)
    for i in range(len(runs)):
        one = effects_from_tracks(obj[i:i + 1], tool[i:i + 1], step, p, base, times)
        assert torch.equal(batch[i], one[0])


def test_rollouts_of_different_worlds_are_refused():
    a = _fake(np.zeros((5, 2, 2)))
    b = _fake(np.zeros((5, 2, 2)), dt=0.2)
    with pytest.raises(ValueError, match="rollout 1's recorded times are not a prefix"):
        effects_from_rollouts([a, b], ["o0"], EffectParams())


def test_effects_are_differentiable_in_the_tracks():
    c = np.cumsum(np.full((61, 2, 2), 3.0), axis=0)
    c[:, 1] = c[0, 1] + 1.0  # the tool waits beside the object
    objects = torch.tensor(c[None, :, :1], requires_grad=True)
    e = effects_from_tracks(objects, torch.tensor(c[None, :, 1]), 0.1, EffectParams(scale=1.0))
    e.sum().backward()
    # e = (c[20] - c[0]) / 2: a gradient of +-1/2 at the window's two ends, nothing elsewhere.
    g = objects.grad[0, :, 0]
    assert torch.equal(g[20], torch.full((2,), 0.5)) and torch.equal(g[0], torch.full((2,), -0.5))
    assert torch.count_nonzero(g) == 4


def test_the_event_is_the_earliest_close_approach_and_refusals_are_named():
    T = 41
    tool = np.zeros((T, 2))
    tool[:, 0] = np.linspace(0.0, 400.0, T)
    a = np.tile([100.0, 50.0], (T, 1))  # closest at step 10, 50 px away
    b = np.tile([300.0, 0.0], (T, 1))  # closest at step 30
    r = _fake(np.stack([a, b, tool], 1))
    assert event_step(r, ["o0", "o1"], EffectParams(horizon=None)) == 10
    assert event_step(r, ["o1"], EffectParams(horizon=2.0)) == 0
    with pytest.raises(ValueError, match="need the no-action rollout"):
        effects_from_rollout(r, ["o0"], EffectParams(counterfactual=True))
    with pytest.raises(ValueError, match="need the no-action tracks"):
        effects_from_tracks(torch.zeros(1, 3, 1, 2), torch.zeros(1, 3, 2), 0.1,
                            EffectParams(counterfactual=True))
    with pytest.raises(ValueError, match="EffectParams.counterfactual must be True or False"):
        EffectParams(counterfactual=1)
    with pytest.raises(TypeError, match="spin_scale"):
        EffectParams(spin_scale=3.0)  # the angular-velocity state was removed
