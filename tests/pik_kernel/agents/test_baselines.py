"""Tests of the baselines: RAND (``pik_kernel.agents.random_agent``) and SSUP
(``pik_kernel.agents.ssup``), and of the object-based prior they draw from."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from pik_kernel.agents.base import Agent, Episode
from pik_kernel.agents.random_agent import RandomAgent
from pik_kernel.agents.ssup import GaussianMixturePolicy, RunningStats, SSUPAgent, SSUPConfig
from pik_kernel.auccess import auccess
from puzzles import Action
from puzzles.families.vt.library import load_puzzle
from puzzles.noise import NoiseParams
from puzzles.priors import ObjectPrior, object_areas, uniform_legal

SEEDS = (0, 1, 2)


@pytest.fixture(scope="module")
def basic():
    return load_puzzle("Basic")


@pytest.fixture(scope="module")
def falling():
    return load_puzzle("Falling_A")


@pytest.fixture(scope="module")
def ssup_basic(basic):
    """SSUP's episodes on Basic, one per seed (the most expensive part of this module)."""
    return {s: SSUPAgent().solve(basic, 10, s) for s in SEEDS}


@pytest.fixture(scope="module")
def random_basic(basic):
    return {s: RandomAgent().solve(basic, 10, s) for s in SEEDS}


def _signature(ep: Episode) -> list[tuple]:
    return [(a.action, a.solved, a.score) for a in ep.attempts]


def _check_episode(ep: Episode, puzzle, agent_name: str, max_attempts: int, seed: int) -> None:
    assert ep.agent == agent_name and ep.puzzle == puzzle.name
    assert ep.seed == seed and ep.max_attempts == max_attempts
    assert 1 <= len(ep.attempts) <= max_attempts
    solved = [a.solved for a in ep.attempts]
    assert not any(solved[:-1]), "an episode stops at its first success"
    if not ep.solved:
        assert len(ep.attempts) == max_attempts, "an unsolved episode uses every attempt"
    for a in ep.attempts:
        assert isinstance(a.action, Action) and a.action.tool in puzzle.tool_names
        assert puzzle.is_legal(a.action), "illegal actions are never attempts"
        assert a.decision_time > 0
        assert 0.0 <= a.score <= 1.0
        assert (a.score == 1.0) == a.solved
        assert puzzle.run(a.action, record=False).solved == a.solved
    back = Episode.from_dict(ep.to_dict())  # records hold the action's fields
    assert [b.action for b in back.attempts] == [puzzle.action_space.to_record(a.action)
                                                 for a in ep.attempts]
    assert [puzzle.action_space.from_record(b.action) for b in back.attempts] == \
        [a.action for a in ep.attempts]
    assert [(b.solved, b.score, b.decision_time) for b in back.attempts] == \
        [(a.solved, a.score, a.decision_time) for a in ep.attempts]


# ---- both agents ----------------------------------------------------------------------------
def test_agents_follow_the_protocol():
    assert isinstance(RandomAgent(), Agent) and RandomAgent().name == "random"
    assert isinstance(SSUPAgent(), Agent) and SSUPAgent().name == "ssup"


def test_random_episodes_are_well_formed(basic, random_basic):
    for s, ep in random_basic.items():
        _check_episode(ep, basic, "random", 10, s)


def test_ssup_episodes_are_well_formed(basic, ssup_basic):
    for s, ep in ssup_basic.items():
        _check_episode(ep, basic, "ssup", 10, s)
        assert len(ep.notes) == len(ep.attempts)


def test_small_budgets_are_respected(basic):
    small = SSUPConfig.of(sampling={"num_prior_per_category": 1},
                          deliberation={"max_sims_per_attempt": 4})
    for agent in (RandomAgent(), SSUPAgent(small)):
        ep = agent.solve(basic, max_attempts=2, seed=3)
        _check_episode(ep, basic, agent.name, 2, 3)


def test_random_is_reproducible(basic, random_basic):
    assert _signature(RandomAgent().solve(basic, 10, 1)) == _signature(random_basic[1])
    assert _signature(RandomAgent().solve(basic, 10, 0)) != _signature(random_basic[1])


def test_ssup_is_reproducible(basic, ssup_basic):
    assert _signature(SSUPAgent().solve(basic, 10, 0)) == _signature(ssup_basic[0])


