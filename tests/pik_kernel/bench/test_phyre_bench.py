"""PHYRE's protocol and agents: the fold tasks, AUCCESS per fold, the PHYRE presets, plain BO
without imagination, and the engine pieces PHYRE's rules need (discs, touching, the solver)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from pik_kernel.agents.bo_config import DeliberationConfig
from pik_kernel.auccess import auccess
from pik_kernel.bench.cli import app
from pik_kernel.bench.phyre import PhyreProtocol, fold_auccess, mean_std, phyre_agent_config
from pik_kernel.bench.registry import make_agent
from pik_kernel.episode import run_episode
from puzzles import load_puzzle
from puzzles.families.phyre import FAMILY, BallAction, tasks
from puzzles.goals import PolledTouching
from puzzles.physics import Physics, PlacementRule, Solver

TASK = "00000:000"
SOLVED_IN_PHYRE = BallAction(0.884048, 0.466360, 0.733915)  # dev.csv: solved by real PHYRE


def test_protocol_takes_the_first_tasks_of_each_test_template():
    protocol = PhyreProtocol("cross", (0, 1), 2)
    fold0 = protocol.fold_tasks(0)
    test = tasks.fold("cross", 0)["test"]
    templates = sorted({t[:5] for t in test})
    assert fold0 == [t for tpl in templates for t in [x for x in test if x[:5] == tpl][:2]]
    assert len(fold0) == 2 * len(templates)
    every = protocol.all_tasks()
    assert len(every) == len(set(every)) and set(fold0) <= set(every)
    assert not set(fold0) & set(tasks.fold("cross", 0)["train"])  # test templates are unseen
    assert len(PhyreProtocol("cross", (0,), None).fold_tasks(0)) == len(test)


@pytest.mark.parametrize("kwargs, match", [
    ({"setup": "across"}, "unknown PHYRE setup"),
    ({"folds": (10,)}, "fold seeds must be 0-9"),
    ({"folds": ()}, "fold seeds must be 0-9"),
    ({"tasks_per_template": 0}, "tasks_per_template"),
])
def test_protocol_errors_name_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        PhyreProtocol(**kwargs)


def _record(agent: str, task: str, seed: int, solved_at: int | None) -> dict:
    return {"agent": agent, "puzzle": task, "seed": seed, "attempts_to_solve": solved_at}


def test_fold_auccess_is_the_mean_over_the_folds_tasks_and_reads_k():
    protocol = PhyreProtocol("cross", (0,), 1)
    a, b = protocol.fold_tasks(0)[:2]
    records = [_record("x", a, 0, 1), _record("x", a, 1, None), _record("x", b, 0, 20)]
    per = fold_auccess(records, protocol)["x"]
    want = np.mean([auccess([1, None], 100), auccess([20], 100)])
    assert per[0] == pytest.approx(want)
    at10 = fold_auccess(records, protocol, max_attempts=10)["x"][0]
    assert at10 == pytest.approx(np.mean([auccess([1, None], 10), 0.0]))
    assert mean_std([1.0, 3.0]) == (2.0, 1.0)


def test_presets_imagine_by_default_and_keep_user_overrides():
    imagine = phyre_agent_config("rbf", None)
    assert imagine["deliberation"] == {"act_on_imagined": True}
    assert imagine["mental"]["noise"]["position_moving"] == 1.25
    assert phyre_agent_config("rbf", None, "real-only") == {"deliberation": {"simulate": False}}
    cfg = phyre_agent_config("causal-pik", {"deliberation": {"beta": 4.0}, "gp": {"jitter": 0.1}},
                             "real-only")
    assert cfg == {"deliberation": {"simulate": False, "beta": 4.0}, "gp": {"jitter": 0.1}}
    assert phyre_agent_config("random", None) is None
    assert "first_max_sims" in phyre_agent_config("ssup", None)["deliberation"]
    with pytest.raises(ValueError, match="unknown PHYRE preset 'dream'"):
        phyre_agent_config("rbf", None, "dream")
    with pytest.raises(ValueError, match="simulate must be True or False"):
        DeliberationConfig(simulate="no")
    with pytest.raises(ValueError, match="act_on_imagined must be True or False"):
        DeliberationConfig(act_on_imagined=1)


def test_plain_bo_on_phyre_never_imagines_and_counts_only_valid_attempts():
    puzzle = FAMILY.load_puzzle(TASK)
    config = {"deliberation": {"simulate": False},
              "candidates": {"num_candidates": 64, "prior_candidates": 0}}
    agent = make_agent("rbf", config)
    episode = run_episode(agent, puzzle, seed=0, max_attempts=4)
    assert 1 <= len(episode.attempts) <= 4
    assert all(puzzle.is_legal(a.action) for a in episode.attempts)  # invalid ones never count
    assert len({a.action for a in episode.attempts}) == len(episode.attempts)
    assert any("mental rollouts: 0" in n for n in episode.notes)


def test_pik_bench_phyre_runs_resumes_and_reports_per_fold(tmp_path):
    out = tmp_path / "r.jsonl"
    args = ["phyre", "--agent", "random", "--folds", "3", "--tasks-per-template", "1",
            "--max-attempts", "3", "--jobs", "1", "--no-progress", "--out", str(out)]
    first = CliRunner().invoke(app, args)
    assert first.exit_code == 0, first.output
    assert "cross-template AUCCESS" in first.output and "K=10" in first.output
    lines = out.read_text().splitlines()
    assert len(lines) == len(PhyreProtocol("cross", (3,), 1).fold_tasks(3))
    assert {json.loads(x)["puzzle"] for x in lines} == set(
        PhyreProtocol("cross", (3,), 1).fold_tasks(3))
    again = CliRunner().invoke(app, args)
    assert again.exit_code == 0 and len(out.read_text().splitlines()) == len(lines)
    bad = CliRunner().invoke(app, [*args[:3], "--folds", "x-y"])
    assert bad.exit_code == 1 and "--folds must be" in bad.output


def test_phyre_touching_is_polled_with_the_ball_tolerance():
    puzzle = FAMILY.load_puzzle(TASK)
    assert puzzle.spec.goal.tolerance == pytest.approx(0.1)
    sim = puzzle.new_simulation()
    assert isinstance(sim.tracker, PolledTouching) and sim.tracker.steps == 180
    assert sim.tracker.gap() > 0  # two goal balls apart at the start
    assert load_puzzle(f"phyre:{TASK}").run(SOLVED_IN_PHYRE).status == "solved"


def test_a_disc_may_touch_but_not_overlap_and_must_stay_inside_the_scene():
    puzzle = FAMILY.load_puzzle(TASK)
    space = puzzle.action_space
    # radius 2 + 30 * 0.5 = 17 px; centre at x = int(255 * x)
    touching_wall = BallAction(17 / 255 + 1e-9, 0.5, 0.5)   # x = 17 px: touches the left wall
    assert space.admits(touching_wall) and puzzle.is_legal(touching_wall)
    assert not space.admits(BallAction(16.5 / 255, 0.5, 0.5))  # leaves the scene
    assert not puzzle.is_legal(BallAction(0.5, 0.5, 1.1))       # outside the unit cube
    p = space.placement(BallAction(0.5, 0.5, 0.5))
    assert p.radius == 17 and (p.x, p.y) == (127.0, 127.0)


@settings(max_examples=25, deadline=None)
@given(st.tuples(st.floats(0, 1), st.floats(0, 1), st.floats(0, 1)))
def test_legal_mask_agrees_with_the_exact_check(values):
    puzzle = FAMILY.load_puzzle("00007:008")
    action = BallAction(*values)
    assert bool(puzzle.legal_mask([action])[0]) == puzzle.is_legal(action)


def test_solver_defaults_leave_chipmunk_alone():
    physics = Physics(clock_step=0.1, max_time=1, substep_rule="exact", sleep_threshold=1,
                      placement=PlacementRule(check_step=1e-6, name="x"))
    assert physics.solver == Solver() and Solver().iterations is None
    assert Solver().angular_damping == 0 and Solver().restitution_threshold == 0
    with pytest.raises(ValueError):
        Solver(iterations=0)


def test_fold_bootstrap_brackets_the_mean_over_folds():
    from pik_kernel.bench.phyre import fold_bootstrap

    protocol = PhyreProtocol("cross", (0, 1), 2)
    tasks_ = protocol.all_tasks()
    records = [_record("x", t, 0, (i % 3) + 1 if i % 2 else None) for i, t in enumerate(tasks_)]
    lo, hi = fold_bootstrap(records, protocol, draws=500)["x"]
    mean = np.mean(list(fold_auccess(records, protocol)["x"].values()))
    assert lo <= mean <= hi and lo < hi
    same = [_record("y", t, 0, 1) for t in tasks_]
    assert fold_bootstrap(same, protocol, draws=50)["y"] == (100.0, 100.0)


def test_the_phyre_manifest_matches_its_archives():
    from pathlib import Path

    from pik_kernel.bench import read_results
    from pik_kernel.bench.manifest import describe_records, load_manifest
    from pik_kernel.bench.registry import AGENTS

    folder = Path(__file__).resolve().parents[3] / "docs" / "results" / "phyre"
    manifest = load_manifest(folder / "MANIFEST.json")
    assert sorted(e.file for e in manifest.values()) == sorted(
        p.name for p in folder.glob("*.jsonl.gz"))
    for entry in manifest.values():
        records = read_results(folder / entry.file)
        labels = {r.get("label") or r["agent"] for r in records}
        want = ({entry.label.format(fold=k) for k in range(10)} if "{fold}" in entry.label
                else {entry.label})
        assert labels == want, entry.file
        facts = describe_records(records)
        assert (entry.agent, entry.config, entry.seeds) == (
            facts["agent"], facts["config"], facts["seeds"]), entry.file
        assert entry.agent in AGENTS and entry.note.endswith(".")
        assert "pik-bench phyre --agent " + entry.agent in entry.command
        assert f"--out results/{entry.file.removesuffix('.gz')}" in entry.command


def test_fold_paired_difference_is_paired_and_names_missing_labels():
    from pik_kernel.bench.phyre import fold_paired_difference

    protocol = PhyreProtocol("cross", (0, 1), 2)
    tasks_ = protocol.all_tasks()
    better = [_record("a", t, 0, 1) for t in tasks_]
    worse = [_record("b", t, 0, 2 if i % 2 else None) for i, t in enumerate(tasks_)]
    d, lo, hi = fold_paired_difference(better + worse, protocol, "a", "b", draws=300)
    gap = np.mean([v - fold_auccess(worse, protocol)["b"][k]
                   for k, v in fold_auccess(better, protocol)["a"].items()])
    assert d == pytest.approx(gap) and 0 < lo <= d <= hi
    same = fold_paired_difference(better + [dict(r, agent="c") for r in better], protocol,
                                  "a", "c", draws=50)
    assert same == (0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match=r"no runs labelled 'z'"):
        fold_paired_difference(better, protocol, "a", "z")
    per_fold = [dict(r, label=f"m-fold{k}") for k in (0, 1) for r in better
                if r["puzzle"] in protocol.fold_tasks(k)]
    assert fold_paired_difference(per_fold + worse, protocol, "m-fold{fold}", "b",
                                  draws=300) == (d, lo, hi)
