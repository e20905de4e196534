"""Variations: the template builder against the reference, the library, and the generator."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from vt_variations import (  # tools/, on pytest's path
    TemplateError,
    build_reference_variations,
    build_variation,
    find_solution,
    generate_variations,
    initial_overlaps,
    is_wall,
    load_template,
    reference_base_level,
    reference_templates,
    scene_rejection,
    variation_name,
)

from puzzles import Puzzle, load_vt_level
from puzzles.families.vt.library import list_puzzles, load_puzzle_spec, variations_of
from puzzles.spec import PuzzleFormatError

BASIC_TEMPLATE = {  # Basic_20240419-224009
    "Table": {"prev": [0.0, 300.0, 0.0, 200.0], "new": [86, 209, 0, 426]},
    "links": {"Table": {"Ball": [-50.0, 0.0]}},
}
N_TEMPLATES = 207


# ---- fixtures -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def built(reference):
    """Every reference template's variation, freshly built: name -> spec."""
    bases, out = {}, {}
    for level, path in reference_templates(reference):
        if level not in bases:
            bases[level] = reference_base_level(reference, level)
        name = variation_name(level, path)
        out[name] = build_variation(bases[level], load_template(path), name, source=str(path),
                                    unknown_objects="ignore")
    return out


@pytest.fixture(scope="module")
def reference_built(reference):
    """The 60 variations built by the reference's own generator: name -> spec."""
    folder = reference / "vt-outcomes" / "variations"
    return {p.stem: load_vt_level(p) for p in sorted(folder.glob("*.json"))}


def _geometry(obj) -> list[list[tuple[float, float]]]:
    if obj.kind in ("poly", "goal"):
        return [obj.vertices]
    if obj.kind == "container":
        return [obj.points]
    if obj.kind == "compound":
        return obj.polygons
    if obj.kind == "ball":
        return [[obj.center, (obj.radius, 0.0)]]
    return [[obj.a, obj.b]]


# ---- the builder against the reference ------------------------------------------------------


def test_reference_set_sizes(reference, reference_built):
    assert len(reference_templates(reference)) == N_TEMPLATES
    assert len(reference_built) == 60


def test_builder_matches_reference_geometry(built, reference_built):
    """Same objects, same vertex order, coordinates within 1e-6 (in fact bit-identical)."""
    exact = 0
    for name, ref in reference_built.items():
        ours = built[name]
        assert [(o.name, o.kind) for o in ours.objects] == [(o.name, o.kind) for o in ref.objects]
        for a, b in zip(ours.objects, ref.objects, strict=True):
            assert a.model_dump(exclude={"vertices", "points", "polygons", "center", "radius",
                                         "a", "b"}) == \
                b.model_dump(exclude={"vertices", "points", "polygons", "center", "radius",
                                      "a", "b"}), (name, a.name)
            ga, gb = _geometry(a), _geometry(b)
            assert [len(p) for p in ga] == [len(p) for p in gb], (name, a.name)
            for pa, pb in zip(ga, gb, strict=True):
                for va, vb in zip(pa, pb, strict=True):
                    assert max(abs(va[0] - vb[0]), abs(va[1] - vb[1])) < 1e-6, (name, a.name)
        for key in ("world", "zones", "goal", "tools", "placement_hints", "description"):
            assert getattr(ours, key) == getattr(ref, key), (name, key)
        exact += ours.model_dump(exclude={"name"}) == ref.model_dump(exclude={"name"})
    assert exact == len(reference_built)


def test_builder_reproduces_reference_outcomes(reference, built):
    rows = list(csv.DictReader((reference / "vt-outcomes" / "variations.csv").open()))
    assert len(rows) == 1200
    puzzles: dict[str, Puzzle] = {}
    wrong = []
    for r in rows:
        p = puzzles.setdefault(r["level"], Puzzle(built[r["level"]]))
        out = p.run((r["tool"], float(r["x"]), float(r["y"])), record=False)
        ok = out.legal == (r["legal"] == "1")
        if out.legal and ok:
            ok = out.solved == (r["success"] == "1")
            if out.solved and ok:
                ok = round(out.time, 1) == float(r["success_time"])
        if not ok:
            wrong.append((r["level"], r["idx"], out.status, out.time))
    assert wrong == []


def test_unknown_template_objects(reference):
    """Towers_A_20240505-232931 names GoalBlockHigh; the level has BallGoalBlockHigh."""
    path = (reference / "virtual-tools-backbone" / "virtualtools" / "trials" / "Original"
            / "Towers_A" / "templates" / "Towers_A_20240505-232931.json")
    base = reference_base_level(reference, "Towers_A")
    with pytest.raises(TemplateError, match=r"Towers_A_20240505-232931\.json: field "
                                            r"'GoalBlockHigh': level 'Towers_A' has no object"):
        build_variation(base, load_template(path), "x", source=str(path))
    # the reference generator skips such entries: the level comes out unchanged
    spec = build_variation(base, load_template(path), "x", source=str(path),
                           unknown_objects="ignore")
    assert spec.model_dump(exclude={"name"}) == base.model_dump(exclude={"name"})


