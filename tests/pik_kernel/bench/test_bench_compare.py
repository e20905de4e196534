r"""Paired comparisons, the ablation ladder and per-label statistics (pik_kernel.bench.compare,
.ladder, .stats) and their ``pik-bench`` commands, on synthetic records."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from pik_kernel.auccess import run_scores
from pik_kernel.bench.cli import app
from pik_kernel.bench.compare import (
    auccess_estimate,
    complete_runs,
    file_comparison_markdown,
    paired_difference,
    run_scores_by_level,
)
from pik_kernel.bench.ladder import LadderRow, describe, find, flatten, ladder_markdown
from pik_kernel.bench.stats import decision_markdown, decision_times, mental_rollouts
from puzzles.families import get_family

LEVELS = ["Basic", "Gap"]
runner = CliRunner()
solves = st.one_of(st.none(), st.integers(1, 10))


def records(label: str, per_level: dict[str, list[int | None]], first_seed: int = 0,
            dt: float = 0.5) -> list[dict]:
    return [{"label": label, "agent": label, "puzzle": level, "seed": first_seed + s,
             "attempts_to_solve": a, "settings": {"deliberation": {"num_top": 3}},
             "attempts": [{"decision_time": dt * (i + 1), "solved": i + 1 == a}
                          for i in range(a or 10)]}
            for level, ats in per_level.items() for s, a in enumerate(ats)]


def test_run_scores_by_level_shifts_and_bounds_seeds():
    recs = records("A", {"Basic": [1, 2, 3, None], "Unbox": [1]}, first_seed=5)
    scores = run_scores_by_level(recs, LEVELS, first_seed=6, runs=2)
    assert scores == {("Basic", 0): pytest.approx(float(run_scores([2])[0])),
                      ("Basic", 1): pytest.approx(float(run_scores([3])[0]))}
    assert complete_runs(scores, ["Basic"], 10) == 2
    assert complete_runs(scores, LEVELS, 10) == 0  # Gap has none


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(solves, solves, solves, solves), min_size=1, max_size=6))
def test_paired_difference_is_the_difference_of_the_means(runs):
    a = run_scores_by_level(records("A", {"Basic": [r[0] for r in runs],
                                          "Gap": [r[1] for r in runs]}), LEVELS)
    b = run_scores_by_level(records("B", {"Basic": [r[2] for r in runs],
                                          "Gap": [r[3] for r in runs]}), LEVELS)
    k = len(runs)
    rng = np.random.default_rng(0)
    ea, eb = (auccess_estimate(x, LEVELS, k, 200, rng) for x in (a, b))
    d = paired_difference(a, b, LEVELS, 100, 200, rng)
    assert d.runs == k
    assert d.mean == pytest.approx(ea.mean - eb.mean, abs=1e-9)
    assert d.low <= d.mean + 1e-9 and d.mean <= d.high + 1e-9
    same = paired_difference(a, a, LEVELS, 100, 200, rng)
    assert (same.mean, same.low, same.high) == (0.0, 0.0, 0.0)


@settings(max_examples=30, deadline=None)
@given(st.lists(solves, min_size=2, max_size=2), st.integers(0, 2**32 - 1))
def test_one_run_per_level_has_an_interval_only_over_levels(per_level, seed):
    scores = run_scores_by_level(records("A", {"Basic": [per_level[0]], "Gap": [per_level[1]]}),
                                 LEVELS)
    rng = np.random.default_rng(seed)
    fixed = auccess_estimate(scores, LEVELS, 1, 200, rng)  # one run: nothing to resample
    over = auccess_estimate(scores, LEVELS, 1, 200, rng, resample="levels")
    assert fixed.mean == over.mean and fixed.low == fixed.high == fixed.mean
    level_means = sorted(scores[(level, 0)] for level in LEVELS)
    assert level_means[0] - 1e-9 <= over.low <= over.mean <= over.high <= level_means[1] + 1e-9
    with pytest.raises(ValueError, match="resample must be one of"):
        auccess_estimate(scores, LEVELS, 1, 10, rng, resample="tasks")


def test_paired_difference_needs_shared_runs():
    a = run_scores_by_level(records("A", {"Basic": [1], "Gap": [1]}), LEVELS)
    with pytest.raises(ValueError, match="share no seed run"):
        paired_difference(a, {}, LEVELS, 10, 100, np.random.default_rng(0))


def test_file_comparison_markdown():
    a = run_scores_by_level(records("A", {"Basic": [1, 1], "Gap": [2, 1]}), LEVELS)
    b = run_scores_by_level(records("B", {"Basic": [2, None], "Gap": [2, 1]}), LEVELS)
    text = file_comparison_markdown({"a.jsonl": a, "b.jsonl": b}, LEVELS, 100, 200, True)
    expected = np.mean([np.mean([100.0, 100.0]) - np.mean([run_scores([2])[0], 0.0]), 0.0])
    assert f"a.jsonl - b.jsonl, paired on 2 runs per level: {expected:+.1f}" in text
    assert "| Gap | " in text and "| `b.jsonl` | 2 |" in text
    with pytest.raises(ValueError, match="exactly two"):
        file_comparison_markdown({"a": a}, LEVELS, 10)


def write(path: Path, recs: list[dict]) -> Path:
    with gzip.open(path, "wt") as f:
        f.writelines(json.dumps(r) + "\n" for r in recs)
    return path


def test_compare_command_files_and_labels(tmp_path):
    a = write(tmp_path / "a.jsonl.gz", records("A", {"Basic": [1, 2], "Gap": [1, 1]}))
    b = write(tmp_path / "b.jsonl.gz", records("B", {"Basic": [1, 1], "Gap": [1, None]}))
    levels = ["--family", "vt"]
    by_file = runner.invoke(app, ["compare", str(a), str(b), *levels])
    assert by_file.exit_code == 1 and "no seed run on every level" in by_file.output
    one = runner.invoke(app, ["compare", str(a)])
    assert one.exit_code == 1 and "needs two results files" in one.output
    phyre = runner.invoke(app, ["compare", str(a), str(b), "--family", "phyre"])
    assert phyre.exit_code == 1 and "--labels" in phyre.output
    every = get_family("vt").puzzle_names()
    both = write(tmp_path / "both.jsonl.gz", records("A", dict.fromkeys(every, [1, 2]))
                 + records("B", dict.fromkeys(every, [1, 1])))
    out = runner.invoke(app, ["compare", str(both), "--labels", "A", "B"])
    diff = (run_scores([2])[0] - 100.0) / 2
    assert out.exit_code == 0, out.output
    assert f"A - B, paired on 2 runs per level: {diff:+.1f} [" in out.output


def test_ladder_rows_settings_and_missing_files(tmp_path):
    write(tmp_path / "vt-x.jsonl.gz", records("x", {"Basic": [1, 2], "Gap": [1, 1]}))
    assert find("vt-x", [tmp_path / "none", tmp_path]) == tmp_path / "vt-x.jsonl.gz"
    assert find("vt-y", [tmp_path]) is None
    rows = (LadderRow("x", "vt-x", None), LadderRow("y", "vt-y", "x"))
    text = ladder_markdown([tmp_path], LEVELS, runs=2, boot=100, rows=rows)
    assert "| x | `vt-x` | 2 |" in text and "| y | `vt-y` | not run (0 runs in all) |" in text
    assert flatten({"candidates": {"snap": 60.0, "prior": {"sigma": 5.0}},
                    "mental": {"settle": None}}) == {
        "candidates.snap": 60.0, "candidates.prior.sigma": 5.0, "mental.settle": None}
    assert describe({"a.b": 1}, {"a.b": 2, "mental.settle.speed": 2.0}) == (
        "a.b: 1 -> 2; mental.settle.speed (a field the earlier row lacks): 2.0")
    assert describe({"a": 1}, {"a": 1}) == "(no setting differs)"


def test_decision_stats():
    recs = records("A", {"Basic": [2, 1]}) + records("B", {"Basic": [3]}, dt=1.0)
    episodes = decision_times(recs)
    assert episodes == {"A": [[0.5, 1.0], [0.5]], "B": [[1.0, 2.0, 3.0]]}
    text = decision_markdown(episodes)
    assert "| A | 3 | 0.500 | 0.500 | 1.000 | 1.00 |" in text
    assert "| B | 3 | 2.000 | 1.000 | 2.500 | 6.00 |" in text


def test_mental_rollouts_from_notes():
    assert mental_rollouts({"notes": ["x", "mental rollouts: 12 (first 8)"]}) == 12
    assert mental_rollouts({"notes": ["attempt 1: 4 noisy rollouts", "attempt 2: 5 noisy "
                                      "rollouts, best 0.3"]}) == 9
    assert mental_rollouts({}) == 0


def test_stats_command(tmp_path):
    a = write(tmp_path / "a.jsonl.gz", records("A", {"Basic": [2, 1]}))
    out = runner.invoke(app, ["stats", str(a)])
    assert out.exit_code == 0 and "| A | 3 | 0.500 |" in out.output


def test_per_fold_rows_pool_each_fold_s_own_runs():
    from pik_kernel.auccess import auccess
    from pik_kernel.bench.phyre import PhyreProtocol, fold_auccess
    from pik_kernel.bench.stats import merge_folds, phyre_auccess_markdown

    protocol = PhyreProtocol("cross", [0, 1], 1)
    t0, t1 = protocol.fold_tasks(0)[0], protocol.fold_tasks(1)[0]
    runs = [{"label": f"net{k}", "agent": "causal-pik", "puzzle": t, "seed": 0,
             "attempts_to_solve": n, "attempts": []}
            for k, t, n in ((0, t0, 1), (1, t1, None), (1, t0, 3))]
    rows = {"net": "net{fold}"}
    merged = merge_folds(runs, rows, protocol.folds)
    assert [r["label"] for r in merged] == ["net", "net", "net"]
    assert [r["label"] for r in runs] == ["net0", "net1", "net1"]  # the input is unchanged
    per = fold_auccess(runs, protocol, 100, rows)
    assert set(per) == {"net"}  # fold K reads only net{K}'s runs of fold K's tasks
    fold1 = [0.0] + ([auccess([3], 100)] if t0 in protocol.fold_tasks(1) else [])
    assert per["net"][0] == 100.0 and per["net"][1] == pytest.approx(np.mean(fold1))
    assert "| net | 2 |" in phyre_auccess_markdown(runs, protocol, rows)
