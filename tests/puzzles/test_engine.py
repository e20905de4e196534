"""The engine against the reference Virtual Tools engine, and its handling of bad actions."""

import csv
import math
from collections import defaultdict

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from puzzles import ActionError, Puzzle, load_vt_level
from puzzles.families.vt.library import load_puzzle
from puzzles.families.vt.physics import VT_PHYSICS
from puzzles.stepping import simulate

SUCCESS_TIME_TOLERANCE = 0.3 + 1e-9


def reference_rows(reference, table):
    groups = defaultdict(list)
    with open(reference / "vt-outcomes" / f"{table}.csv") as f:
        for row in csv.DictReader(f):
            groups[row["level"]].append(row)
    return groups


def agreement(puzzle, rows):
    legal = success = timed = n_success = n_timed = 0
    for row in rows:
        r = puzzle.run((row["tool"], float(row["x"]), float(row["y"])), record=False)
        legal += r.legal == (row["legal"] == "1")
        if row["legal"] == "1" and r.legal:
            n_success += 1
            success += r.solved == (row["success"] == "1")
            if r.solved and row["success"] == "1":
                n_timed += 1
                timed += (
                    abs(round(r.time, 1) - float(row["success_time"])) <= SUCCESS_TIME_TOLERANCE
                )
    return legal, len(rows), success, n_success, timed, n_timed


def assert_fidelity(totals):
    legal, n, success, n_success, timed, n_timed = (sum(t[i] for t in totals) for i in range(6))
    assert legal / n >= 0.99
    assert success / n_success >= 0.95
    assert timed / n_timed >= 0.99  # success times within 0.3 s where both succeed


def test_fidelity_original_levels(reference):
    """Library levels reproduce dev.csv: legality >= 99%, success >= 95%, times within 0.3 s."""
    totals = [
        agreement(load_puzzle(level), rows)
        for level, rows in reference_rows(reference, "dev").items()
    ]
    assert_fidelity(totals)


def test_fidelity_reference_built_variations(reference):
    totals = []
    for level, rows in reference_rows(reference, "variations").items():
        spec = load_vt_level(reference / "vt-outcomes" / "variations" / f"{level}.json")
        totals.append(agreement(Puzzle(spec), rows))
    assert_fidelity(totals)


def test_target_positions_match(reference):
    rows = reference_rows(reference, "dev")["Catapult"]
    puzzle = load_puzzle("Catapult")
    for row in rows:
        if row["legal"] != "1":
            continue
        r = puzzle.run((row["tool"], float(row["x"]), float(row["y"])))
        x, y = r.track(row["target_obj"])[-1]
        assert abs(x - float(row["target_x"])) <= 0.051 and abs(y - float(row["target_y"])) <= 0.051


def test_clock_quirks():
    """Basic, obj1 at (90, 400): the win is declared on the float-accumulated clock."""
    r = load_puzzle("Basic").run(("obj1", 90, 400))
    assert r.solved and r.time == pytest.approx(7.1)
    assert r.time != 7.1  # accumulated 0.1 steps, as the reference's clock
    assert r.times[1] == pytest.approx(0.1) and len(r.times) == round(r.time / 0.1) + 1


@pytest.mark.parametrize(
    "level, action",
    [
        ("Basic", ("obj3", 450, 500)),
        ("Towers_A", ("obj1", 300, 520)),
        ("Falling_A", None),
        ("Catapult", ("obj2", 420, 300)),
    ],
)
def test_early_stop_changes_nothing(level, action):
    """Stopping once every body sleeps gives the same outcome and trajectory."""
    puzzle = load_puzzle(level)
    early = puzzle.run(action)
    sim = puzzle.new_simulation()
    if action:
        assert sim.place_tool(puzzle.spec.tools[action[0]], *action[1:])
    full = simulate(sim, puzzle.max_time, stop_when_asleep=False)
    assert (early.status, early.time) == (full.status, full.time)
    np.testing.assert_array_equal(early.positions, full.positions)
    np.testing.assert_array_equal(early.angles, full.angles)


def test_rollout_arrays():
    puzzle = load_puzzle("Chaining")
    r = puzzle.run(("obj2", 50, 450))
    n = len(puzzle.dynamic_objects()) + 1
    assert r.names == [*puzzle.dynamic_objects(), "PLACED"]
    T = len(r.times)
    assert r.positions.shape == (T, n, 2) and r.velocities.shape == (T, n, 2)
    assert r.angles.shape == (T, n) and r.boxes.shape == (T, n, 4)
    assert (r.boxes[..., 0] <= r.positions[..., 0]).all()
    assert (r.boxes[..., 2] >= r.positions[..., 0]).all()