# ---- the builder without reference data -----------------------------------------------------


def test_mapping_order_and_links():
    base = load_puzzle_spec("Basic")
    spec = build_variation(base, BASIC_TEMPLATE, "v")
    # the engine's hull order (counter-clockwise from the lowest-left corner), reversed
    assert spec.object("Table").vertices == [(86.0, 426.0), (209.0, 426.0), (209.0, 0.0),
                                             (86.0, 0.0)]
    ball = spec.object("Ball")
    assert ball.radius == base.object("Ball").radius
    # the link: ball.xmin - table.xmax == -50 and ball.ymin - table.ymax == 0 (int boxes)
    assert int(ball.center[0] - ball.radius) - 209 == -50
    assert int(ball.center[1] - ball.radius) - 426 == 0
    assert [o.name for o in spec.objects] == [o.name for o in base.objects]
    assert spec.tools == base.tools and spec.goal == base.goal


def test_ball_takes_new_box():
    base = load_puzzle_spec("Basic")
    spec = build_variation(base, {"Ball": {"prev": [0, 1, 0, 1], "new": [100, 140, 300, 340]}},
                           "v")
    assert spec.object("Ball").center == (120.0, 320.0) and spec.object("Ball").radius == 20.0


def test_compound_readback_matches_engine():
    """The compound polygons the builder maps are the engine's shapes, in file order."""
    from vt_variations import _Scene

    from puzzles.world import Simulation

    base = load_puzzle_spec("Catapult")
    ours = _Scene(base).read_back("Catapult").polygons
    ent = Simulation(base).entities["Catapult"]
    pos = ent.body.position
    engine = [{tuple(v + pos) for v in s.get_vertices()} for s in ent.shapes]
    assert [set(part) for part in ours] == engine
    for part, file_part in zip(ours, base.object("Catapult").polygons, strict=True):
        assert np.allclose(part, file_part, atol=1e-9)


@pytest.mark.parametrize(("template", "message"), [
    ([1, 2], "a template must be a JSON object"),
    ({"Nope": {"prev": [0, 1, 0, 1], "new": [0, 1, 0, 1]}},
     "field 'Nope': level 'Basic' has no object 'Nope'"),
    ({"Table": {"prev": [0, 300, 0], "new": [0, 1, 0, 1]}},
     r"field 'Table.prev' must be \[xmin, xmax, ymin, ymax\]"),
    ({"Table": {"prev": [0, 300, 0, 200], "new": ["a", 5, 0, 1]}}, "field 'Table.new' must be"),
    ({"Table": {"prev": [0, 300, 0, 200], "new": [0, 1, 0, math.nan]}},
     "field 'Table.new' must be"),
    ({"Table": {"prev": [0, 300, 0, 200], "new": [10, 5, 0, 1]}},
     "field 'Table.new' is an empty or inverted box"),
    ({"Table": {"prev": [0, 0, 0, 200], "new": [0, 5, 0, 1]}},
     "field 'Table.prev' is an empty or inverted box"),
    ({"Table": {"prev": [0, 300, 0, 200]}}, "missing field 'Table.new'"),
    ({"Table": {"prev": [0, 300, 0, 200], "new": [0, 5, 0, 1], "old": 1}},
     "field 'Table' has unknown keys"),
    ({"Table": [0, 300, 0, 200]}, "field 'Table' must be an object"),
    ({"links": [1]}, "field 'links' must be an object"),
    ({"links": {"Table": {"Bal": [1, 2]}}}, "field 'links.Table.Bal': level 'Basic' has no"),
    ({"links": {"Table": {"Ball": [1]}}}, r"field 'links.Table.Ball' must be \[dx, dy\]"),
    ({"links": {"Table": {"Table": [1, 2]}}}, "field 'links.Table.Table' links an object to"),
])
def test_bad_templates(template, message):
    with pytest.raises(TemplateError, match=r"^my_template\.json: " + message):
        build_variation(load_puzzle_spec("Basic"), template, "v", source="my_template.json")


