import json
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from puzzles import PuzzleFormatError, load_spec, parse_spec
from puzzles.families.vt.library import ORIGINAL_LEVELS, load_puzzle_spec


def basic_dict():
    return load_puzzle_spec("Basic").model_dump(mode="json")


def test_library_levels_validate_and_round_trip(tmp_path):
    for name in ORIGINAL_LEVELS:
        spec = load_puzzle_spec(name)
        path = tmp_path / f"{name}.json"
        path.write_text(spec.to_json())
        assert load_spec(path) == spec
        assert len(spec.tools) == 3


@pytest.mark.parametrize(
    "mutate, field",
    [
        (lambda d: d["objects"][4].update(vertices=[[0, 0], [1, 1]]), "objects.4.poly.vertices"),
        (lambda d: d["objects"][-1].update(radius=-3), "objects.6.ball.radius"),
        (lambda d: d["objects"][-1].update(center=[math.nan, 3]), "objects.6.ball.center"),
        (lambda d: d["world"].update(gravity="strong"), "world.gravity"),
        (lambda d: d["goal"].update(goal="Nowhere"), "goal"),
        (lambda d: d["tools"].update(obj1=[]), "tools"),
        (lambda d: d["objects"][0].update(kind="blob"), "objects.0"),
        (lambda d: d.update(colour="red"), "colour"),
        (
            lambda d: d["objects"][4].update(vertices=[[0, 0], [10, 0], [2, 2], [0, 10]]),
            "objects.4.poly.vertices",
        ),
    ],
)
def test_errors_name_file_and_field(tmp_path, mutate, field):
    d = basic_dict()
    mutate(d)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(d))
    with pytest.raises(PuzzleFormatError) as err:
        load_spec(path)
    assert str(path) in str(err.value)
    assert field in str(err.value)


def test_malformed_and_missing_files(tmp_path):
    bad = tmp_path / "broken.json"
    bad.write_text("{not json")
    with pytest.raises(PuzzleFormatError, match="broken.json: not valid JSON"):
        load_spec(bad)
    with pytest.raises(PuzzleFormatError, match="no such file"):
        load_spec(tmp_path / "missing.json")


def test_duplicate_names_rejected():
    d = basic_dict()
    d["objects"][5]["name"] = d["objects"][4]["name"]
    with pytest.raises(PuzzleFormatError, match="unique"):
        parse_spec(d)


json_values = st.recursive(
    st.none() | st.booleans() | st.floats(allow_nan=True) | st.text(max_size=5),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=5), inner, max_size=4)
    ),
    max_leaves=20,
)


@settings(max_examples=200, deadline=None)
@given(
    key=st.sampled_from(["world", "objects", "goal", "tools", "zones", "name"]), value=json_values
)
def test_parser_never_crashes_on_garbage(key, value):
    d = basic_dict()
    d[key] = value
    try:
        spec = parse_spec(d, source="fuzz.json")
    except PuzzleFormatError as err:
        assert "fuzz.json" in str(err)
    else:
        assert spec.name


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)), min_size=0, max_size=6))
def test_polygon_validation_is_total(vertices):
    d = basic_dict()
    d["objects"][4]["vertices"] = [list(v) for v in vertices]
    try:
        parse_spec(d)
    except PuzzleFormatError as err:
        assert "objects.4" in str(err)


def test_world_has_no_default_and_says_so():
    d = basic_dict()
    del d["world"]["width"]
    with pytest.raises(PuzzleFormatError, match=r"world\.width: Field required.*load_vt_level"):
        parse_spec(d, source="nowidth.json")
    d = basic_dict()
    del d["physics"]["max_time"]
    with pytest.raises(PuzzleFormatError, match=r"physics\.max_time: Field required"):
        parse_spec(d)
    d = basic_dict()
    del d["physics"]
    assert parse_spec(d).physics is None


def test_world_contains():
    import numpy as np

    w = load_puzzle_spec("Basic").world
    assert w.contains(1.0, 599.0) and not w.contains(0.0, 300.0) and not w.contains(300, 600)
    assert not w.contains(math.nan, 300.0) and not w.contains(300.0, math.inf)
    mask = w.contains(np.array([-1.0, 10.0, 700.0]), np.array([10.0, 10.0, 10.0]))
    assert mask.tolist() == [False, True, False]


def test_shape_centroids_are_the_engine_body_positions():
    from puzzles.world import Simulation

    for name in ORIGINAL_LEVELS:
        spec = load_puzzle_spec(name)
        sim = Simulation(spec)
        for o in spec.objects:
            e = sim.entities[o.name]
            if e.dynamic:
                assert o.centroid() == tuple(e.body.position), (name, o.name)


def test_shape_bounds_and_maps():
    spec = load_puzzle_spec("Catapult")
    for o in spec.objects:
        x0, x1, y0, y1 = o.bounds()
        moved = o.translated(10.0, -5.0)
        assert moved.bounds() == pytest.approx((x0 + 10, x1 + 10, y0 - 5, y1 - 5))
        assert type(moved) is type(o) and moved.name == o.name
        cx, cy = o.centroid()
        assert moved.centroid() == pytest.approx((cx + 10, cy - 5))
        mirrored = o.mapped(lambda x, y: (-x, y))
        assert mirrored.bounds() == pytest.approx((-x1, -x0, y0, y1))
    ball = spec.object("Ball")
    assert ball.bounds() == (ball.center[0] - ball.radius, ball.center[0] + ball.radius,
                             ball.center[1] - ball.radius, ball.center[1] + ball.radius)


def test_loading_a_spec_loads_neither_the_renderer_nor_pillow():
    import subprocess
    import sys

    code = ("import sys; from puzzles.spec import parse_spec; "
            "from puzzles.families.vt.library import load_puzzle_spec; load_puzzle_spec('Basic'); "
            "print(sorted(m for m in sys.modules if m == 'PIL' or m == 'puzzles.render'))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


@settings(max_examples=50, deadline=None)
@given(st.tuples(*[st.integers(0, 255)] * 3) | st.tuples(*[st.integers(0, 255)] * 4),
       st.floats(0.0, 1.0))
def test_any_rgb_tuple_is_a_colour_and_alpha_scales_it(rgb, alpha):
    from puzzles.colors import check_color, to_rgba

    assert check_color(rgb) == rgb
    r, g, b, a = to_rgba(rgb, alpha)
    assert (r, g, b) == rgb[:3] and a == round((rgb[3] if len(rgb) == 4 else 255) * alpha)


def test_colour_words_pillow_names_and_unknown_colours():
    from puzzles.colors import VT_COLORS, check_color, to_rgba

    assert all(to_rgba(word)[:3] == rgb for word, rgb in VT_COLORS.items())
    assert to_rgba("#102030") == (16, 32, 48, 255) and to_rgba("none") is None
    with pytest.raises(ValueError, match="unknown colour 'chartreusy'"):
        check_color("chartreusy")
    with pytest.raises(PuzzleFormatError, match="color"):
        spec = json.loads(load_puzzle_spec("Basic").to_json())
        spec["objects"][0]["color"] = "chartreusy"
        parse_spec(spec)
