"""Causal effects, the simulator effect model, the action space and the Causal-PIK agents."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from gpytorch.kernels import ScaleKernel

from pik_kernel import gp as gp_module
from pik_kernel.action_space import TensorActionSpace
from pik_kernel.agents import CausalPIKAgent, CausalPIKConfig, Episode, RBFBOAgent
from pik_kernel.effects import (
    EFFECT_MODELS,
    CachedEffects,
    EffectParams,
    SimulatorEffects,
    effects_from_rollout,
    event_step,
    make_effect_model,
    placed_index,
)
from pik_kernel.effects.network import NetworkEffects
from pik_kernel.effects.protocol import EffectModel, RolloutEffects
from pik_kernel.kernels import PhysicsInformedKernel
from puzzles import Action, Rollout
from puzzles.families.vt.library import load_puzzle
from puzzles.rollout import SettleRule

ON_BALL = Action("obj1", 90.0, 260.0)  # falls on Basic's ball from the upper left
FAR = Action("obj1", 500.0, 500.0)  # falls to the floor far from the ball


@pytest.fixture(scope="module")
def basic():
    return load_puzzle("Basic")


def synthetic(tracks: dict[str, np.ndarray], dt: float = 0.1, status: str = "unsolved",
              half: float = 5.0) -> Rollout:
    """A hand-built rollout: ``T x 2`` centre tracks per name, boxes of half-size ``half``;
    ``"PLACED"`` is the placed body."""
    names = list(tracks)
    pos = np.stack([tracks[n] for n in names], axis=1).astype(float)
    boxes = np.concatenate([pos - half, pos + half], axis=-1)
    T = len(pos)
    return Rollout(None, status, time=dt * (T - 1), names=names, times=np.arange(T) * dt,
                   positions=pos, boxes=boxes, angles=np.zeros(pos.shape[:2]),
                   placed="PLACED" if "PLACED" in names else None)


def effects(rollout: Rollout, names: list[str], **fields) -> np.ndarray:
    """``D x 2`` effects in px/s (``scale = 1``), the event searched over the whole rollout
    unless ``horizon`` is given."""
    params = EffectParams(**{"scale": 1.0, "horizon": None, **fields})
    return effects_from_rollout(rollout, names, params).numpy()


def event(rollout: Rollout, names: list[str], **fields) -> int:
    return event_step(rollout, names, EffectParams(**{"horizon": None, **fields}))


# ---- effects of hand-built rollouts --------------------------------------------------------
def test_synthetic_event_and_effect():
    T = 61
    tool = np.stack([np.full(T, 100.0), np.linspace(400.0, 100.0, T)], axis=1)
    tool[30:] = tool[30]  # stops at y = 250 at step 30
    ball = np.tile([100.0, 200.0], (T, 1))
    ball[30:, 0] += np.arange(T - 30) * 3.0  # pushed right at 30 px/s after the event
    r = synthetic({"Ball": ball, "PLACED": tool})
    assert event(r, ["Ball"]) == 30
    e = effects(r, ["Ball"])
    np.testing.assert_allclose(e, [[30.0, 0.0]])
    # a window running past the end is clamped to the last step
    e_long = effects(r, ["Ball"], window=5.0)
    np.testing.assert_allclose(e_long, [[(T - 1 - 30) * 3.0 / 5.0, 0.0]])


def test_synthetic_threshold_and_earliest_object():
    T = 41
    tool = np.tile([0.0, 0.0], (T, 1))
    tool[:, 0] = np.linspace(0.0, 400.0, T)  # moves right at 100 px/s
    a = np.tile([100.0, 50.0], (T, 1))  # closest at step 10, 50 px away
    b = np.tile([300.0, 0.0], (T, 1))  # closest at step 30, 0 px away
    c = np.tile([200.0, 500.0], (T, 1))  # never within 100 px
    r = synthetic({"A": a, "B": b, "C": c, "PLACED": tool})
    assert event(r, ["A", "B", "C"]) == 10  # earliest closest approach under threshold
    assert event(r, ["B", "C"]) == 30
    assert event(r, ["C"]) == 0  # nothing close enough: t_event = 0
    assert event(r, ["A", "B"], threshold=20.0) == 30
    assert event(r, ["A", "B"], horizon=2.0) == 10  # B's approach lies beyond 2 s
    assert event(r, ["B"], horizon=2.0) == 0  # 100 px at 2 s: not under the threshold
    assert event(r, ["B"], threshold=150.0, horizon=2.0) == 20  # searched up to 2 s only


def test_min_change_zeroes_small_displacements():
    T = 41
    tool = np.tile([100.0, 210.0], (T, 1))
    ball = np.tile([100.0, 200.0], (T, 1))
    ball[:, 0] += np.linspace(0.0, 8.0, T)  # 4 px over the 2 s window after step 0
    r = synthetic({"Ball": ball, "PLACED": tool})
    assert event(r, ["Ball"]) == 0
    np.testing.assert_allclose(effects(r, ["Ball"]), 0.0)
    e = effects(r, ["Ball"], min_change=1.0)
    np.testing.assert_allclose(e, [[2.0, 0.0]])


def test_illegal_or_toolless_rollouts_have_zero_effects(basic):
    assert np.all(effects(Rollout(ON_BALL, "illegal"), ["Ball"]) == 0)
    assert np.all(effects(basic.baseline, ["Ball"]) == 0)  # no tool placed
    assert placed_index(basic.baseline) is None


# ---- effects of real Basic rollouts --------------------------------------------------------
def test_tool_landing_on_the_ball(basic):
    r = basic.run(ON_BALL)
    t0 = event(r, ["Ball"])
    assert t0 > 0
    e = effects(r, ["Ball"])
    assert np.linalg.norm(e) > 5.0
    t1 = t0 + 20
    c = (r.boxes[:, 0, :2] + r.boxes[:, 0, 2:]) / 2
    move = c[t1] - c[t0]
    cos = float(e[0] @ move / (np.linalg.norm(e[0]) * np.linalg.norm(move)))
    assert cos > 0.99
    assert e[0, 0] > 0  # the ball is pushed to the right, toward the goal


def test_tool_far_away(basic):
    r = basic.run(FAR)
    assert event(r, ["Ball"]) == 0
    np.testing.assert_array_equal(effects(r, ["Ball"]), 0.0)


def test_body_positions_instead_of_box_centres(basic):
    r = basic.run(ON_BALL)
    e = effects(r, ["Ball"], use_box_centres=False)
    assert e[0, 0] > 0  # a ball's box centre is its centre: same direction


# ---- the simulator effect model ------------------------------------------------------------
def test_simulator_effects_protocol_and_cache(basic, monkeypatch):
    space = TensorActionSpace(basic)
    model = SimulatorEffects(basic, space)
    assert isinstance(model, EffectModel) and isinstance(model, RolloutEffects)
    assert (model.num_objects, model.effect_dim) == (1, 2)
    assert model.max_time == pytest.approx(6.0)
    X = space.encode([ON_BALL, FAR, Action("obj1", 100.0, 215.0)])  # last one is illegal
    calls = []
    original = model.short.run
    monkeypatch.setattr(model.short, "run", lambda a, *k, **kw: calls.append(a) or
                        original(a, *k, **kw))
    cached = CachedEffects(model)
    E = cached(X.unsqueeze(0))
    assert E.shape == (1, 3, 1, 2) and E.dtype == X.dtype
    assert len(calls) == 2  # the illegal action is never simulated
    assert E[0, 0, 0, 0] > 0 and torch.all(E[0, 1:] == 0)
    full = effects_from_rollout(basic.run(ON_BALL), ["Ball"], EffectParams())
    assert torch.equal(E[0, 0], full)  # short run = full run
    E2 = cached(X.expand(4, 3, 3))  # batched, repeated rows: all from the cache
    assert len(calls) == 2 and model.simulations == 2
    assert torch.equal(E2[2], E[0])
    assert torch.equal(model(X[:1]), E[0, :1])  # the plain model simulates again, the same
    assert len(calls) == 3


def test_parallel_effects_match_serial(basic):
    space = TensorActionSpace(basic)
    _, X = space.sobol_candidates(16, seed=1)
    serial = SimulatorEffects(basic, space)(X)
    parallel = SimulatorEffects(basic, space, n_jobs=2, parallel_min=2)
    torch.testing.assert_close(parallel(X), serial)
    assert parallel.simulations == len(X)


def test_a_real_rollout_overrides_the_cache(basic):
    space = TensorActionSpace(basic)
    model = CachedEffects(SimulatorEffects(basic, space, params=EffectParams(scale=10.0)))
    x = space.encode([ON_BALL])
    before = model(x)
    # pretend the real run went elsewhere
    e = model.override(x[0], model.model.effects_of_rollout(basic.run(FAR)))
    assert torch.all(e == 0) and e.dtype == x.dtype
    assert torch.all(model(x) == 0) and not torch.all(before == 0)
    assert model.model.simulations == 1


def test_registry_builds_models_by_name(basic):
    space = TensorActionSpace(basic)
    model = make_effect_model("simulator", basic, space, params=EffectParams(scale=10.0),
                              seed=3, max_time=5.0)
    assert isinstance(model, SimulatorEffects) and isinstance(model, RolloutEffects)
    assert (model.seed, model.max_time, model.params.scale) == (3, 5.0, 10.0)
    assert set(EFFECT_MODELS) == {"learned", "simulator"}
    learned = make_effect_model("learned", basic, space, params=EffectParams(scale=10.0))
    assert isinstance(learned, NetworkEffects) and isinstance(learned, RolloutEffects)
    assert learned.params.scale == 10.0
    with pytest.raises(ValueError, match="unknown effect model 'oracle'; known: learned, "
                                         "simulator"):
        make_effect_model("oracle", basic, space)


def test_causal_pik_defaults_to_the_network_and_the_oracle_to_the_simulator():
    from pik_kernel.bench import agent_factory, build_agent

    assert CausalPIKConfig().effects.model == "learned"
    assert CausalPIKConfig.paper().effects.model == "learned"
    oracle = build_agent(agent_factory("causal-pik-oracle"))
    assert oracle.config.effects.model == "simulator"
    assert oracle.config.effects.noise == CausalPIKConfig().effects.noise


def test_noisy_simulator_effects_are_deterministic(basic):
    from puzzles.noise import NoiseParams

    space = TensorActionSpace(basic)
    a = SimulatorEffects(basic, space, noise=NoiseParams(), seed=3)
    b = CachedEffects(SimulatorEffects(basic, space, noise=NoiseParams(), seed=3))
    x = space.encode([ON_BALL])
    assert torch.equal(a(x), b(x))
    assert a(x)[0, 0, 0] > 0


def test_kernel_on_simulator_effects(basic):
    space = TensorActionSpace(basic)
    model = SimulatorEffects(basic, space)
    _, X = space.sobol_candidates(64, seed=0)
    K = ScaleKernel(PhysicsInformedKernel(CachedEffects(model)))(X).to_dense()
    assert K.shape == (len(X), len(X))
    assert torch.isfinite(K).all()
    assert model.simulations == len(X)  # each row simulated once


# ---- the action space ----------------------------------------------------------------------
def test_action_space_round_trip_and_candidates(basic):
    space = TensorActionSpace(basic)
    assert space.dim == 3 and space.cat_dims == [2] and space.cont_dims == [0, 1]
    X = space.encode([ON_BALL, Action("obj3", 300.0, 450.0)])
    torch.testing.assert_close(X, torch.tensor([[0.15, 260 / 600, 0.0], [0.5, 0.75, 2.0]],
                                               dtype=torch.double))
    back = space.decode(X)
    assert back[0].tool == "obj1" and back[0].x == pytest.approx(90.0)
    assert back[1] == Action("obj3", 300.0, 450.0)
    actions, Xc = space.sobol_candidates(256, seed=7)
    assert 0 < len(actions) <= 256 and Xc.shape == (len(actions), 3)
    assert all(basic.is_legal(a) for a in actions[:40])
    assert set(Xc[:, 2].tolist()) == {0.0, 1.0, 2.0}
    again, X2 = space.sobol_candidates(256, seed=7)
    assert again == actions and torch.equal(X2, Xc)
    raw, _ = space.sobol_candidates(256, seed=7, legal_only=False)
    assert len(raw) == 256


# ---- the agents ----------------------------------------------------------------------------
def check_episode(ep: Episode, max_attempts: int) -> None:
    assert 1 <= len(ep.attempts) <= max_attempts
    assert all(a.decision_time > 0 for a in ep.attempts)
    assert all(0.0 <= a.score <= 1.0 for a in ep.attempts)
    solved = [a.solved for a in ep.attempts]
    if ep.solved:  # stops at the first success
        assert solved.index(True) == len(solved) - 1 == ep.attempts_to_solve - 1
    else:
        assert len(ep.attempts) == max_attempts
    Episode.from_dict(ep.to_dict())


def test_causal_pik_solves_basic(basic):
    agent = CausalPIKAgent()
    for seed in (2, 1, 0):  # 4, 1 and 8 attempts when written
        ep = agent.solve(basic, max_attempts=10, seed=seed)
        assert ep.agent == "causal-pik" and ep.puzzle == "Basic" and ep.seed == seed
        check_episode(ep, 10)
        assert not any("fallback" in n for n in ep.notes)
        if ep.solved:
            break
    assert ep.solved


def test_fallback_when_fitting_fails(basic, monkeypatch):
    def broken(*args, **kwargs):
        raise torch.linalg.LinAlgError("simulated failure")

    monkeypatch.setattr(gp_module, "fit_gpytorch_mll", broken)
    config = CausalPIKConfig.of(candidates={"num_candidates": 64},
                                deliberation={"mental_samples": 1})
    ep = CausalPIKAgent(config).solve(basic, max_attempts=3, seed=5)
    check_episode(ep, 3)
    assert any("robust retry failed" in n for n in ep.notes)
    assert any("fallback" in n for n in ep.notes)
    tried = [a.action for a in ep.attempts]
    assert len(set(tried)) == len(tried)  # the fallback never repeats an action


def test_rbf_agent_runs(basic):
    config = CausalPIKConfig.of(candidates={"num_candidates": 64},
                                deliberation={"mental_samples": 1})
    ep = RBFBOAgent(config).solve(basic, max_attempts=2, seed=0)
    assert ep.agent == "rbf-bo"
    check_episode(ep, 2)
    assert not any("effect simulations" in n for n in ep.notes)  # no effect model


def test_paper_variant_runs(basic):
    config = CausalPIKConfig.of(candidates={"num_candidates": 64},
                                deliberation={"mental_samples": 1},
                                gp={"kernel_variant": "paper"})
    check_episode(CausalPIKAgent(config).solve(basic, max_attempts=2, seed=1), 2)


def test_config_validation():
    with pytest.raises(ValueError, match="DeliberationConfig.num_top"):
        CausalPIKConfig.of(deliberation={"num_top": 0})
    with pytest.raises(ValueError, match="DeliberationConfig.beta"):
        CausalPIKConfig.of(deliberation={"beta": -1.0})


def test_imagined_outcomes_are_learned_and_replaced_by_real_ones(basic):
    config = CausalPIKConfig.of(candidates={"num_candidates": 64, "prior_candidates": 32,
                                            "snap": 40.0},
                                deliberation={"num_top": 4, "mental_samples": 1,
                                              "mental_rounds": 2, "learn_from_mental": True})
    agent = CausalPIKAgent(config)
    seen = []
    original = agent._add_data

    def spy(state, actions, scores, real=False):
        original(state, actions, scores, real)
        seen.append((len(actions), real, len(state.rows), len(state.train_X)))
        assert len(state.rows) == len(state.train_X) == len(state.train_Y)
        if real:  # the executed action is in the data once, as a real outcome
            assert [r for a, r in state.rows if a == actions[0]] == [True]

    agent._add_data = spy
    ep = agent.solve(basic, max_attempts=3, seed=4)
    check_episode(ep, 3)
    imagined = [n for n, real, _, _ in seen if not real]
    assert imagined[0] == config.candidates.num_prior
    assert set(imagined[1:]) == {config.deliberation.num_top}
    assert sum(real for _, real, _, _ in seen) == len(ep.attempts)


def test_act_threshold_stops_the_rounds(basic, monkeypatch):
    config = CausalPIKConfig.of(candidates={"num_candidates": 64},
                                deliberation={"num_top": 3, "mental_samples": 1,
                                              "mental_rounds": 4, "act_threshold": 0.0})
    agent = CausalPIKAgent(config)
    calls = []
    monkeypatch.setattr(agent, "_acquisition",
                        lambda state, robust, attempt, _f=agent._acquisition:
                        calls.append(1) or _f(state, robust, attempt))
    agent.solve(basic, max_attempts=1, seed=0)
    assert len(calls) == 1  # any score reaches 0: one round only


def test_new_options_are_validated():
    for bad, where in (({"deliberation": {"mental_rounds": 0}},
                        "DeliberationConfig.mental_rounds"),
                       ({"candidates": {"prior_candidates": -1}},
                        "CandidateConfig.prior_candidates"),
                       ({"candidates": {"snap": float("nan")}}, "CandidateConfig.snap"),
                       ({"candidates": {"snap": -1.0}}, "CandidateConfig.snap")):
        with pytest.raises(ValueError, match=where):
            CausalPIKConfig.of(**bad)


def test_first_attempt_thinks_longer(basic, monkeypatch):
    config = CausalPIKConfig.of(candidates={"num_candidates": 64, "prior_candidates": 32},
                                deliberation={"num_top": 3, "mental_samples": 1,
                                              "first_mental_rounds": 3,
                                              "act_threshold": float("inf")})
    agent = CausalPIKAgent(config)
    rounds = []
    monkeypatch.setattr(agent, "_acquisition",
                        lambda state, robust, attempt, _f=agent._acquisition:
                        rounds.append(len(state.rows)) or _f(state, robust, attempt))
    ep = agent.solve(basic, max_attempts=2, seed=3)
    check_episode(ep, 2)
    assert rounds[:3] == [9, 12, 15]  # three rounds before attempt 1, each adding 3 estimates
    assert len(rounds) == 3 + (len(ep.attempts) - 1)
    for bad in (0, (2, 0), 1.5, True):
        with pytest.raises(ValueError, match="first_mental_rounds"):
            CausalPIKConfig.of(deliberation={"first_mental_rounds": bad})


def test_rounds_follow_the_first_attempts_schedule():
    config = CausalPIKConfig.of(deliberation={"first_mental_rounds": [6, 3], "mental_rounds": 2})
    assert config.deliberation.first_mental_rounds == (6, 3)
    assert [config.deliberation.rounds(a) for a in (1, 2, 3, 10)] == [6, 3, 2, 2]
    once = CausalPIKConfig.of(deliberation={"first_mental_rounds": None})
    assert once.deliberation.rounds(1) == 1
    assert [CausalPIKConfig().deliberation.rounds(a) for a in (1, 2)] == [20, 1]


def test_settle_rule_config():
    assert CausalPIKConfig().mental.settle == SettleRule()
    assert CausalPIKConfig.paper().mental.settle is None  # the paper's loop runs rollouts out
    settle = CausalPIKConfig.of(mental={"settle": {"speed": 3.0}}).mental.settle
    assert settle == SettleRule(speed=3.0)
    for bad in ({"sped": 3.0}, {"duration": 0.0}, 2.0):
        with pytest.raises(ValueError, match="(MentalConfig|mental).settle|SettleRule.duration"):
            CausalPIKConfig.of(mental={"settle": bad})


def test_rounds_draw_their_worlds_from_the_scene_pool(basic, monkeypatch):
    config = CausalPIKConfig.of(candidates={"num_candidates": 64, "prior_candidates": 32},
                                deliberation={"num_top": 2, "mental_samples": 2,
                                              "first_mental_rounds": 3,
                                              "act_threshold": float("inf")},
                                mental={"scene_pool": 5})
    agent = CausalPIKAgent(config)
    used = []
    monkeypatch.setattr(agent, "_mental_score",
                        lambda state, action, seeds, _f=agent._mental_score:
                        used.append(tuple(seeds)) or _f(state, action, seeds))
    ep = agent.solve(basic, max_attempts=2, seed=1)
    per_round = config.deliberation.num_top
    rounds = [s for s in used if s[0] >= 10_000][::per_round]  # one entry per round
    assert rounds[:3] == [(10_000, 10_001), (10_002, 10_003), (10_004, 10_000)]
    assert len(rounds) == 3 + (len(ep.attempts) - 1)
    with pytest.raises(ValueError, match="scene_pool"):
        CausalPIKConfig.of(mental={"scene_pool": 2})  # fewer worlds than mental_samples
    paper = CausalPIKConfig.paper()
    assert paper.mental.scene_pool is None