# ---- SSUP solves easy levels, better than random --------------------------------------------
def test_ssup_solves_basic(ssup_basic):
    solved = [ep.solved for ep in ssup_basic.values()]
    assert sum(solved) >= 2, [ep.attempts_to_solve for ep in ssup_basic.values()]


def test_ssup_beats_random(basic, falling, ssup_basic, random_basic):
    # Falling_A is easy for SSUP (the reference SSUP solves it at the first attempt 99 % of the
    # time) and hard enough for random guesses; pooled with Basic the gap is large.
    ssup = [ep.attempts_to_solve for ep in ssup_basic.values()]
    rand = [ep.attempts_to_solve for ep in random_basic.values()]
    ssup += [SSUPAgent().solve(falling, 10, s).attempts_to_solve for s in SEEDS]
    rand += [RandomAgent().solve(falling, 10, s).attempts_to_solve for s in SEEDS]
    assert auccess(ssup) >= auccess(rand) + 15, (ssup, rand)


def test_first_attempt_budget_applies_to_the_first_attempt_only(basic):
    # An unreachable first threshold makes the first deliberation spend its whole budget; the
    # later ones keep the default budget (attempt notes count the rollouts before each).
    cfg = SSUPConfig.of(sampling={"num_prior_per_category": 1},
                        deliberation={"first_max_sims": 40, "first_act_threshold": 1.0,
                                      "act_threshold": 1.0})
    ep = SSUPAgent(cfg).solve(load_puzzle("SeeSaw"), max_attempts=2, seed=0)
    counts = [int(n.split(": ")[1].split()[0]) for n in ep.notes]
    init = cfg.sampling.num_prior_per_category * 3 * cfg.deliberation.mental_samples
    assert counts[0] == init + 40
    assert len(counts) == 1 or counts[1] == cfg.deliberation.max_sims_per_attempt


# ---- the update rule ------------------------------------------------------------------------
def _policy() -> GaussianMixturePolicy:
    return GaussianMixturePolicy(["a", "b", "c"], np.array([[100.0, 100], [300, 300], [500, 500]]),
                                 50.0, (600.0, 600.0), min_std=5.0, max_std=150.0)


def test_rewarded_point_attracts_the_mean():
    pol = _policy()
    target = np.array([160.0, 70.0])  # a point of category 0 ("a")
    before = math.dist(pol.means[0], target)
    p_before, lp_before = pol.probs[0], pol.log_prob(0, target)
    pol.update(0, target, advantage=1.0, lr=0.25)
    after = math.dist(pol.means[0], target)
    assert after == pytest.approx(0.75 * before)  # a quarter of the way, along the line
    assert np.allclose(pol.means[1:], [[300, 300], [500, 500]])  # other categories untouched
    assert pol.probs[0] > p_before and pol.log_prob(0, target) > lp_before
    for _ in range(50):
        pol.update(0, target, advantage=3.0, lr=0.25)
    assert math.dist(pol.means[0], target) < 1e-3
    assert np.allclose(pol.stds[0], 5.0)  # repeated reward at the mean narrows to min_std


def test_penalised_point_repels_the_mean():
    pol = _policy()
    bad = np.array([320.0, 310.0])  # category 1 ("b")
    before = math.dist(pol.means[1], bad)
    p_before = pol.probs[1]
    pol.update(1, bad, advantage=-1.0, lr=0.25)
    assert math.dist(pol.means[1], bad) > before
    assert pol.probs[1] < p_before
    assert np.all(pol.stds[1] > 50.0)  # failing near the mean widens the search


def test_update_keeps_the_policy_in_bounds():
    pol = _policy()
    for _ in range(20):
        pol.update(2, [10_000.0, -10_000.0], advantage=3.0, lr=1.0)
        pol.update(2, [500.0, 500.0], advantage=-3.0, lr=1.0)
    assert np.all((pol.means >= 0) & (pol.means <= 600))
    assert np.all((pol.stds >= 5.0) & (pol.stds <= 150.0))
    assert np.isclose(pol.probs.sum(), 1.0)
    pol.update(0, [0.0, 0.0], advantage=0.0, lr=1.0)  # no-op
    assert np.allclose(pol.means[0], [100, 100])


