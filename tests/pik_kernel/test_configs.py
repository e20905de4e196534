"""The nested, frozen agent configs: fields set through their sections only (``.of(...)``,
presets, the benchmark's JSON configs), one vocabulary across the agents, derived budgets."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import replace

import pytest

from pik_kernel.agents import (
    CandidateConfig,
    CausalPIKAgent,
    CausalPIKConfig,
    DeliberationConfig,
    EffectsConfig,
    GPConfig,
    MentalConfig,
    PolicyConfig,
    SamplingConfig,
    SSUPConfig,
    SSUPDeliberation,
)
from pik_kernel.agents.ssup import causal_pik_first_rollouts, matched_first_budget
from pik_kernel.bench import BenchmarkError, make_agent
from pik_kernel.configs import UnknownFieldError
from pik_kernel.effects import EffectParams
from puzzles.noise import NoiseParams


def test_of_sets_fields_through_their_sections():
    cfg = CausalPIKConfig.of(candidates={"num_candidates": 64}, mental={"settle": None},
                             deliberation={"beta": 1.0}, gp={"jitter": 1e-2})
    assert cfg == CausalPIKConfig(candidates=CandidateConfig(num_candidates=64),
                                  deliberation=DeliberationConfig(beta=1.0),
                                  gp=GPConfig(jitter=1e-2), mental=MentalConfig(settle=None))
    assert CausalPIKConfig.of() == CausalPIKConfig()
    ssup = SSUPConfig.of(deliberation={"mental_samples": 2}, sampling={"epsilon": 0.5},
                         policy={"init_std": 40.0})
    assert ssup == SSUPConfig(sampling=SamplingConfig(epsilon=0.5),
                              deliberation=SSUPDeliberation(mental_samples=2),
                              policy=PolicyConfig(init_std=40.0),
                              mental=MentalConfig(scene_pool=12))
    assert SSUPConfig.of() == SSUPConfig()


def test_of_takes_whole_sections_and_nested_fields():
    gp = GPConfig(kernel_variant="paper")
    assert CausalPIKConfig.of(gp=gp).gp is gp
    noisy = CausalPIKConfig.of(mental={"noise": {"position_static": 1.0}})
    assert noisy.mental.noise == replace(CausalPIKConfig().mental.noise, position_static=1.0)
    params = EffectParams(scale=10.0)
    assert CausalPIKConfig.of(effects={"params": params}).effects == EffectsConfig(params=params)


@pytest.mark.parametrize("name, where", [
    ("num_candidates", "candidates.num_candidates"), ("settle", "mental.settle"),
    ("n_sims", None), ("candidate_snap", None), ("effect_noise", None), ("bogus", None)])
def test_a_field_outside_its_section_is_refused(name, where):
    with pytest.raises(UnknownFieldError, match=f"unknown config field.*{name}.* of "
                                                "CausalPIKConfig"):
        CausalPIKConfig.of(**{name: 1})
    with pytest.raises(TypeError):
        CausalPIKConfig(**{name: 1})  # the sections are the only top-level fields
    if where is not None:  # a close name is its dotted one
        with pytest.raises(UnknownFieldError, match=f"did you mean {where!r}"):
            CausalPIKConfig.of(**{name + "x": 1})


def test_ssup_unknown_name_lists_the_sections():
    with pytest.raises(UnknownFieldError, match="of SSUPConfig .SSUPConfig.; fields are: "
                                                "deliberation, mental, policy, sampling"):
        SSUPConfig.of(bogus=1)
    with pytest.raises(UnknownFieldError, match="SSUPConfig.deliberation"):
        SSUPConfig.of(deliberation={"n_sims": 2})  # SSUP's rollouts are mental_samples


def test_both_agents_name_the_same_knob_alike():
    bo, ssup = CausalPIKConfig(), SSUPConfig()
    for name in ("mental_samples", "act_threshold"):
        assert hasattr(bo.deliberation, name) and hasattr(ssup.deliberation, name)
    assert bo.mental.__class__ is ssup.mental.__class__  # one mental-simulation section


def test_ssup_first_budget_is_causal_piks_less_its_initialisation():
    bo, ssup = CausalPIKConfig(), SSUPConfig()
    assert causal_pik_first_rollouts(bo) == 9 * 1 + 20 * 5 * 3
    initial = ssup.sampling.num_prior_per_category * 3 * ssup.deliberation.mental_samples
    assert ssup.deliberation.first_max_sims == causal_pik_first_rollouts(bo) - initial
    cheaper = CausalPIKConfig.of(deliberation={"first_mental_rounds": 10})
    assert matched_first_budget(cheaper) == 9 + 10 * 5 * 3 - initial
    with pytest.raises(ValueError, match="no first-attempt budget"):
        matched_first_budget(CausalPIKConfig.of(deliberation={"first_mental_rounds": 1}),
                             SamplingConfig(num_prior_per_category=10))


@pytest.mark.parametrize("config", [CausalPIKConfig(), SSUPConfig(), CausalPIKConfig.paper()],
                         ids=["causal-pik", "ssup", "paper"])
def test_configs_are_frozen(config):
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.mental = MentalConfig()
    for section in dataclasses.fields(config):
        sub = getattr(config, section.name)
        first = dataclasses.fields(sub)[0].name
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(sub, first, getattr(sub, first))
    hash(config.deliberation)  # frozen dataclasses are hashable


def test_paper_config_and_its_overrides():
    paper = CausalPIKConfig.paper()
    assert paper.candidates.num_candidates == 500 and paper.candidates.prior_candidates == 0
    assert paper.candidates.snap == 0.0 and paper.mental.noise == NoiseParams()
    assert not paper.deliberation.learn_from_mental
    assert paper.deliberation.first_mental_rounds is None
    assert math.isinf(paper.deliberation.act_threshold) and paper.mental.settle is None
    mine = CausalPIKConfig.paper(candidates={"num_candidates": 10},
                                 mental={"settle": {"speed": 2.0}})
    assert mine.candidates.num_candidates == 10 and mine.mental.settle.speed == 2.0
    assert mine.candidates.prior_candidates == 0  # the rest stays the paper's


def test_paper_reading_is_the_paper_with_the_defaults_deliberation():
    reading, paper, defaults = (CausalPIKConfig.paper_reading(), CausalPIKConfig.paper(),
                                CausalPIKConfig())
    assert reading.candidates == paper.candidates and reading.mental.noise == paper.mental.noise
    assert reading.deliberation == dataclasses.replace(
        paper.deliberation, learn_from_mental=True, act_threshold=0.99,
        first_mental_rounds=defaults.deliberation.first_mental_rounds)
    assert reading.mental.settle == defaults.mental.settle
    assert CausalPIKConfig.paper_reading(
        deliberation={"first_mental_rounds": 10}).deliberation.rounds(1) == 10
    from pik_kernel.bench.registry import agent_factory
    assert agent_factory("causal-pik-paper-reading")().config == reading


def test_fast_preset_is_the_defaults_with_two_cheaper_options():
    fast, defaults = CausalPIKConfig.fast(), CausalPIKConfig()
    assert fast.mental == dataclasses.replace(defaults.mental, substep_factor=2)
    assert fast.gp == dataclasses.replace(defaults.gp, gradients="closed-form")
    assert dataclasses.replace(fast, mental=defaults.mental, gp=defaults.gp) == defaults
    assert CausalPIKConfig.fast(
        candidates={"num_candidates": 64}).candidates.num_candidates == 64
    from pik_kernel.bench.registry import agent_factory
    assert agent_factory("causal-pik-fast")().config == fast


def test_cross_section_checks_name_the_field():
    with pytest.raises(ValueError, match="MentalConfig.scene_pool"):
        CausalPIKConfig.of(mental={"scene_pool": 2}, deliberation={"mental_samples": 3})
    with pytest.raises(ValueError, match="SSUPConfig.scene_pool"):
        SSUPConfig.of(mental={"scene_pool": None})
    with pytest.raises(ValueError, match="config must be a CausalPIKConfig"):
        CausalPIKAgent({"num_top": 3})
    for bad in (0, 2.0, None):
        with pytest.raises(ValueError, match="MentalConfig.substep_factor"):
            MentalConfig(substep_factor=bad)
    assert make_agent("causal-pik", {"mental": {"substep_factor": 2}}).config.mental == \
        MentalConfig(substep_factor=2)


# ---- the bench's JSON configs -----------------------------------------------------------------
@pytest.mark.parametrize("agent, flat", [
    ("causal-pik", {"settle": None}), ("causal-pik", {"candidate_snap": 0.0}),
    ("rbf", {"first_mental_rounds": [3, 2]}), ("ssup", {"n_sims": 2}),
    ("ssup", {"deliberation": {"action_threshold": 0.5}})])
def test_bench_refuses_flat_and_old_names(agent, flat):
    with pytest.raises(BenchmarkError, match="unknown config field"):
        make_agent(agent, flat)


def test_bench_sets_sections_and_nested_fields():
    agent = make_agent("causal-pik", {"mental": {"settle": None, "noise": {"gravity": 0.0}}})
    assert agent.config.mental == MentalConfig(
        settle=None, noise=replace(MentalConfig().noise, gravity=0.0))
    ssup = make_agent("ssup", {"deliberation": {"mental_samples": 2, "act_threshold": 0.5}})
    assert ssup.config.deliberation == SSUPDeliberation(mental_samples=2, act_threshold=0.5)


def test_bench_config_errors():
    with pytest.raises(BenchmarkError, match="unknown config field"):
        make_agent("causal-pik", {"refresh_candidates": True})
    with pytest.raises(BenchmarkError, match="unknown config field"):
        make_agent("causal-pik", {"mental": {"bogus": 1}})
    with pytest.raises(BenchmarkError, match="SSUPConfig.mental_samples"):
        make_agent("ssup", {"deliberation": {"mental_samples": 0}})
