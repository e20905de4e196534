"""The nested, frozen agent configs: sections, ``.of(...)`` by field name, renamed and removed
names, and the benchmark's translation of flat JSON configs."""

from __future__ import annotations

import dataclasses
import math
import warnings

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
from pik_kernel.bench import BenchmarkError, make_agent
from pik_kernel.configs import flat_fields
from pik_kernel.effects import EffectParams
from puzzles.noise import NoiseParams

REMOVED = ["refresh_candidates", "warm_start", "effect_jobs", "local_candidates",
           "local_centres", "local_sigma", "confirm_top", "confirm_samples", "choose_by"]


def test_of_sets_fields_by_their_own_names():
    cfg = CausalPIKConfig.of(num_candidates=64, settle=None, beta=1.0, jitter=1e-2)
    assert cfg == CausalPIKConfig(candidates=CandidateConfig(num_candidates=64),
                                  deliberation=DeliberationConfig(beta=1.0),
                                  gp=GPConfig(jitter=1e-2), mental=MentalConfig(settle=None))
    assert CausalPIKConfig.of() == CausalPIKConfig()
    ssup = SSUPConfig.of(n_sims=2, epsilon=0.5, init_std=40.0, counterfactual=True)
    assert ssup == SSUPConfig(sampling=SamplingConfig(epsilon=0.5),
                              deliberation=SSUPDeliberation(n_sims=2),
                              policy=PolicyConfig(init_std=40.0),
                              mental=MentalConfig(counterfactual=True, scene_pool=12))
    assert SSUPConfig.of() == SSUPConfig()


def test_of_takes_whole_sections_too():
    gp = GPConfig(kernel_variant="paper")
    assert CausalPIKConfig.of(gp=gp).gp is gp
    both = CausalPIKConfig.of(gp=gp, jitter=0.5)  # a field on top of the given section
    assert both.gp == GPConfig(kernel_variant="paper", jitter=0.5)


def test_renamed_fields_are_mapped():
    noise = NoiseParams(position_static=1.0)
    params = EffectParams(scale=10.0)
    cfg = CausalPIKConfig.of(candidate_snap=5.0, effect_noise=None, effect_params=params,
                             noise=noise)
    assert cfg.candidates.snap == 5.0
    assert cfg.effects == EffectsConfig(noise=None, params=params)
    assert cfg.mental.noise == noise
    assert SSUPConfig.of(n_init_per_tool=2).sampling.n_init_per_category == 2
    for config_type in (CausalPIKConfig, SSUPConfig):
        for old, new in config_type.RENAMED.items():
            section, name = new.split(".")
            assert name in {f.name for f in dataclasses.fields(
                getattr(config_type(), section))}, (old, new)


@pytest.mark.parametrize("name", REMOVED + ["bogus"])
def test_unknown_and_removed_names_raise(name):
    with pytest.raises(ValueError, match=f"CausalPIKConfig has no field {name!r}; sections are"):
        CausalPIKConfig.of(**{name: 1})
    with pytest.raises(TypeError):
        CausalPIKConfig(**{name: 1})  # the sections are the only top-level fields


def test_ssup_unknown_name_raises():
    with pytest.raises(ValueError, match="SSUPConfig has no field 'bogus'; sections are "
                                         r"\['deliberation', 'mental', 'policy', 'sampling'\]"):
        SSUPConfig.of(bogus=1)


def test_flat_names_are_unambiguous():
    # a name held by two sections (Causal-PIK's mental and effect ``noise``) is settled by
    # RENAMED, so that ``.of(name=...)`` always means one field
    for config_type in (CausalPIKConfig, SSUPConfig):
        where: dict[str, list[str]] = {}
        for section in dataclasses.fields(config_type):
            for f in dataclasses.fields(getattr(config_type(), section.name)):
                where.setdefault(f.name, []).append(section.name)
        for name, sections in where.items():
            if len(sections) > 1:
                assert config_type.RENAMED[name].split(".")[0] in sections, name
            else:
                assert flat_fields(config_type)[name] == sections[0]
    assert CausalPIKConfig.RENAMED["noise"] == "mental.noise"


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
    mine = CausalPIKConfig.paper(num_candidates=10, settle={"speed": 2.0})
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
    assert CausalPIKConfig.paper_reading(first_mental_rounds=10).deliberation.rounds(1) == 10
    from pik_kernel.bench.registry import agent_factory
    assert agent_factory("causal-pik-paper-reading")().config == reading