def test_boxes_are_derived_when_first_read_and_survive_pickling():
    import pickle

    from puzzles.rollout import Rollout

    puzzle = load_puzzle("Chaining")
    end = puzzle.new_simulation()
    end.place(puzzle.action_space.placement(puzzle.check_action(("obj2", 50, 450))))
    deferred = puzzle.run(("obj2", 50, 450))
    assert "boxes" not in vars(deferred)  # not derived until read
    copy = pickle.loads(pickle.dumps(deferred))  # pickling derives them (no pymunk inside)
    read = puzzle.run(("obj2", 50, 450)).boxes
    np.testing.assert_array_equal(copy.boxes, read)
    np.testing.assert_array_equal(deferred.boxes, read)
    assert "_box_source" not in vars(deferred)
    # The box of the first row is each object's pymunk bounding box as placed.
    for e in end.dynamic_entities():
        bbs = [s.cache_bb() for s in e.shapes]
        expected = (min(b.left for b in bbs), min(b.bottom for b in bbs),
                    max(b.right for b in bbs), max(b.top for b in bbs))
        np.testing.assert_allclose(read[0, deferred.index(e.name)], expected, atol=1e-6)
    assert Rollout(None, "unsolved").boxes.shape == (0, 0, 4)
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        deferred.nothing  # noqa: B018


def test_baseline_cached_and_not_an_attempt():
    puzzle = load_puzzle("Basic")
    assert puzzle.baseline is puzzle.baseline
    assert puzzle.baseline.names == ["Ball"] and not puzzle.baseline.solved


def test_run_many_matches_serial():
    puzzle = load_puzzle("Gap")
    actions = [("obj1", 100 + 40 * i, 450) for i in range(6)] + [("obj3", 5, 5)]
    serial = [puzzle.run(a) for a in actions]
    parallel = puzzle.run_many(actions, n_jobs=2)
    for a, b in zip(serial, parallel):
        assert (a.status, a.time) == (b.status, b.time)
        np.testing.assert_array_equal(a.positions, b.positions)


@pytest.mark.parametrize(
    "x, y",
    [
        (math.nan, 300),
        (300, math.inf),
        (-math.inf, 1),
        (0, 300),
        (600, 300),
        (300, 700),
        (-5, -5),
        (1e300, 1e300),
    ],
)
def test_bad_positions_are_illegal(x, y):
    puzzle = load_puzzle("Basic")
    r = puzzle.run(("obj1", x, y))
    assert r.status == "illegal" and not puzzle.is_legal(("obj1", x, y))


@pytest.mark.parametrize(
    "action", [("obj9", 100, 100), ("obj1", "left", 3), "obj1", 42, {"tool": "obj1"}]
)
def test_bad_actions_raise_clear_errors(action):
    with pytest.raises(ActionError) as err:
        load_puzzle("Basic").run(action)
    assert "obj9" in str(err.value) or "not an action" in str(err.value)


@settings(max_examples=60, deadline=None)
@given(
    tool=st.sampled_from(["obj1", "obj2", "obj3"]),
    x=st.floats(allow_nan=True, allow_infinity=True),
    y=st.floats(allow_nan=True, allow_infinity=True),
)
def test_any_float_position_is_safe(tool, x, y):
    r = load_puzzle("Unbox").run((tool, x, y), record=False)
    assert r.status in ("illegal", "solved", "unsolved")
    if not (0 < x < 600 and 0 < y < 600):
        assert r.status == "illegal"


# ---- physics as data ---------------------------------------------------------------------------
def _with_placement(physics, **changes):
    return physics.model_copy(update={"placement": physics.placement.model_copy(update=changes)})


def test_vt_physics_is_the_library_default():
    from puzzles.families.vt.physics import VT_PHYSICS

    puzzle = load_puzzle("Basic")
    assert puzzle.physics == VT_PHYSICS == puzzle.spec.physics
    assert (puzzle.max_time, puzzle.clock_step) == (20.0, 0.1)
    assert VT_PHYSICS.substeps(0.01) == [0.01] * 11  # the reference's remainder substep
    exact = VT_PHYSICS.model_copy(update={"substep_rule": "exact"})
    assert exact.substeps(0.01) == [0.01] * 10
    assert exact.substeps(0.03)[:3] == [0.03] * 3 and math.isclose(sum(exact.substeps(0.03)), 0.1)
    with pytest.raises(ValueError, match="world.substep"):
        VT_PHYSICS.substeps(0.0)


