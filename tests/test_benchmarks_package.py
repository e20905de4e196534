r"""The benchmarks package (``python -m benchmarks.NAME``): its shared helpers, and every gate and
speed benchmark imports against today's tree."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the benchmarks package lives beside src/, run from the root

from benchmarks import common  # noqa: E402
from puzzles.families import get_family  # noqa: E402

VT = get_family("vt").puzzle_names()


def test_levels_come_from_the_family():
    assert common.levels() == common.levels("all") == common.levels(None) == VT
    assert common.levels("Gap, Basic") == ["Gap", "Basic"]
    with pytest.raises(SystemExit, match="--levels: no level 'Nope' in family 'vt'"):
        common.levels("Basic,Nope")


@given(st.lists(st.sampled_from(VT), min_size=1, max_size=5))
def test_levels_parse_any_comma_list_of_names(names):
    assert common.levels(",".join(names)) == names


def test_phyre_outcomes_file_missing_is_one_line(tmp_path):
    with pytest.raises(SystemExit, match="no such real-PHYRE outcome file"):
        common.read_phyre_outcomes(tmp_path / "dev.csv")


def test_phyre_outcomes_are_typed(tmp_path):
    csv = tmp_path / "dev.csv"
    csv.write_text('task,status,n_frames,end_objects\n00000:000,1,12,"[[1, 2]]"\n'
                   "00000:001,-1,,\n")
    rows = common.read_phyre_outcomes(csv)
    assert [(r["status"], r["n_frames"], r["end_objects"]) for r in rows] == [
        (1, 12, [[1, 2]]), (-1, 0, None)]


def test_every_benchmark_imports():
    names = sorted(p.stem for p in (ROOT / "benchmarks").glob("*.py") if p.stem != "__init__")
    code = "import importlib\n" + "".join(f"importlib.import_module('benchmarks.{n}')\n"
                                          for n in names)
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
