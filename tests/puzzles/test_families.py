"""Benchmark families: the registry, and a tiny family of the tests' own run end to end."""

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from ramp_family import FAMILY as RAMP
from ramp_family import Drop
from typer.testing import CliRunner

from pik_kernel.agents import (
    CausalPIKAgent,
    CausalPIKConfig,
    RandomAgent,
    RBFBOAgent,
    SSUPAgent,
    SSUPConfig,
)
from pik_kernel.bench import read_results, run_benchmark
from pik_kernel.bench.cli import app
from pik_kernel.bench.errors import BenchmarkError
from puzzles.families import FAMILIES, UnknownPuzzleError, get_family, register_family

SMALL_BO = {"candidates": {"num_candidates": 32, "prior_candidates": 8, "num_prior": 4},
            "deliberation": {"first_mental_rounds": 2, "mental_samples": 2, "num_top": 3}}


@pytest.fixture(scope="module")
def ramp():
    register_family(RAMP, replace=True)
    yield RAMP
    FAMILIES.pop("ramp", None)


def test_vt_family_from_the_registry():
    vt = get_family("vt")
    assert vt.max_attempts == 10 and vt.splits == ("test", "train")
    assert vt.puzzle_names()[:2] == ["Basic", "Bridge"] and len(vt.puzzle_names()) == 20
    assert len(vt.puzzle_names("train")) == 207
    assert not set(vt.puzzle_names()) & set(vt.puzzle_names("train"))  # never the originals
    assert vt.load_puzzle("Basic").name == "Basic"


def test_registry_errors_name_what_exists(ramp):
    with pytest.raises(ValueError, match="unknown family 'nope'.*vt, phyre"):
        get_family("nope")
    with pytest.raises(ValueError, match="already registered"):
        register_family(RAMP)
    with pytest.raises(UnknownPuzzleError, match="no Virtual Tools puzzle named 'Nope'"):
        get_family("vt").load_puzzle("Nope")
    with pytest.raises(ValueError, match="no split 'dev'.*test"):
        ramp.puzzle_names("dev")
    assert get_family("ramp") is ramp and ramp.describe()["splits"] == {"test": 1, "train": 2}


def test_the_tiny_family_is_solvable_but_not_trivially():
    puzzle = RAMP.load_puzzle("Ramp")
    solved = [x for x in range(10, 290, 2) if puzzle.run(Drop(float(x))).solved]
    assert not puzzle.baseline.solved and 3 <= len(solved) <= 20
    assert puzzle.run(Drop(float(solved[0]))).placed == "dropped"  # the family's own physics


@pytest.mark.parametrize("agent", [
    RandomAgent(),
    SSUPAgent(SSUPConfig.of(sampling={"num_prior_per_category": 2},
                            deliberation={"first_max_sims": 16, "max_sims_per_attempt": 8})),
    CausalPIKAgent(CausalPIKConfig.of(**SMALL_BO)),
    RBFBOAgent(CausalPIKConfig.of(**SMALL_BO)),
], ids=["random", "ssup", "causal-pik", "rbf"])
def test_every_agent_runs_the_tiny_family(agent, ramp):
    puzzle = ramp.load_puzzle("Ramp")
    episode = agent.solve(puzzle, max_attempts=ramp.max_attempts, seed=1)
    assert 1 <= len(episode.attempts) <= ramp.max_attempts
    for attempt in episode.attempts:
        assert isinstance(attempt.action, Drop) and puzzle.is_legal(attempt.action)
        assert attempt.solved == puzzle.run(attempt.action).solved
    assert episode.solved == any(a.solved for a in episode.attempts)
    record = json.loads(json.dumps(episode.to_dict()))
    assert set(record["attempts"][0]["action"]) == {"x"}


def test_pik_bench_runs_a_family_given_as_module_attribute(tmp_path):
    out = tmp_path / "ramp.jsonl"
    config = json.dumps({"candidates": {"num_candidates": 32, "prior_candidates": 8,
                                        "num_prior": 4},
                         "deliberation": {"first_mental_rounds": 2, "mental_samples": 2}})
    result = CliRunner().invoke(app, ["run", "--family", "ramp_family:FAMILY", "--agent",
                                      "causal-pik", "--runs", "2", "--jobs", "1", "--out",
                                      str(out), "--config", config, "--no-progress"])
    assert result.exit_code == 0, result.output
    records = read_results(out)
    assert [(r["puzzle"], r["seed"], r["family"]) for r in records] == \
        [("Ramp", 0, "ramp_family:FAMILY"), ("Ramp", 1, "ramp_family:FAMILY")]
    assert all(r["max_attempts"] == 5 for r in records)  # the family's attempt cap
    assert "AUCCESS" in result.output and "Ramp" in result.output