def test_policy_samples_categories_and_points():
    pol = _policy()
    pol.logits[:] = [0.0, 50.0, 0.0]  # almost surely category 1
    rng = np.random.default_rng(0)
    assert {pol.sample_category(rng) for _ in range(20)} == {1}
    pts = pol.sample_points(1, 400, rng)
    assert pts.shape == (400, 2)
    np.testing.assert_allclose(pts.mean(axis=0), [300, 300], atol=10)  # 50 / sqrt(400) = 2.5
    np.testing.assert_allclose(pts.std(axis=0), [50, 50], rtol=0.15)


def test_policy_honours_a_lower_bound():
    pol = GaussianMixturePolicy([None], np.array([[5.0, 5.0]]), 2.0, (10.0, 10.0), min_std=1.0,
                                max_std=5.0, lower=(2.0, 3.0))
    for _ in range(10):
        pol.update(0, [-100.0, -100.0], advantage=3.0, lr=1.0)
    np.testing.assert_allclose(pol.means[0], [2.0, 3.0])


def test_running_stats_baseline():
    st = RunningStats()
    assert st.advantage(0.5, 0.05, 3.0) == 0.0
    for r in (0.0, 0.2, 0.4):
        st.add(r)
    assert st.mean == pytest.approx(0.2) and st.std == pytest.approx(np.std([0.0, 0.2, 0.4]))
    assert st.advantage(0.2, 0.05, 3.0) == 0.0
    assert st.advantage(10.0, 0.05, 3.0) == 3.0 and st.advantage(-10.0, 0.05, 3.0) == -3.0


# ---- configuration --------------------------------------------------------------------------
@pytest.mark.parametrize("field,value", [
    ("num_prior_per_category", -1), ("mental_samples", 0), ("mental_samples", 2.0),
    ("act_threshold", 1.5),
    ("max_sims_per_attempt", 2), ("epsilon", -0.1), ("epsilon", float("nan")),
    ("learning_rate", 0.0), ("real_weight", -1.0), ("advantage_clip", float("inf")),
    ("min_reward_std", 0.0), ("init_std", 1.0), ("min_std", 200.0), ("max_std", -1.0),
    ("prior_sigma", 0.0), ("prior_mode", "uniform"), ("noise", 0.1), ("scene_pool", 3),
    ("retry_radius", -1.0), ("max_policy_tries", 0), ("mental_samples", True),
    ("first_max_sims", 2), ("first_max_sims", 8.0), ("first_act_threshold", 1.5),
    ("settle", 1.0), ("settle", {"speed": 1.0, "tme": 2.0}), ("reward", "distance"),
    ("prior_weights", "mass"),
])
def test_bad_config_raises_naming_the_field(field, value):
    # the shared section's own check, or the settle rule's fields named under it
    where = "(MentalConfig|SSUPConfig.mental)" if field in ("noise", "settle") else "SSUPConfig"
    section = next(f.name for f in dataclasses.fields(SSUPConfig)
                   if field in {g.name for g in dataclasses.fields(getattr(SSUPConfig(), f.name))})
    with pytest.raises(ValueError, match=f"{where}.{field}"):
        SSUPConfig.of(**{section: {field: value}})


def test_default_config_is_valid():
    cfg = SSUPConfig()
    n = cfg.deliberation.mental_samples
    assert n <= cfg.deliberation.max_sims_per_attempt and n <= cfg.mental.scene_pool
    with pytest.raises(ValueError, match="config"):
        SSUPAgent(config={"mental_samples": 4})


# ---- the prior ------------------------------------------------------------------------------
@pytest.mark.parametrize("mode", ["gaussian", "band"])
def test_prior_samples_are_legal_and_reproducible(basic, mode):
    prior = ObjectPrior(sigma=25.0, mode=mode)
    a = prior.sample_many(basic, 20, np.random.default_rng(7))
    assert a == prior.sample_many(basic, 20, np.random.default_rng(7))
    assert all(basic.is_legal(x) for x in a)
    xs = np.array([x.x for x in a])
    assert np.all(np.abs(xs - 100.0) < 125.0)  # around the ball (x = 100), 5 sd
    assert all(x.tool == "obj2" for x in (prior.sample(basic, np.random.default_rng(i), tool="obj2")
                                          for i in range(5)))


