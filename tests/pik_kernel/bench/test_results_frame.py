"""Results as a pandas DataFrame: one row per run, the summary's AUCCESS, the extra named."""

import builtins
import json
from pathlib import Path

import pytest

from pik_kernel.bench import read_results, summarise
from pik_kernel.bench.store import FRAME_COLUMNS, results_frame

pd = pytest.importorskip("pandas")

RESULTS = Path(__file__).resolve().parents[3] / "docs" / "results"
VT = RESULTS / "vt-random.jsonl.gz"
PHYRE = RESULTS / "phyre" / "phyre-cross-random.jsonl.gz"


def test_one_row_per_run_with_the_records_values():
    records = read_results(VT)
    frame = read_results(VT, as_frame=True)
    assert list(frame.columns) == list(FRAME_COLUMNS) and len(frame) == len(records)
    first, row = records[0], frame.iloc[0]
    assert (row.label, row.puzzle, row.seed, row.solved) == (
        first.get("label") or first["agent"], first["puzzle"], first["seed"], first["solved"])
    assert row.attempts == len(first["attempts"]) and row.family == "vt"
    assert frame.attempts_to_solve.dtype == "Int64"
    assert frame.attempts_to_solve.isna().sum() == sum(r["attempts_to_solve"] is None
                                                      for r in records)
    assert str(frame.finished_at.dtype).startswith("datetime64")


def test_mean_auccess_per_level_is_the_summarys():
    records = read_results(VT)
    frame = results_frame(records)
    per_level = frame.groupby("puzzle").auccess.mean()
    summary = summarise(records)
    label = summary.agents[0]
    for level, stats in summary.per_level[label].items():
        assert per_level[level] == pytest.approx(stats.auccess)


def test_families_and_files_together():
    frame = read_results([VT, PHYRE], as_frame=True)
    assert set(frame.family) == {"vt", "phyre"}
    assert set(frame[frame.family == "phyre"].max_attempts) == {100}


def test_no_records_give_the_columns(tmp_path):
    empty = tmp_path / "empty.jsonl"
    empty.write_text("")
    frame = read_results(empty, as_frame=True)
    assert frame.empty and list(frame.columns) == list(FRAME_COLUMNS)


def test_an_unsolved_run_has_no_attempt_to_solve(tmp_path):
    path = tmp_path / "r.jsonl"
    record = {"agent": "mine", "puzzle": "Basic", "seed": 3, "max_attempts": 10,
              "attempts": [{"action": {"tool": "obj1", "x": 1, "y": 2}, "solved": False,
                            "score": 0.1, "decision_time": 0.5}],
              "solved": False, "attempts_to_solve": None}
    path.write_text(json.dumps(record) + "\n")
    row = read_results(path, as_frame=True).iloc[0]
    assert row.label == "mine" and pd.isna(row.attempts_to_solve) and row.auccess == 0.0
    assert row.decision_time == 0.5 and pd.isna(row.wall_time)


def test_without_pandas_the_error_names_the_extra(monkeypatch):
    real_import = builtins.__import__

    def no_pandas(name, *args, **kwargs):
        if name == "pandas" or name.startswith("pandas."):
            raise ImportError("No module named 'pandas'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pandas)
    with pytest.raises(ImportError, match=r"pip install 'pik-kernel\[frame\]'"):
        read_results(VT, as_frame=True)
    assert read_results(VT)  # the records need no pandas
