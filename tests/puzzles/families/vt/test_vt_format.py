import json

import pytest

from puzzles import Puzzle, PuzzleFormatError, from_vt_dict, load_vt_level, to_vt_dict
from puzzles.families.vt.format import write_vt_level
from puzzles.families.vt.library import ORIGINAL_LEVELS, load_puzzle_spec


@pytest.mark.parametrize("name", ORIGINAL_LEVELS)
def test_writer_round_trips(name):
    spec = load_puzzle_spec(name)
    again = from_vt_dict(json.loads(json.dumps(to_vt_dict(spec))), name)
    assert again == spec


def test_reference_levels_load_as_library(reference):
    levels = reference / "virtual-tools-backbone" / "virtualtools" / "trials" / "Original"
    for name in ORIGINAL_LEVELS:
        if name == "Launch_B":
            continue  # the library keeps the corrected tools
        assert load_vt_level(levels / f"{name}.json") == load_puzzle_spec(name)


def test_written_file_simulates_identically(tmp_path):
    spec = load_puzzle_spec("Catapult")
    write_vt_level(spec, tmp_path / "Catapult.json")
    reread = load_vt_level(tmp_path / "Catapult.json")
    a, b = Puzzle(spec).run(("obj2", 420, 300)), Puzzle(reread).run(("obj2", 420, 300))
    assert (a.status, a.time) == (b.status, b.time)
    assert (a.positions == b.positions).all()


def test_all_goal_kinds_round_trip():
    base = to_vt_dict(load_puzzle_spec("Basic"))
    for gcond in [
        {"type": "ManyInGoal", "goal": "Goal", "objlist": ["Ball"], "duration": "1"},
        {"type": "AnyInGoal", "goal": "Goal", "exclusions": ["Ball"], "duration": 1},
        {"type": "SpecificTouch", "goal": "Ball", "obj": "Table", "duration": 0.5},
        {"type": "AnyTouch", "goal": "Ball", "duration": 0},
    ]:
        base["world"]["gcond"] = gcond
        spec = from_vt_dict(base, "g")
        assert from_vt_dict(to_vt_dict(spec), "g") == spec


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda d: d.pop("world"), "missing field 'world'"),
        (lambda d: d["world"]["objects"]["Ball"].pop("radius"), "world.objects.Ball.radius"),
        (lambda d: d["world"]["objects"]["Ball"].update(type="Blob"), "unknown object type"),
        (lambda d: d["world"]["gcond"].update(type="Win"), "unknown goal type"),
        (lambda d: d["world"]["gcond"].update(duration="long"), "world.gcond.duration"),
        (lambda d: d["world"].update(objects=[]), "world.objects"),
    ],
)
def test_bad_level_files(tmp_path, mutate, message):
    d = to_vt_dict(load_puzzle_spec("Basic"))
    mutate(d)
    path = tmp_path / "level.json"
    path.write_text(json.dumps(d))
    with pytest.raises(PuzzleFormatError) as err:
        load_vt_level(path)
    assert "level.json" in str(err.value) and message in str(err.value)


def test_vt_levels_get_vt_physics_and_other_physics_is_not_written():
    from puzzles.families.vt.format import from_vt_dict, to_vt_dict
    from puzzles.families.vt.library import load_puzzle_spec
    from puzzles.families.vt.physics import VT_PHYSICS

    spec = load_puzzle_spec("Basic")
    assert from_vt_dict(to_vt_dict(spec), "Basic").physics == VT_PHYSICS
    other = spec.model_copy(update={"physics": VT_PHYSICS.model_copy(update={"max_time": 5.0})})
    with pytest.raises(ValueError, match="stores no physics"):
        to_vt_dict(other)
