"""SSUP's object prior for PHYRE's ball (``puzzles.families.phyre.priors``) and SSUP on PHYRE."""

from __future__ import annotations

import numpy as np
import pytest

from pik_kernel.agents.ssup import SSUPAgent, SSUPConfig
from puzzles.actions import UniformPrior
from puzzles.families import get_family
from puzzles.families.phyre import BallAction
from puzzles.families.phyre.priors import BallObjectPrior
from puzzles.priors import ObjectPrior

TASKS = ("00000:000", "00018:007")  # two balls on the floor; two jars (compounds) and balls


@pytest.fixture(scope="module")
def phyre():
    family = get_family("phyre")
    return {t: family.load_puzzle(t) for t in TASKS}


@pytest.fixture(scope="module")
def basic():
    return get_family("vt").load_puzzle("Basic")


def _pixels(actions) -> np.ndarray:
    return np.array([(a.x * 255, a.y * 255) for a in actions])


def _near_objects(puzzle, actions, distance: float) -> float:
    """Fraction of the balls whose centre lies within ``distance`` px of a dynamic object's."""
    objects = puzzle.baseline.positions[0]
    gaps = np.linalg.norm(_pixels(actions)[:, None] - objects[None], axis=-1).min(axis=1)
    return float(np.mean(gaps <= distance))


def test_fits_the_ball_space_only(phyre, basic):
    prior = BallObjectPrior()
    assert all(prior.fits(p.action_space) for p in phyre.values())
    assert not prior.fits(basic.action_space)
    assert not ObjectPrior().fits(phyre[TASKS[0]].action_space)
    assert UniformPrior().fits(phyre[TASKS[0]].action_space)


def test_each_space_offers_the_prior_that_fits_it(phyre, basic):
    assert isinstance(phyre[TASKS[0]].action_space.default_prior(), BallObjectPrior)
    assert phyre[TASKS[0]].action_space.default_prior(sigma=15.0) == BallObjectPrior(15.0)
    assert basic.action_space.default_prior(mode="extent") == ObjectPrior(mode="extent")
    assert ObjectPrior().fits(basic.action_space)
    assert np.array_equal(basic.action_space.pixel_size(), [1.0, 1.0])
    assert np.allclose(phyre[TASKS[0]].action_space.pixel_size(), [1 / 255, 1 / 255, 1 / 30])


@pytest.mark.parametrize("task", TASKS)
def test_samples_are_legal_ball_actions(phyre, task):
    puzzle, rng = phyre[task], np.random.default_rng(0)
    prior = BallObjectPrior()
    one = prior.sample_many(puzzle, 10, rng)
    batch = prior.sample_batch(puzzle, 60, rng)
    assert len(batch) == 60
    for a in one + batch:
        assert isinstance(a, BallAction)
        assert all(0.0 <= v <= 1.0 for v in (a.x, a.y, a.r))
    assert all(puzzle.is_legal(a) for a in one)
    assert puzzle.legal_mask(batch).all()
    assert all(puzzle.is_legal(a) for a in batch[:15])


@pytest.mark.parametrize("task", TASKS)
def test_samples_lie_near_the_dynamic_objects(phyre, task):
    puzzle = phyre[task]
    prior = BallObjectPrior()
    near = prior.sample_batch(puzzle, 150, np.random.default_rng(1))
    uniform = UniformPrior().sample_batch(puzzle, 150, np.random.default_rng(1))
    reach = 3 * prior.sigma  # 63 px of a 256 px scene
    assert _near_objects(puzzle, near, reach) >= 0.9
    assert _near_objects(puzzle, uniform, reach) < _near_objects(puzzle, near, reach) - 0.2
    radii = np.array([a.r for a in near])
    assert radii.min() < 0.1 and radii.max() > 0.6  # radii spread over the range


def test_every_dynamic_object_is_chosen(phyre):
    puzzle = phyre[TASKS[0]]  # the green ball at x 90 px, the blue one at x 192 px
    xs = _pixels(BallObjectPrior().sample_batch(puzzle, 200, np.random.default_rng(2)))[:, 0]
    assert 0.25 < np.mean(xs < 141) < 0.75


def test_seeded_samples_reproduce(phyre):
    puzzle, prior = phyre[TASKS[1]], BallObjectPrior()
    for draw in (lambda rng: prior.sample_many(puzzle, 5, rng),
                 lambda rng: prior.sample_batch(puzzle, 20, rng)):
        assert draw(np.random.default_rng(7)) == draw(np.random.default_rng(7))
        assert draw(np.random.default_rng(7)) != draw(np.random.default_rng(8))


def test_fallback_and_unchecked_samples(phyre):
    puzzle, rng = phyre[TASKS[0]], np.random.default_rng(3)
    uniform = BallObjectPrior(max_tries=0).sample_many(puzzle, 5, rng)  # uniform draws only
    assert all(puzzle.is_legal(a) for a in uniform)
    raw = [BallObjectPrior().sample(puzzle, rng, legal_only=False) for _ in range(30)]
    assert all(0.0 <= v <= 1.0 for a in raw for v in (a.x, a.y, a.r))
    centres = BallObjectPrior().centres(puzzle)
    assert centres.shape == (2, 3) and np.allclose(centres[:, 2], 0.5)


@pytest.mark.parametrize("bad", [{"sigma": 0.0}, {"sigma": float("nan")}, {"sigma": True},
                                 {"max_tries": -1}, {"max_tries": 2.5}])
def test_bad_parameters_are_refused(bad):
    with pytest.raises(ValueError, match="BallObjectPrior"):
        BallObjectPrior(**bad)


def test_a_category_is_refused(phyre):
    with pytest.raises(ValueError, match="no categories"):
        BallObjectPrior().sample(phyre[TASKS[0]], np.random.default_rng(0), True, "jar")


def test_ssup_on_phyre_uses_the_ball_prior_and_pixel_spreads(phyre):
    puzzle = phyre[TASKS[0]]
    run = SSUPAgent(SSUPConfig.of(sampling={"num_prior_per_category": 1})).begin(puzzle, 0, [])
    assert isinstance(run.prior, BallObjectPrior) and "BallObjectPrior" in run.notes[0]
    run.initialise()
    pol = run.policy
    assert isinstance(pol.means[0], np.ndarray) and pol.means.shape == (1, 3)
    assert np.allclose(pol.min_std, [5 / 255, 5 / 255, 5 / 30])
    assert np.allclose(pol.max_std, [150 / 255, 150 / 255, 1.0])  # a radius spread <= its range
    failed = BallAction(0.5, 0.5, 0.5)
    run.failed.append(failed)  # 10 px retry radius, in pixels of the centre and the radius
    assert run.near_failure(BallAction(0.5 + 9 / 255, 0.5, 0.5))
    assert not run.near_failure(BallAction(0.5 + 11 / 255, 0.5, 0.5))
    assert not run.near_failure(BallAction(0.5, 0.5, 0.5 + 11 / 30))


def test_an_ssup_episode_on_phyre_records_only_valid_attempts(phyre):
    puzzle = phyre[TASKS[0]]
    cfg = SSUPConfig.of(sampling={"num_prior_per_category": 2},
                        deliberation={"first_max_sims": 8, "max_sims_per_attempt": 8})
    ep = SSUPAgent(cfg).solve(puzzle, max_attempts=3, seed=0)
    assert 1 <= len(ep.attempts) <= 3
    assert not any("invalid" in n for n in ep.notes)
    for a in ep.attempts:
        assert isinstance(a.action, BallAction) and puzzle.is_legal(a.action)
        assert 0.0 <= a.score <= 1.0