def test_bad_template_file(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text("{not json")
    with pytest.raises(PuzzleFormatError, match="broken.json: not valid JSON"):
        load_template(path)


# ---- the library ----------------------------------------------------------------------------


def test_library_holds_all_variations():
    names = list_puzzles("variations")
    assert len(names) == N_TEMPLATES
    counts = {level: len(variations_of(level)) for level in list_puzzles("original")}
    assert counts == {level: 16 if level == "Basic" else 11 if level == "Launch_A" else 10
                      for level in counts}
    for name in names:
        spec = load_puzzle_spec(name)
        assert spec.name == name


def test_library_is_up_to_date(reference, tmp_path):
    names = build_reference_variations(reference, tmp_path)
    assert len(names) == N_TEMPLATES
    assert names == list_puzzles("variations")
    for name in names:
        assert json.loads((tmp_path / f"{name}.json").read_text()) == \
            load_puzzle_spec(name).model_dump(mode="json", exclude_none=True)


def test_library_matches_reference_names(reference):
    rows = csv.DictReader((reference / "vt-outcomes" / "variations.csv").open())
    assert {r["level"] for r in rows} <= set(list_puzzles("variations"))


# ---- the generator --------------------------------------------------------------------------

FAST = {"solvable_checks": 15, "base_solutions": 2, "base_search": 100}


def test_generator_is_deterministic():
    base = load_puzzle_spec("Basic")
    a = generate_variations(base, 2, seed=7, **FAST)
    b = generate_variations(base, 2, seed=7, **FAST)
    c = generate_variations(base, 2, seed=8, **FAST)
    assert [s.name for s in a] == ["Basic_gen7_0", "Basic_gen7_1"]
    assert [s.model_dump() for s in a] == [s.model_dump() for s in b]
    assert [s.model_dump(exclude={"name"}) for s in a] != \
        [s.model_dump(exclude={"name"}) for s in c]


def _inside_world(spec) -> bool:
    w, h = spec.world.width, spec.world.height
    for o in spec.objects:
        if is_wall(o):
            continue
        pts = [p for poly in _geometry(o) for p in poly] if o.kind != "ball" else [
            (o.center[0] - o.radius, o.center[1] - o.radius),
            (o.center[0] + o.radius, o.center[1] + o.radius)]
        if not all(0 <= x <= w and 0 <= y <= h for x, y in pts):
            return False
    return True


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(min_value=0, max_value=2**31))
def test_generated_scenes_obey_rejection_rules(seed):
    base = load_puzzle_spec("Towers_A")
    allowed = initial_overlaps(base)
    (spec,) = generate_variations(base, 1, seed=seed, **FAST)
    assert initial_overlaps(spec) <= allowed
    assert scene_rejection(spec, allowed) is None
    assert not Puzzle(spec).baseline.solved
    assert _inside_world(spec)
    assert spec.model_dump(exclude={"name", "objects"}) == \
        base.model_dump(exclude={"name", "objects"})
    moved = [o.name for o, b in zip(spec.objects, base.objects, strict=True) if o != b]
    assert moved and not any(n.startswith("_") for n in moved)


def test_scene_rejection_reasons():
    base = load_puzzle_spec("Basic")
    table = base.object("Table")  # [0, 300] x [0, 200]
    sunk = build_variation(base, {"Ball": {"prev": [0, 1, 0, 1], "new": [100, 130, 180, 210]}},
                           "sunk")
    assert scene_rejection(sunk, initial_overlaps(base)) == "overlap: Ball/Table"
    assert table.vertices == sunk.object("Table").vertices
    goal = base.object("Goal")  # a cup: [330, 375] x [5, 100]
    gx0, gx1 = min(p[0] for p in goal.points), max(p[0] for p in goal.points)
    gy0 = min(p[1] for p in goal.points)
    fall_in = build_variation(base, {"Ball": {"prev": [0, 1, 0, 1],
                                              "new": [gx0 + 10, gx0 + 30, gy0 + 20, gy0 + 40]}},
                              "fall_in")
    assert gx0 + 30 < gx1
    assert scene_rejection(fall_in, initial_overlaps(base)) == "solved without a tool"
    assert scene_rejection(base, initial_overlaps(base)) is None


def test_unsolvable_scenes_are_rejected():
    base = load_puzzle_spec("Basic")
    # no placement tried at all: every candidate counts as never solvable
    with pytest.raises(RuntimeError, match="generated only 0 of 1"):
        generate_variations(base, 1, seed=0, solvable_checks=0, base_solutions=0,
                            max_attempts=3)
    # a known solution of Basic makes a small perturbation acceptable without random search
    (spec,) = generate_variations(base, 1, seed=0, solvable_checks=0, base_solutions=0,
                                  candidate_actions=[("obj1", 90.0, 400.0)],
                                  position_jitter=3.0, scale_jitter=0.02, max_attempts=20)
    assert Puzzle(spec).run(("obj1", 90.0, 400.0), record=False).solved


def test_find_solution_is_seeded():
    base = load_puzzle_spec("Shafts_A")
    a = find_solution(base, 30, np.random.default_rng(1))
    b = find_solution(base, 30, np.random.default_rng(1))
    assert a is not None and a == b
    assert Puzzle(base).run(a, record=False).solved


def test_generator_arguments():
    base = load_puzzle_spec("Basic")
    assert generate_variations(base, 0, seed=0) == []
    with pytest.raises(KeyError, match="no object 'Nope'"):
        generate_variations(base, 1, seed=0, objects=["Nope"])
    with pytest.raises(ValueError, match="scale_jitter"):
        generate_variations(base, 1, seed=0, scale_jitter=1.5)