def test_fast_preset_is_the_defaults_with_two_cheaper_options():
    fast, defaults = CausalPIKConfig.fast(), CausalPIKConfig()
    assert fast.mental == dataclasses.replace(defaults.mental, substep_factor=2)
    assert fast.gp == dataclasses.replace(defaults.gp, gradients="closed-form")
    assert dataclasses.replace(fast, mental=defaults.mental, gp=defaults.gp) == defaults
    assert CausalPIKConfig.fast(num_candidates=64).candidates.num_candidates == 64
    from pik_kernel.bench.registry import agent_factory
    assert agent_factory("causal-pik-fast")().config == fast


def test_cross_section_checks_name_the_field():
    with pytest.raises(ValueError, match="MentalConfig.scene_pool"):
        CausalPIKConfig.of(scene_pool=2, mental_samples=3)
    with pytest.raises(ValueError, match="SSUPConfig.scene_pool"):
        SSUPConfig.of(scene_pool=None)
    with pytest.raises(ValueError, match="config must be a CausalPIKConfig"):
        CausalPIKAgent({"num_top": 3})
    for bad in (0, 2.0, None):
        with pytest.raises(ValueError, match="MentalConfig.substep_factor"):
            MentalConfig(substep_factor=bad)
    assert make_agent("causal-pik", {"mental": {"substep_factor": 2}}).config.mental == \
        MentalConfig(substep_factor=2)


# ---- the bench's JSON configs -----------------------------------------------------------------
@pytest.mark.parametrize("agent, flat, nested", [
    ("causal-pik", {"settle": None, "num_candidates": 64},
     {"mental": {"settle": None}, "candidates": {"num_candidates": 64}}),
    ("causal-pik", {"candidate_snap": 0.0, "beta": 1.0, "gp": {"jitter": 0.01}},
     {"candidates": {"snap": 0.0}, "deliberation": {"beta": 1.0}, "gp": {"jitter": 0.01}}),
    ("rbf", {"first_mental_rounds": [3, 2]}, {"deliberation": {"first_mental_rounds": [3, 2]}}),
    ("ssup", {"n_sims": 2, "n_init_per_tool": 1, "counterfactual": True},
     {"deliberation": {"n_sims": 2}, "sampling": {"n_init_per_category": 1},
      "mental": {"counterfactual": True}}),
])
def test_bench_moves_flat_fields_into_their_sections(agent, flat, nested):
    with pytest.warns(DeprecationWarning, match="flat config fields are deprecated; use sections"):
        old = make_agent(agent, flat)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the nested form is the current one: no warning
        new = make_agent(agent, nested)
    assert old.config == new.config
    assert old.config != type(old.config)()


def test_bench_flat_fields_merge_with_a_given_section():
    with pytest.warns(DeprecationWarning, match="settle -> mental.settle"):
        agent = make_agent("causal-pik", {"settle": None, "mental": {"counterfactual": True}})
    assert agent.config.mental == MentalConfig(settle=None, counterfactual=True)


def test_bench_config_errors():
    with pytest.raises(BenchmarkError, match="unknown config field"):
        make_agent("causal-pik", {"refresh_candidates": True})
    with pytest.raises(BenchmarkError, match="unknown config field"):
        make_agent("causal-pik", {"mental": {"bogus": 1}})
    with pytest.raises(BenchmarkError, match="SSUPConfig.n_sims"):
        make_agent("ssup", {"deliberation": {"n_sims": 0}})
