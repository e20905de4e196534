"""scripts/merge_results.py: a label's pieces joined, complete seeds only, repeats checked."""

from __future__ import annotations

import gzip
import importlib.util
import json
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[3] / "scripts" / "merge_results.py"
_spec = importlib.util.spec_from_file_location("merge_results", SCRIPT)
merge_results = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(merge_results)


def _record(level: str, seed: int, x: float = 1.0, **extra) -> dict:
    return {"agent": "a", "label": "a", "puzzle": level, "seed": seed,
            "attempts": [{"action": {"tool": "obj1", "x": x, "y": 2.0}, "solved": False,
                          "score": 0.5}], **extra}


def _write(path: Path, records: list[dict], gz: bool = False, tail: bytes = b"") -> Path:
    data = b"".join(json.dumps(r).encode() + b"\n" for r in records) + tail
    path.write_bytes(gzip.compress(data) if gz else data)
    return path


def test_keeps_complete_seeds_and_copies_lines_byte_for_byte(tmp_path):
    old = _write(tmp_path / "old.jsonl.gz", [_record(lv, s) for s in (0, 1) for lv in "AB"],
                 gz=True)
    new = _write(tmp_path / "new.jsonl",
                 [_record(lv, s, settings={"new": True}) for s in (1, 2) for lv in "AB"]
                 + [_record("A", 3)], tail=b'{"agent": "a", "puz')
    out = tmp_path / "merged.jsonl.gz"
    assert merge_results.main([str(old), str(new), "--out", str(out)]) == 0
    lines = gzip.decompress(out.read_bytes()).splitlines()
    kept = [json.loads(line) for line in lines]
    assert [(r["puzzle"], r["seed"]) for r in kept] == [
        ("A", 0), ("B", 0), ("A", 1), ("B", 1), ("A", 2), ("B", 2)]
    assert "settings" not in kept[2]  # the earlier copy of a repeated run is the one kept
    assert lines[0] == json.dumps(_record("A", 0)).encode()


def test_a_repeated_run_that_differs_stops_the_merge(tmp_path):
    one = _write(tmp_path / "one.jsonl", [_record("A", 0, x=1.0)])
    two = _write(tmp_path / "two.jsonl", [_record("A", 0, x=1.5)])
    with pytest.raises(SystemExit, match="two.jsonl: run .* differs"):
        merge_results.merge([one, two])


def test_keep_earlier_keeps_the_first_copy_of_a_run_that_differs_and_lists_it(tmp_path, capsys):
    one = _write(tmp_path / "one.jsonl", [_record("A", 0, x=1.0), _record("A", 1)])
    two = _write(tmp_path / "two.jsonl", [_record("A", 0, x=1.5), _record("A", 1),
                                           _record("A", 2)])
    out = tmp_path / "merged.jsonl.gz"
    assert merge_results.main([str(one), str(two), "--out", str(out), "--keep-earlier"]) == 0
    kept = [json.loads(line) for line in gzip.decompress(out.read_bytes()).splitlines()]
    assert [(r["seed"], r["attempts"][0]["action"]["x"]) for r in kept] == [
        (0, 1.0), (1, 1.0), (2, 1.0)]
    assert "1 repeated runs identical, 1 differ (earlier copy kept): A seed 0" in \
        capsys.readouterr().out


def test_files_of_several_labels_are_refused(tmp_path):
    one = _write(tmp_path / "one.jsonl", [_record("A", 0)])
    two = _write(tmp_path / "two.jsonl", [{**_record("A", 1), "label": "b"}])
    with pytest.raises(SystemExit, match="several labels"):
        merge_results.merge([one, two])


def test_an_unreadable_record_is_named(tmp_path):
    bad = tmp_path / "bad.jsonl"
    bad.write_bytes(json.dumps(_record("A", 0)).encode() + b"\n{not json\n")
    with pytest.raises(SystemExit, match="bad.jsonl: record 2 is unreadable"):
        merge_results.merge([bad])