def test_physics_overrides_and_errors():
    from puzzles.families.vt.physics import VT_PHYSICS

    spec = load_puzzle("Basic").spec
    short = Puzzle(spec, max_time=5.0)
    assert short.max_time == 5.0 and short.clock_step == 0.1
    assert short.physics.placement == VT_PHYSICS.placement
    assert 5.0 <= short.run(None).time <= 5.1 + 1e-9  # the accumulated clock may need a step more
    with pytest.raises(ValueError, match="Puzzle max_time"):
        Puzzle(spec, max_time=-1.0)
    bare = spec.model_copy(update={"physics": None})
    with pytest.raises(ValueError, match="states no physics.*VT_PHYSICS"):
        Puzzle(bare)
    action = ("obj1", 90.0, 400.0)
    a, b = Puzzle(bare, physics=VT_PHYSICS).run(action), Puzzle(spec).run(action)
    assert a.status == b.status and np.array_equal(a.positions, b.positions)
    exact = Puzzle(spec, physics=VT_PHYSICS.model_copy(update={"substep_rule": "exact"}))
    assert not np.array_equal(exact.run(action).positions, b.positions)  # less physics per step


def test_placed_name_and_placement_rule_are_data():
    from puzzles.families.vt.physics import VT_PHYSICS

    spec = load_puzzle("Basic").spec
    action = ("obj1", 90.0, 400.0)
    vt = Puzzle(spec).run(action)
    assert vt.placed == "PLACED" == vt.names[-1]
    named = Puzzle(spec, physics=_with_placement(VT_PHYSICS, name="TOOL")).run(action)
    assert named.placed == "TOOL" == named.names[-1]
    assert np.array_equal(named.positions, vt.positions)
    assert Puzzle(spec).run(None).placed is None
    assert Puzzle(spec).run(("obj1", -50.0, 300.0)).placed is None
    outside = Puzzle(spec, physics=_with_placement(VT_PHYSICS, inside_world=False))
    assert outside.is_legal(("obj1", -50.0, 300.0)) and outside.legal_mask([("obj1", -50, 300)])[0]
    assert not outside.is_legal(("obj1", math.nan, 300.0))
    chaining = load_puzzle("Chaining")  # (100, 400) overlaps only the no-placement zone
    open_zones = Puzzle(chaining.spec, physics=_with_placement(VT_PHYSICS, sensors_block=False))
    zone_action = ("obj1", 100.0, 400.0)
    assert not chaining.is_legal(zone_action) and not chaining.legal_mask([zone_action])[0]
    assert open_zones.is_legal(zone_action) and open_zones.legal_mask([zone_action])[0]


def test_status_enum_reads_as_the_words():
    import json

    import puzzles
    from puzzles.rollout import Rollout, Status

    r = load_puzzle("Basic").run(("obj1", 90.0, 400.0))
    assert isinstance(r.status, Status) and r.status in ("solved", "unsolved")
    assert puzzles.ILLEGAL is Status.ILLEGAL and Status.SOLVED == "solved"
    assert json.dumps({"s": Status.UNSOLVED}) == '{"s": "unsolved"}'
    assert f"{Status.ILLEGAL}" == str(Status.ILLEGAL) == "illegal"
    assert Rollout(None, "solved").status is Status.SOLVED and Rollout(None, "solved").solved
    with pytest.raises(ValueError, match="won"):
        Rollout(None, "won")


def test_goals_do_not_import_the_world():
    import ast
    from pathlib import Path

    import puzzles.goals

    tree = ast.parse(Path(puzzles.goals.__file__).read_text())
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert "puzzles.world" not in imported


def test_tools_of_either_winding_place_and_fall_alike():
    """A counter-clockwise tool is the same body as its clockwise twin (no negative mass)."""
    spec = load_puzzle("Basic").spec
    cw = spec.tools["obj1"]
    ccw = {name: [part[::-1] for part in parts] for name, parts in spec.tools.items()}
    flipped = Puzzle(spec.model_copy(update={"tools": ccw}), physics=VT_PHYSICS)
    a, b = Puzzle(spec, physics=VT_PHYSICS).run(("obj1", 90, 400)), flipped.run(("obj1", 90, 400))
    assert cw != ccw["obj1"] and a.status == b.status
    assert np.allclose(a.positions, b.positions, atol=1e-6)