def test_band_prior_spreads_vertically(basic):
    a = ObjectPrior(sigma=25.0, mode="band").sample_many(basic, 60, np.random.default_rng(0))
    ys = np.array([x.y for x in a])
    assert ys.max() - ys.min() > 250  # the Gaussian prior keeps ~all samples within ~150 px


def test_above_below_prior_samples_under_and_over_an_object(basic):
    (x0, y0, x1, y1), = basic.baseline.boxes[0]  # the one dynamic object: the ball
    prior = ObjectPrior(sigma=10.0, mode="above-below")
    xy = prior._points(basic, ["obj1"] * 4000, np.random.default_rng(0))
    y = xy[:, 1]
    assert not np.any((y > y0) & (y < y1))  # under it or over it, never level with it
    assert 0.45 < np.mean(y < y0) < 0.55  # each half the time
    assert np.all(y >= 0) and np.all(y <= basic.height)
    pad = 0.5 * (np.ptp([x for part in basic.spec.tools["obj1"] for x, _ in part]))
    assert np.mean((xy[:, 0] > x0 - pad - 30) & (xy[:, 0] < x1 + pad + 30)) > 0.99
    legal = prior.sample_many(basic, 20, np.random.default_rng(1))
    assert all(basic.is_legal(a) for a in legal)


def test_uniform_legal(basic):
    rng = np.random.default_rng(0)
    assert all(basic.is_legal(uniform_legal(basic, rng)) for _ in range(20))


def test_area_weights_pick_objects_in_proportion_to_their_area():
    prevention = load_puzzle("Prevention_A")  # the ball (r = 15) and the 30 x 90 px blocker
    areas = object_areas(prevention)
    names = list(prevention.baseline.names)
    assert areas[names.index("Blocker")] == pytest.approx(30 * 90)
    assert areas[names.index("Ball")] == pytest.approx(math.pi * 15**2)
    pick = ObjectPrior(weights="area")._pick(prevention, len(areas), 20000,
                                             np.random.default_rng(0))
    share = np.bincount(pick, minlength=len(areas)) / pick.size
    assert share == pytest.approx(areas / areas.sum(), abs=0.01)
    uniform = ObjectPrior()._pick(prevention, len(areas), 50, np.random.default_rng(3))
    assert np.array_equal(uniform, np.random.default_rng(3).integers(len(areas), size=50))
    legal = ObjectPrior(mode="above-below", weights="area").sample_many(
        prevention, 10, np.random.default_rng(1))
    assert all(prevention.is_legal(a) for a in legal)


def test_keep_choice_reaches_narrow_regions_as_often_as_it_draws_them():
    bridge = load_puzzle("Bridge")  # the free space under the spans is small; the air over wide

    def under_span(prior):
        acts = prior.sample_many(bridge, 200, np.random.default_rng(0))
        assert all(bridge.is_legal(a) for a in acts)
        return np.mean([a.y < 110 and 200 < a.x < 400 for a in acts])

    redrawn = under_span(ObjectPrior(sigma=25.0, mode="above-below", weights="area"))
    kept = under_span(ObjectPrior(sigma=25.0, mode="above-below", weights="area",
                                  keep_choice=True))
    assert kept > 2 * redrawn and kept > 0.25  # ~0.41 of choices are under a span
    a = ObjectPrior(mode="above-below", keep_choice=True)
    assert a.sample(bridge, np.random.default_rng(4), tool="obj2").tool == "obj2"


@pytest.mark.parametrize("kwargs,field", [({"mode": "uniform"}, "mode"), ({"sigma": 0}, "sigma"),
                                          ({"max_tries": -1}, "max_tries"),
                                          ({"weights": "mass"}, "weights")])
def test_bad_prior_raises(kwargs, field):
    with pytest.raises(ValueError, match=f"ObjectPrior.{field}"):
        ObjectPrior(**kwargs)