def test_pik_bench_family_errors_are_one_line(tmp_path, ramp):
    with pytest.raises(BenchmarkError, match="unknown level 'Basic' of family 'ramp'"):
        run_benchmark("random", "Basic", 1, tmp_path / "x.jsonl", family="ramp")
    with pytest.raises(BenchmarkError, match="cannot import family"):
        run_benchmark("random", None, 1, tmp_path / "x.jsonl", family="nowhere:FAMILY")
    records = run_benchmark("random", "train", 1, tmp_path / "t.jsonl", family="ramp",
                            n_jobs=1, progress=False)
    assert sorted(r["puzzle"] for r in records) == ["Ramp_high", "Ramp_low"]


# ---- what shared code asks a family: templates, sets, palette, training data ---------------
def test_templates_of_each_family(ramp):
    from puzzles.colors import VT_COLORS
    from puzzles.families.phyre import PHYRE_COLORS

    vt, phyre = get_family("vt"), get_family("phyre")
    assert vt.templates()[:2] == ["Basic", "Bridge"] and len(vt.templates()) == 20
    assert vt.template_of("Basic") == vt.template_of("Basic_Basic_20240419-224009") == "Basic"
    assert vt.template_of("Nothing") is None and not vt.template_column
    assert phyre.template_of("00007:008") == phyre.template_named("7") == "00007"
    assert phyre.templates_text() == "00000 to 00024" and phyre.template_column
    with pytest.raises(ValueError, match="no template '00099'; templates are 00000 to 00024"):
        phyre.template_named("99")
    with pytest.raises(ValueError, match="family 'ramp' has no templates"):
        ramp.template_named("x")
    assert dict(vt.sets) == {"original": "test", "variations": "train"} and not phyre.sets
    assert vt.palette is VT_COLORS and ramp.palette is VT_COLORS and phyre.palette is PHYRE_COLORS


def test_training_data_is_the_family_s_settings_over_the_defaults(ramp):
    from pik_kernel.dynamics.data import DataConfig
    from pik_kernel.dynamics.train import family_data

    assert family_data("phyre") == DataConfig(actions=200, stride=6, solve_share=0.3)
    assert family_data("vt") == family_data(ramp) == DataConfig()
    odd = type(ramp)()
    odd.training_data = {"actions": 10, "strides": 2}
    with pytest.raises(ValueError, match=r"family 'ramp': training_data has no DataConfig "
                                         r"field\(s\) \['strides'\]"):
        family_data(odd)


def test_action_spaces_describe_and_parse_their_actions(ramp):
    from puzzles import Action, ActionError, load_puzzle
    from puzzles.families.phyre import BallAction

    tools = load_puzzle("Basic").action_space
    ball = load_puzzle("phyre:00007:008").action_space
    drop = ramp.load_puzzle(ramp.puzzle_names()[0]).action_space
    assert tools.parse("obj1, 90 400") == Action("obj1", 90.0, 400.0)
    assert ball.parse("0.5,0.8,0.3") == BallAction(0.5, 0.8, 0.3)
    assert tools.describe()["form"].startswith("TOOL,X,Y: a tool of obj1, obj2, obj3")
    assert [c["name"] for c in ball.describe()["columns"]] == ["x", "y", "r"]
    assert tools.describe()["columns"][1] == {"name": "y", "lower": 0.0, "upper": 600.0}
    assert drop.describe()["form"] == f"{drop.dim} values separated by commas"
    for space, text, message in [(ball, "0.5,inf,0.5", "'inf' is not a finite number"),
                                 (ball, " , ", "no values"), (ball, "0.5,0.5", "not a ball"),
                                 (tools, "obj9,1,2", "no tool 'obj9'")]:
        with pytest.raises(ActionError, match=message):
            space.parse(text)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(allow_nan=False, allow_infinity=False), min_size=3, max_size=3),
       st.sampled_from([",", " ", ", "]))
def test_parse_reads_back_any_finite_ball_action(values, sep):
    from puzzles import load_puzzle
    from puzzles.families.phyre import BallAction

    space = load_puzzle("phyre:00007:008").action_space
    assert space.parse(sep.join(repr(v) for v in values)) == BallAction(*values)
