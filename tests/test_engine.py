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
from puzzles.rollout import simulate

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