# ---- SSUP as published -----------------------------------------------------------------------
def test_ssup_reward_is_one_minus_the_normalised_mean_distance(basic):
    from puzzles.score import baseline_distance, goal_distance, ssup_reward
    runs = [basic.run(a) for a in [("obj1", 90, 400), ("obj3", 90, 500), ("obj2", 90, 300)]]
    assert all(r.legal for r in runs)
    d_0 = baseline_distance(basic)
    expect = 1 - np.mean([goal_distance(basic, r) for r in runs]) / d_0
    assert ssup_reward(basic, runs) == pytest.approx(expect)
    assert ssup_reward(basic, runs[:1]) == 1.0  # a solved rollout reaches the goal
    assert ssup_reward(basic, [basic.baseline]) == pytest.approx(0.0)
    assert ssup_reward(basic, []) == 0.0


def test_published_preset_follows_the_paper():
    from pik_kernel.agents.ssup import published_ssup
    from pik_kernel.bench import agent_factory, build_agent
    c = SSUPConfig.published()
    noise = c.mental.noise
    assert (noise.collision_direction, noise.collision_elasticity) == (0.2, 0.2)
    assert not noise.scene_noise  # collisions only
    d = c.deliberation
    assert (d.mental_samples, d.max_sims_per_attempt, d.first_max_sims, d.reward) == (
        4, 20, None, "published")
    assert c.sampling.prior_mode == "above-below"
    assert published_ssup().config == c
    agent = build_agent(agent_factory("ssup-published"),
                        {"deliberation": {"act_threshold": 0.5}})
    assert agent.config.deliberation.act_threshold == 0.5
    assert agent.config.mental.noise == noise


def test_a_failed_placement_is_imagined_with_the_other_tools(basic):
    run = SSUPAgent(SSUPConfig.of(policy={"other_tools": True})).begin(basic, 0, [])
    run.pool = run.initialise()
    run.chosen = (run.pool[0], "best")
    failed = Action("obj1", 250.0, 400.0)  # far from the ball: fails
    rollout = basic.run(failed)
    before = (run.n_rollouts, run.stats.n)
    run.observe(1, failed, rollout, 0.0)
    others = [c.action for c in run.pool[-2:]]
    assert others == [Action("obj2", 250.0, 400.0), Action("obj3", 250.0, 400.0)]
    assert run.n_rollouts == before[0] + 2 * run.cfg.deliberation.mental_samples
    assert run.stats.n == before[1] + 3  # the real outcome and the two imagined ones
    off = SSUPAgent().begin(basic, 0, [])
    off.pool, off.chosen = [], (run.chosen[0], "best")
    off.observe(1, failed, rollout, 0.0)
    assert off.pool == [] and off.n_rollouts == 0


def test_reproduction_is_the_published_preset_with_the_archived_choices():
    from pik_kernel.bench import agent_factory, build_agent
    archived = {"sampling": {"prior_weights": "area", "prior_keep_choice": True},
                "policy": {"other_tools": True},
                "mental": {"noise": {"collision_direction": 0.1}}}
    # vt-ssup-reproduction
    assert build_agent(agent_factory("ssup-published"), archived).config == \
        SSUPConfig.reproduction()
    assert build_agent(agent_factory("ssup-reproduction")).config == SSUPConfig.reproduction()
    assert SSUPConfig.reproduction(policy={"other_tools": False}).policy.other_tools is False


def test_published_ssup_runs_an_episode(basic):
    from pik_kernel.agents.ssup import published_ssup
    agent = published_ssup()
    first = agent.solve(basic, max_attempts=3, seed=0)
    again = agent.solve(basic, max_attempts=3, seed=0)
    assert [a.action for a in first.attempts] == [a.action for a in again.attempts]
    assert 1 <= len(first.attempts) <= 3


def test_published_collision_noise_solves_unsupport_without_an_action():
    # Why reproduction() halves the collision direction noise: at noisifyWorld's 0.2 rad every
    # imagined world topples Unsupport's stack of supports, so every proposal looks solved.
    from puzzles.noise import MentalSimulator
    unsupport = load_puzzle("Unsupport")
    solved = {}
    for name, config in (("published", SSUPConfig.published()),
                         ("reproduction", SSUPConfig.reproduction())):
        sim = MentalSimulator(unsupport, config.mental.noise, seed=7)
        solved[name] = sum(sim.baseline(s).solved for s in range(6))
    assert not MentalSimulator(unsupport, NoiseParams.none()).baseline(0).solved
    assert solved["published"] == 6 and solved["reproduction"] <= 2, solved
