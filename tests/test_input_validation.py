r"""Consistent validation: colours at load, time arguments, the puzzle argument, derived counts."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from puzzles import Puzzle, PuzzleFormatError, load_spec, load_vt_level, parse_spec, to_vt_dict
from puzzles.families.vt.library import load_puzzle_spec
from puzzles.physics import MAX_CLOCK_STEPS, MAX_SUBSTEPS
from puzzles.spec import MAX_COORDINATE, within_bounds
from puzzles.world import Simulation


@pytest.fixture(scope="module")
def basic():
    return load_puzzle_spec("Basic")


def one_line(err: pytest.ExceptionInfo) -> str:
    message = str(err.value)
    assert message and "\n" not in message
    return message


# ---- colours ------------------------------------------------------------------------------------
@pytest.mark.parametrize("color", ["blurple", "", [300, 0, 0], [1, 2], [-1, 0, 0, 255]])
def test_an_undrawable_colour_fails_at_load_naming_field_and_value(tmp_path, basic, color):
    d = basic.model_dump(mode="json")
    d["objects"][-1]["color"] = color if color != "" else "#12"
    path = tmp_path / "colour.json"
    path.write_text(json.dumps(d))
    with pytest.raises(PuzzleFormatError) as err:
        load_spec(path)
    message = one_line(err)
    assert "colour.json" in message and "objects.6.ball.color" in message
    if isinstance(color, str):
        assert repr(color or "#12") in message


def test_an_undrawable_colour_in_a_level_file_fails_at_load(tmp_path, basic):
    d = to_vt_dict(basic)
    d["world"]["objects"]["Goal"]["innerColor"] = "greeen"
    path = tmp_path / "level.json"
    path.write_text(json.dumps(d))
    with pytest.raises(PuzzleFormatError) as err:
        load_vt_level(path)
    assert "level.json" in one_line(err) and "inner_color" in str(err.value)
    assert "'greeen'" in str(err.value)


@pytest.mark.parametrize("color", ["none", "Red", "#ff8800", "navy", [1, 2, 3], [1, 2, 3, 4]])
def test_every_drawable_colour_loads(basic, color):
    d = basic.model_dump(mode="json")
    d["zones"] = [{"name": "z", "vertices": [[0, 0], [0, 9], [9, 9]], "color": color}]
    assert parse_spec(d).zones[0].color == (color if isinstance(color, str) else tuple(color))


# ---- time arguments and the puzzle argument -----------------------------------------------------
BAD_TIMES = [math.nan, -1, 0, math.inf, -math.inf, True, "5", [1.0], 1e9]


@pytest.mark.parametrize("value", BAD_TIMES, ids=repr)
@pytest.mark.parametrize("argument", ["max_time", "clock_step"])
def test_puzzle_refuses_bad_time_arguments(basic, argument, value):
    with pytest.raises(ValueError, match=f"Puzzle {argument}") as err:
        Puzzle(basic, **{argument: value})
    one_line(err)


@pytest.mark.parametrize("value", BAD_TIMES, ids=repr)
def test_with_time_limit_refuses_what_puzzle_refuses(basic, value):
    with pytest.raises(ValueError, match="Puzzle max_time") as err:
        Puzzle(basic).with_time_limit(value)
    one_line(err)


def test_good_time_arguments_are_kept_as_given(basic):
    puzzle = Puzzle(basic, max_time=np.float64(5), clock_step=0.05)
    assert (puzzle.max_time, puzzle.clock_step) == (5.0, 0.05)
    shorter = puzzle.with_time_limit(2)
    assert (shorter.max_time, shorter.clock_step) == (2.0, 0.05)


def test_a_run_of_too_many_clock_steps_is_refused(basic):
    with pytest.raises(ValueError, match=f"clock steps per run; at most {MAX_CLOCK_STEPS}") as err:
        Puzzle(basic, max_time=3600, clock_step=1e-4)
    one_line(err)


def test_a_clock_step_of_too_many_substeps_is_refused(basic):
    puzzle = Puzzle(basic, clock_step=60)  # 0.01 s substeps: 6000 per clock step, fine
    assert len(puzzle.physics.substeps(0.01)) == 6001
    with pytest.raises(ValueError, match=f"physics steps per clock step .*at most {MAX_SUBSTEPS}"):
        puzzle.physics.substeps(1e-4)


@pytest.mark.parametrize("spec, hint", [("Basic", "; load it first"), (None, "")])
def test_puzzle_refuses_what_is_not_a_spec(spec, hint):
    with pytest.raises(TypeError, match=f"spec must be a puzzles.PuzzleSpec, got "
                                        f"{type(spec).__name__}{hint}") as err:
        Puzzle(spec)
    one_line(err)


def test_the_episode_checks_its_puzzle_with_the_same_check():
    from pik_kernel.episode import check_puzzle

    with pytest.raises(TypeError, match=r"^puzzle must be a puzzles.Puzzle, got PuzzleSpec$"):
        check_puzzle(load_puzzle_spec("Basic"))


# ---- bounds of the format and what is built from it ---------------------------------------------
@pytest.mark.parametrize("mutate, field", [
    (lambda d: d["world"].update(width=1e12), "world.width"),
    (lambda d: d["world"].update(gravity=math.inf), "world.gravity"),
    (lambda d: d["world"].update(substep=1e-9), "world.substep"),
    (lambda d: d["world"]["defaults"].update(density=1e308), "world.defaults.density"),
    (lambda d: d["objects"][-1].update(radius=1e200), "objects.6.ball.radius"),
    (lambda d: d["objects"][-1].update(friction=math.nan), "objects.6.ball.friction"),
    (lambda d: d["objects"][-1].update(center=[1e7, 3]), "objects.6.ball.center.0"),
    (lambda d: d["objects"][5].update(points=[[0, 0], [5, 5], [10, 10]]), "objects.5.container"),
    (lambda d: d["tools"].update(obj1=[[[0, 0], [0, 1e300], [1, 0]]]), "tools.obj1"),
    (lambda d: d["physics"]["placement"].update(check_step=10), "physics.placement.check_step"),
    (lambda d: d["physics"].update(max_time=1e5), "physics.max_time"),
])
def test_out_of_bounds_numbers_are_one_line_errors(basic, mutate, field):
    d = basic.model_dump(mode="json")
    mutate(d)
    with pytest.raises(PuzzleFormatError) as err:
        parse_spec(d, source="bounds.json")
    message = one_line(err)
    assert message.startswith("bounds.json: invalid puzzle: ") and field in message


def test_level_file_fields_of_the_wrong_shape_are_one_line_errors(tmp_path, basic):
    for mutate, field in [
        (lambda d: d["world"].update(dims=600), "world.dims"),
        (lambda d: d["world"].update(dims=[600, "wide"]), "world.dims.1"),
        (lambda d: d["world"].update(gcond={"type": "ManyInGoal", "goal": "Goal",
                                            "objlist": 5}), "world.gcond.objlist"),
        (lambda d: d.update(toolNames=[["obj1"]]), "toolNames"),
    ]:
        d = to_vt_dict(basic)
        mutate(d)
        path = tmp_path / "level.json"
        path.write_text(json.dumps(d))
        with pytest.raises(PuzzleFormatError) as err:
            load_vt_level(path)
        assert "level.json" in one_line(err) and f"'{field}'" in str(err.value)


def test_a_mass_lost_to_rounding_is_an_error_not_a_static_body(basic):
    d = basic.model_dump(mode="json")
    d["objects"][-1].update(radius=1e-160, density=1e-6)
    spec = parse_spec(d)  # every number is within bounds: only the mass (1e-326) is not
    with pytest.raises(PuzzleFormatError, match="object 'Ball' of density 1e-06 has mass 0"):
        Simulation(spec)


def test_a_placement_must_lie_within_bounds():
    assert within_bounds(0.0, -MAX_COORDINATE / 2)
    for x in (math.nan, math.inf, MAX_COORDINATE, -1e300):
        assert not within_bounds(x, 0.0) and not within_bounds(0.0, x)
