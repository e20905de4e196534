"""Level files of either format (puzzles.levels): detection, errors naming the format, folders."""

from __future__ import annotations

import json

import pytest

import puzzles
from puzzles import PuzzleFormatError, load_level, load_spec, load_vt_level, save_spec
from puzzles.families.vt.format import is_vt_level, write_vt_level
from puzzles.families.vt.library import LIBRARY, load_puzzle_spec
from puzzles.families.vt.physics import VT_PHYSICS
from puzzles.levels import PROJECT_FORMAT, VT_FORMAT, level_files, level_format


@pytest.fixture(scope="module")
def basic():
    return load_puzzle_spec("Basic")


@pytest.fixture
def files(basic, tmp_path):
    own, vt = tmp_path / "own.json", tmp_path / "VTBasic.json"
    save_spec(basic.model_copy(update={"name": "MyBasic"}), own)
    write_vt_level(basic, vt)
    return own, vt


def test_exported():
    assert puzzles.load_level is load_level and "load_level" in puzzles.__all__
    assert "level_files" in puzzles.__all__


def test_either_format(basic, files):
    own, vt = files
    mine, theirs = load_level(own), load_level(vt)
    assert mine.name == "MyBasic" and theirs.name == "VTBasic"  # a VT level: its file's name
    assert mine.objects == theirs.objects == basic.objects
    assert theirs.physics == VT_PHYSICS
    assert load_level(vt, name="Other").name == load_level(own, name="Other").name == "Other"
    assert level_format(json.loads(vt.read_text())) == VT_FORMAT
    assert level_format(json.loads(own.read_text())) == PROJECT_FORMAT


def test_the_library_is_in_the_project_format():
    # the "vt" of families/vt/levels names the family: its files are in the project's format
    path = LIBRARY / "original" / "Basic.json"
    assert level_format(json.loads(path.read_text())) == PROJECT_FORMAT
    assert load_level(path) == load_spec(path)
    assert "project's format" in (LIBRARY / "README.md").read_text()


@pytest.mark.parametrize("data", [
    {"world": {"objects": {}}}, {"world": {"gcond": {}}}, {"toolNames": []}, {"sucText": ""},
])
def test_detected_by_a_key_only_vt_has(data):
    assert is_vt_level(data)


@pytest.mark.parametrize("data", [{}, [], {"name": "x", "world": {"width": 1}, "objects": []}])
def test_otherwise_the_project_format(data):
    assert not is_vt_level(data)


def test_errors_say_which_format_was_assumed(tmp_path):
    vt = tmp_path / "vt.json"
    vt.write_text('{"world": {"objects": {}}, "tools": {}}')
    with pytest.raises(PuzzleFormatError) as err:
        load_level(vt)
    assert str(err.value) == f"{vt} (read as the Virtual Tools format): missing field " \
                             "'world.gcond'"
    own = tmp_path / "own.json"
    own.write_text('{"name": "x", "objects": []}')
    with pytest.raises(PuzzleFormatError) as err:
        load_level(own)
    message = str(err.value)
    assert message.startswith(f"{own} (read as the project's format): invalid puzzle: ")
    assert "\n" not in message and "world: Field required" in message


@pytest.mark.parametrize("text, says", [(None, "no such file"), ("{", "not valid JSON")])
def test_unreadable_files(tmp_path, text, says):
    path = tmp_path / "x.json"
    if text is not None:
        path.write_text(text)
    with pytest.raises(PuzzleFormatError, match=says):
        load_level(path)


def test_load_spec_refuses_a_vt_level_by_name(files):
    _, vt = files
    with pytest.raises(PuzzleFormatError) as err:
        load_spec(vt)
    assert str(err.value) == f"{vt}: this is a Virtual Tools level; use load_vt_level/load_level"


def test_load_vt_level_refuses_a_project_file(files):
    own, _ = files
    with pytest.raises(PuzzleFormatError, match="project's format.*use load_spec/load_level"):
        load_vt_level(own)


def test_level_files(files, tmp_path):
    own, vt = files
    (tmp_path / "notes.txt").write_text("not a level")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "deeper.json").write_text("{}")  # subfolders are not read
    assert level_files(tmp_path) == sorted([own, vt])
    assert level_files(own) == [own]
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(PuzzleFormatError, match="without level files"):
        level_files(empty)
    with pytest.raises(PuzzleFormatError, match="no such file or folder"):
        level_files(tmp_path / "missing")
