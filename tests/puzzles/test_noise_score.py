r"""Tests of the noisy mental simulator (``puzzles.noise``) and the rollout score
(``puzzles.score``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from puzzles import geometry
from puzzles._native import prefer_native
from puzzles.building import COLTYPE_PLACED, COLTYPE_SENSOR, COLTYPE_SOLID
from puzzles.families.vt.library import load_puzzle, load_puzzle_spec
from puzzles.geometry import box_distance, convex_hull, convex_polygon_distance
from puzzles.noise import (
    MentalSimulator,
    NoiseParams,
    coarser_physics,
    collision_noise,
    merged_substeps,
    noisy_spec,
    scene_contacts,
    static_groups,
)
from puzzles.puzzle import Puzzle
from puzzles.rollout import ILLEGAL, Rollout, SettleRule
from puzzles.score import (
    DEFAULT_BETA,
    UNSOLVED_SCALE,
    baseline_distance,
    goal_distance,
    goal_distances,
    imagined_score,
    score,
    score_from_distances,
    shaped_value,
)
from puzzles.spec import parse_spec
from puzzles.world import Simulation

SOLVING = ("obj1", 90, 400)  # solves Basic in the true world
SOLVING_UNSUPPORT = ("obj1", 107, 511)  # solves Unsupport in the true world
ACTIONS = [SOLVING, ("obj3", 90, 500), ("obj2", 90, 300), ("obj3", 100, 100), None]


@pytest.fixture(scope="module")
def basic() -> Puzzle:
    return load_puzzle("Basic")


def _variant(name: str, **changes) -> Puzzle:
    data = load_puzzle_spec(name).model_dump()
    data.update(changes)
    return Puzzle(parse_spec(data))


def _only(**levels) -> NoiseParams:
    return NoiseParams(**{**{f: 0.0 for f in NoiseParams.__dataclass_fields__}, **levels})


def _same(r1, r2) -> None:
    assert r1.status == r2.status
    assert r1.time == r2.time
    assert r1.names == r2.names
    assert np.array_equal(r1.times, r2.times)
    assert np.array_equal(r1.positions, r2.positions)
    assert np.array_equal(r1.angles, r2.angles)


# ---- NoiseParams ---------------------------------------------------------------------------
def test_defaults_are_ssup():
    p = NoiseParams()
    assert (p.position_static, p.position_moving, p.collision_direction,
            p.collision_elasticity, p.gravity) == (5.0, 5.0, 0.2, 0.2, 0.1)
    assert (p.density, p.friction, p.elasticity) == (0.1, 0.1, 0.1)
    none = NoiseParams.none()
    assert all(getattr(none, f) == 0.0 for f in NoiseParams.__dataclass_fields__)
    assert not none.scene_noise and not none.collision_noise


@pytest.mark.parametrize("field", list(NoiseParams.__dataclass_fields__))
@pytest.mark.parametrize("bad", [-0.1, math.nan, math.inf, "1", True, None])
def test_validation_names_the_field(field, bad):
    with pytest.raises(ValueError, match=rf"NoiseParams\.{field}\b"):
        NoiseParams(**{field: bad})


def test_params_are_frozen():
    with pytest.raises(AttributeError):
        NoiseParams().gravity = 0.3  # type: ignore[misc]


# ---- the noise-free mental simulator is the true simulator -----------------------------------
@pytest.mark.parametrize("action", ACTIONS)
def test_no_noise_equals_true_simulator(basic, action):
    mind = MentalSimulator(basic, NoiseParams.none(), seed=7)
    assert noisy_spec(basic.spec, NoiseParams.none(), np.random.default_rng(0)) is basic.spec
    _same(mind.run(action, seed=3), basic.run(action))
    assert [r.status for r in mind.run_many(action, 2, seed=1)] == [basic.run(action).status] * 2


def test_no_noise_success_rate(basic):
    assert MentalSimulator(basic, NoiseParams.none()).success_rate(SOLVING, 3, seed=0) == 1.0


# ---- stopping still rollouts early (SettleRule) ---------------------------------------------
LOOSE = SettleRule(speed=1e6, angular_speed=1e6, duration=0.1)  # everything counts as still


@pytest.mark.parametrize("field", ["speed", "angular_speed", "duration"])
@given(bad=st.one_of(st.floats(max_value=0.0), st.just(math.inf), st.just(math.nan),
                     st.just("1"), st.just(True), st.none()))
@settings(max_examples=20, deadline=None)
def test_settle_rule_validation_names_the_field(field, bad):
    with pytest.raises(ValueError, match=rf"SettleRule\.{field}\b"):
        SettleRule(**{field: bad})


def test_settled_rollout_is_the_full_one_then_frozen():
    """Until the rule fires the physics (and its collision noise) is the full run's; after it,
    the last state is repeated to the time limit and the run ends unsolved."""
    table = load_puzzle("Table_A")
    action = ("obj1", 100, 400)  # lands on the table's left and rests there
    full = MentalSimulator(table, seed=0).run(action, seed=1)
    settled = MentalSimulator(table, seed=0, settle=SettleRule()).run(action, seed=1)
    assert full.status == settled.status == "unsolved" and full.time == settled.time
    assert np.array_equal(full.times, settled.times)
    moved = np.abs(np.diff(settled.positions, axis=0)).max(axis=(1, 2)) > 0
    stop = int(np.nonzero(moved)[0][-1]) + 2  # first frozen frame
    assert stop < len(settled.times) // 2  # it settled well before the 20 s limit
    assert np.array_equal(full.positions[:stop], settled.positions[:stop])
    speeds = np.linalg.norm(settled.velocities[stop - 1], axis=1)
    assert speeds.max() < SettleRule().speed


def test_settle_never_stops_a_running_goal_timer(basic):
    """A ball resting in the goal from the start still wins; the same rule stops a solving
    action of Basic before its ball gets there."""
    data = basic.spec.model_dump()
    for obj in data["objects"]:
        if obj["name"] == "Ball":
            obj.update(center=(352.0, 20.0), radius=8.0)
    resting = Puzzle(parse_spec(data))
    assert resting.run(None, settle=LOOSE).solved
    assert resting.run(None, settle=LOOSE).time == resting.run(None).time
    assert basic.run(SOLVING).solved and not basic.run(SOLVING, settle=LOOSE).solved


# ---- determinism and variability -------------------------------------------------------------
def test_same_seed_same_rollout(basic):
    a = MentalSimulator(basic, seed=1, cache_size=0)
    b = MentalSimulator(basic, seed=1)
    _same(a.run(SOLVING, seed=11), b.run(SOLVING, seed=11))
    _same(b.run(SOLVING, seed=11), b.run(SOLVING, seed=11))  # from the scene cache
    assert a.scene(4) == b.scene(4)
    # unseeded runs are reproducible from the simulator's seed and differ from one another
    c, d = MentalSimulator(basic, seed=5), MentalSimulator(basic, seed=5)
    first = [c.run(SOLVING) for _ in range(3)]
    for r1, r2 in zip(first, [d.run(SOLVING) for _ in range(3)], strict=True):
        _same(r1, r2)
    assert not np.array_equal(first[0].positions[-1], first[1].positions[-1])


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(1e-4, 1.0), min_size=1, max_size=30), st.integers(1, 40))
def test_merged_substeps_cover_the_same_time(substeps, factor):
    merged = merged_substeps(substeps, factor)
    assert len(merged) == math.ceil(len(substeps) / factor)
    assert math.isclose(sum(merged), sum(substeps), rel_tol=1e-12)
    assert len(set(merged)) == 1


def test_coarser_physics_hook_merges_the_substeps(basic):
    sim = Simulation(basic.spec, basic.physics)
    steps = list(sim.substeps)
    coarser_physics(2)(sim)
    assert sim.substeps == merged_substeps(steps, 2)
    assert len(sim.substeps) < len(steps)


def test_coarser_mental_simulator(basic):
    fine = MentalSimulator(basic, seed=3)
    _same(fine.run(SOLVING, seed=4),
          MentalSimulator(basic, seed=3, substep_factor=1).run(SOLVING, seed=4))
    coarse = MentalSimulator(basic, seed=3, substep_factor=2)
    assert coarse.scene(4) == fine.scene(4)  # scenes are drawn with the true physics
    a, b = coarse.run(SOLVING, seed=4), fine.run(SOLVING, seed=4)
    assert np.array_equal(a.times[:5], b.times[:5])  # imagined time keeps the true pace
    assert not np.array_equal(a.positions[5:10], b.positions[5:10])
    _same(a, MentalSimulator(basic, seed=3, substep_factor=2).run(SOLVING, seed=4))
    for bad in (0, 1.5, True):
        with pytest.raises(ValueError, match="substep_factor"):
            MentalSimulator(basic, substep_factor=bad)


def test_seeds_differ_and_scene_is_shared_across_actions(basic):
    mind = MentalSimulator(basic, seed=0)
    assert mind.scene(0) != mind.scene(1)
    assert mind.scene(0) != basic.spec
    finals = {tuple(mind.run(SOLVING, seed=s).positions[-1, 0]) for s in range(5)}
    assert len(finals) == 5


def test_noise_changes_outcomes(basic):
    rate = MentalSimulator(basic, seed=0).success_rate(SOLVING, 30, seed=0)
    assert 0 < rate < 1


def test_bad_seeds(basic):
    mind = MentalSimulator(basic)
    with pytest.raises(ValueError, match="seed"):
        mind.run(SOLVING, seed=-1)
    with pytest.raises(ValueError, match="seed"):
        MentalSimulator(basic, seed=1.5)
    with pytest.raises(ValueError, match="n must"):
        mind.success_rate(SOLVING, 0)


def test_illegal_in_the_noisy_scene_is_an_illegal_rollout(basic):
    # just above the resting ball: legal in the true scene, illegal when the ball is higher
    action = ("obj3", 100, 236)
    assert basic.is_legal(action)
    mind = MentalSimulator(basic, _only(position_static=5.0), seed=0)
    statuses = {mind.run(action, seed=s, record=False).status for s in range(20)}
    assert ILLEGAL in statuses and len(statuses) > 1
    assert MentalSimulator(basic, seed=0).run(("obj3", 100, 100)).status == ILLEGAL
    assert MentalSimulator(basic, seed=0).run(("obj3", math.nan, 100)).status == ILLEGAL


# ---- scene noise ---------------------------------------------------------------------------
WALL_NAMES = frozenset({"_LeftWall", "_BottomWall", "_RightWall", "_TopWall"})


def _moved(spec_a, spec_b) -> set[str]:
    return {a.name for a, b in zip(spec_a.objects, spec_b.objects, strict=True) if a != b}


def test_static_groups_move_together():
    spec = load_puzzle_spec("Towers_A")
    contacts = scene_contacts(spec)
    assert contacts.walls == WALL_NAMES  # found from the geometry alone
    groups = static_groups(contacts)
    table = next(g for g in groups if "Table" in g)
    assert set(contacts.dynamic) <= set(table)  # every block rests on the table, directly or not
    assert not any(set(g) & WALL_NAMES for g in groups)
    for seed in range(3):
        noisy = noisy_spec(spec, _only(position_static=5.0), np.random.default_rng(seed))
        assert not _moved(spec, noisy) & WALL_NAMES
        shifts = {n: np.subtract(noisy.object(n).vertices, spec.object(n).vertices)
                  for n in table if spec.object(n).kind == "poly"}
        first = next(iter(shifts.values()))[0]
        assert np.linalg.norm(first) > 0
        for d in shifts.values():
            np.testing.assert_allclose(d, np.broadcast_to(first, d.shape), atol=1e-9)
        keep = {p for p in contacts.pairs if not p & WALL_NAMES}
        assert keep <= scene_contacts(noisy).pairs  # contacts within groups survive


def test_contacts_ignore_distant_collinear_edges():
    pairs = scene_contacts(load_puzzle_spec("Towers_A")).pairs
    assert frozenset(("Table", "RegBlockLL")) in pairs
    # 30 px apart; pymunk's shapes_collide reports a distance-0 contact for these
    assert frozenset(("BallGoalBlockHigh", "RegBlockLL")) not in pairs


def test_static_object_touching_walls_only_moves_alone(basic):
    groups = static_groups(scene_contacts(basic.spec))
    assert ["Table", "Ball"] in groups and ["Goal"] in groups  # the cup touches only the floor
    noisy = noisy_spec(basic.spec, _only(position_static=5.0), np.random.default_rng(1))
    assert _moved(basic.spec, noisy) == {"Table", "Ball", "Goal"}
    d_table = np.subtract(noisy.object("Table").vertices[0], basic.spec.object("Table").vertices[0])
    d_ball = np.subtract(noisy.object("Ball").center, basic.spec.object("Ball").center)
    np.testing.assert_allclose(d_table, d_ball)


@pytest.mark.parametrize("name", ["Basic", "Chaining", "Towers_A", "Unbox"])
def test_moving_noise_keeps_contacts(name):
    spec = load_puzzle_spec(name)
    contacts = scene_contacts(spec)
    moved = set()
    for seed in range(3):
        noisy = noisy_spec(spec, _only(position_moving=5.0), np.random.default_rng(seed),
                           contacts=contacts)
        assert scene_contacts(noisy).pairs == contacts.pairs
        changed = _moved(spec, noisy)
        assert changed <= set(contacts.dynamic)
        moved |= changed
    assert moved


def test_property_and_gravity_noise(basic):
    params = _only(density=0.1, friction=0.1, elasticity=0.1, gravity=0.2)
    noisy = noisy_spec(basic.spec, params, np.random.default_rng(0))
    assert noisy.world.defaults == basic.spec.world.defaults  # the tool's material is exact
    assert noisy.world.gravity != basic.spec.world.gravity and noisy.world.gravity >= 0
    for a, b in zip(basic.spec.objects, noisy.objects, strict=True):
        if a.kind == "goal":
            continue
        assert b.friction != 0.5 and b.friction >= 0 and b.elasticity >= 0
        if a.dynamic:
            assert b.density != a.density and b.density >= 0
        assert b.model_dump(include={"center", "vertices", "points"}) == a.model_dump(
            include={"center", "vertices", "points"})


# ---- collision noise -----------------------------------------------------------------------
def test_collision_hook_keeps_existing_handlers(basic):
    touch = _variant("Basic", goal={"kind": "touch", "objects": ["Ball", "Goal"],
                                    "duration": 0.5})
    true = touch.run(SOLVING)
    assert true.solved
    sim = Simulation(touch.spec)
    before = {pair: (sim.space.add_collision_handler(*pair).begin,
                     sim.space.add_collision_handler(*pair).separate)
              for pair in [(COLTYPE_SOLID, COLTYPE_SOLID), (COLTYPE_PLACED, COLTYPE_SOLID),
                           (COLTYPE_SOLID, COLTYPE_SENSOR), (COLTYPE_PLACED, COLTYPE_SENSOR)]}
    collision_noise(NoiseParams(), np.random.default_rng(0))(sim)
    for pair, callbacks in before.items():
        h = sim.space.add_collision_handler(*pair)
        assert (h.begin, h.separate) == callbacks
        assert (h.pre_solve is not None) == (COLTYPE_SENSOR not in pair)
    tiny = _only(collision_direction=1e-9, collision_elasticity=1e-9)
    for puzzle in (basic, touch):  # sensor and touch goals are still detected
        assert MentalSimulator(puzzle, tiny).run(SOLVING, seed=0).solved


def test_no_collision_noise_installs_nothing(basic):
    sim = Simulation(basic.spec)
    collision_noise(_only(gravity=0.1), np.random.default_rng(0))(sim)
    assert sim.space.add_collision_handler(COLTYPE_SOLID, COLTYPE_SOLID).pre_solve is None


@pytest.mark.parametrize("copy_first_point", [False, True])
def test_normals_rotate_points_stay(basic, copy_first_point):
    sim = Simulation(basic.spec)
    collision_noise(_only(collision_direction=0.2), np.random.default_rng(0),
                    copy_first_point=copy_first_point)(sim)
    assert sim.place_tool(basic.spec.tools["obj3"], 200, 206)  # a bar lands flat on the table
    seen = []
    for pair in [(COLTYPE_SOLID, COLTYPE_SOLID), (COLTYPE_PLACED, COLTYPE_SOLID)]:
        handler = sim.space.add_collision_handler(*pair)

        def check(arb, space, data, _noisify=handler.pre_solve):
            before = arb.contact_point_set
            result = _noisify(arb, space, data)
            seen.append((before, arb.contact_point_set))
            return result

        handler.pre_solve = check
    for _ in range(5):
        sim.step()
    assert any(len(before.points) == 2 for before, _ in seen)
    for before, after in seen:
        assert abs(after.normal.length - 1) < 1e-9
        assert after.normal.get_distance(before.normal) > 0
        expect = [before.points[0]] * len(before.points) if copy_first_point else before.points
        for p, q in zip(expect, after.points, strict=True):
            assert p.point_a.get_distance(q.point_a) < 1e-9
            assert p.point_b.get_distance(q.point_b) < 1e-9


def _same_rollout(a: Rollout, b: Rollout) -> bool:
    return (a.status == b.status and a.time == b.time and np.array_equal(a.positions, b.positions)
            and np.array_equal(a.angles, b.angles))


@settings(max_examples=12, deadline=None)
@given(level=st.sampled_from(["Basic", "Unsupport", "Catapult"]),
       action=st.sampled_from([SOLVING, ("obj3", 90, 500), ("obj2", 300, 300), SOLVING_UNSUPPORT]),
       sd_dir=st.sampled_from([0.0, 0.05, 0.2, 1.0]), sd_e=st.sampled_from([0.0, 0.2, 2.0]),
       copy_first_point=st.booleans(), seed=st.integers(0, 2**32 - 1))
def test_compiled_and_python_collision_noise_agree_bit_for_bit(level, action, sd_dir, sd_e,
                                                               copy_first_point, seed):
    puzzle = load_puzzle(level)
    params = _only(collision_direction=sd_dir, collision_elasticity=sd_e + (sd_dir == 0) * 0.1)
    runs = [puzzle.run(action, on_build=collision_noise(
        params, np.random.default_rng(seed), copy_first_point=copy_first_point,
        compiled=compiled)) for compiled in (False, True)]
    assert _same_rollout(*runs)


def test_compiled_collision_noise_chains_after_an_existing_pre_solve(basic):
    sim = Simulation(basic.spec)
    calls = []
    handler = sim.space.add_collision_handler(COLTYPE_SOLID, COLTYPE_SOLID)
    handler.pre_solve = lambda arb, space, data: calls.append(1) or True
    collision_noise(NoiseParams(), np.random.default_rng(0), compiled=True)(sim)
    assert sim.place_tool(basic.spec.tools["obj3"], 200, 206)
    for _ in range(60):
        sim.step()
    assert calls  # the existing callback still runs, after the (Python) noise


# ---- score: pure function ------------------------------------------------------------------
def test_hand_computed_scores():
    assert shaped_value(50, 100) == pytest.approx(0.5 * math.exp(-0.5))
    assert score_from_distances(50, 100) == pytest.approx(0.9 * 0.5 * math.exp(-0.5))
    assert score_from_distances(0, 100) == pytest.approx(0.9)
    assert score_from_distances(30, 120, beta=0.0) == pytest.approx(0.9 * 0.75)
    assert score_from_distances(20, 80, beta=-0.05, unsolved_scale=0.5) == pytest.approx(
        0.5 * 0.75 * math.exp(-1.0))
    assert score_from_distances(100, 100) == 0.0 and score_from_distances(150, 100) == 0.0
    assert score_from_distances(0, 0) == 0.0  # d_0 == 0: no measurable progress
    assert score_from_distances(500, 100, solved=True) == 1.0
    assert (DEFAULT_BETA, UNSOLVED_SCALE) == (-0.01, 0.9)


def test_score_validation():
    with pytest.raises(ValueError, match="beta"):
        score_from_distances(1, 2, beta=0.1)
    with pytest.raises(ValueError, match="beta"):
        shaped_value(1, 2, beta=math.nan)
    with pytest.raises(ValueError, match="unsolved_scale"):
        score_from_distances(1, 2, unsolved_scale=1.0)
    with pytest.raises(ValueError, match="non-negative"):
        shaped_value(-1, 2)


distance = st.floats(0, 2000, allow_nan=False)
beta = st.floats(-0.1, 0, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(d_c=distance, d_0=distance, solved=st.booleans(), beta=beta)
def test_score_range(d_c, d_0, solved, beta):
    s = score_from_distances(d_c, d_0, solved, beta)
    assert 0 <= s <= 1
    assert (s == 1) == solved
    if not solved:
        assert s <= UNSOLVED_SCALE


@settings(max_examples=200, deadline=None)
@given(d1=distance, d2=distance, d_0=st.floats(1e-3, 2000), beta=beta)
def test_score_monotone_in_distance(d1, d2, d_0, beta):
    lo, hi = sorted((d1, d2))
    assert score_from_distances(lo, d_0, beta=beta) >= score_from_distances(hi, d_0, beta=beta)
    if hi - lo > 1e-9 * d_0 and hi < d_0:  # strictly, beyond float resolution
        assert shaped_value(lo, d_0, beta) > shaped_value(hi, d_0, beta)


coord = st.floats(-300, 300, allow_nan=False)


@settings(max_examples=100, deadline=None)
@given(cloud=st.lists(st.tuples(coord, coord), min_size=3, max_size=12),
       queries=st.lists(st.tuples(coord, coord), min_size=1, max_size=20))
def test_polygon_distance_matches_scalar_oracle(cloud, queries):
    hull = convex_hull(np.array(cloud))
    if len(hull) < 3 or geometry.area(hull.tolist()) < 1.0:
        return
    got = convex_polygon_distance(np.array(queries), hull)
    want = [point_polygon_distance(x, y, hull.tolist()) for x, y in queries]
    np.testing.assert_allclose(got, want, atol=1e-6)


def test_hull_and_boxes():
    cup = np.array([[0, 10], [0, 0], [10, 0], [10, 10]])
    arrow = np.array([[0, 0], [10, 0], [5, 3], [5, 10]])  # not convex: (5, 3) is inside
    np.testing.assert_array_equal(convex_hull(cup), [[0, 0], [10, 0], [10, 10], [0, 10]])
    assert len(convex_hull(arrow)) == 3
    assert convex_polygon_distance(np.array([[5, 2], [5, 5], [20, 0]]), convex_hull(arrow)
                                   ).tolist()[:2] == [0.0, 0.0]
    a = np.array([0, 0, 10, 10])
    assert box_distance(a, np.array([13, 14, 20, 20])) == pytest.approx(5.0)
    assert box_distance(a, np.array([5, 5, 20, 20])) == 0.0
    assert box_distance(a, np.array([-7, 2, -3, 3])) == pytest.approx(3.0)


# ---- score of rollouts ---------------------------------------------------------------------
def test_basic_scores(basic):
    d_0 = baseline_distance(basic)
    assert d_0 == pytest.approx(math.hypot(330 - 100, 215 - 100))  # ball at rest on the table
    assert score(basic, basic.run(SOLVING)) == 1.0
    illegal = basic.run(("obj3", 100, 100))
    assert score(basic, illegal) == 0.0 and goal_distance(basic, illegal) == math.inf
    r = basic.run(("obj2", 90, 300))
    assert not r.solved
    cup = basic.spec.object("Goal").points
    d_c = min(point_polygon_distance(x, y, cup) for x, y in r.track("Ball").tolist())
    assert goal_distance(basic, r) == pytest.approx(d_c)
    assert 0 < d_c < d_0
    assert score(basic, r) == pytest.approx(0.9 * (1 - d_c / d_0) * math.exp(-0.01 * d_c))
    assert score(basic, r, beta=0) == pytest.approx(0.9 * (1 - d_c / d_0))
    assert score(basic, r, d_0=2 * d_c) == pytest.approx(0.9 * 0.5 * math.exp(-0.01 * d_c))
    assert goal_distances(basic, r).shape == r.times.shape
    with pytest.raises(ValueError, match="record=True"):
        score(basic, basic.run(("obj2", 90, 300), record=False))
    assert score(basic, basic.run(SOLVING, record=False)) == 1.0


def test_touch_goal_distance(basic):
    touch = _variant("Basic", goal={"kind": "touch", "objects": ["Ball", "Goal"],
                                    "duration": 0.5})
    r = touch.run(("obj2", 90, 300))
    cup_box = Simulation(touch.spec).entities["Goal"].bounding_box()
    want = min(box_distance(b, np.array(cup_box)) for b in r.boxes[:, r.index("Ball")])
    assert goal_distance(touch, r) == pytest.approx(want)
    anything = _variant("Basic", goal={"kind": "touch", "objects": ["Ball", "*"],
                                       "duration": 0.5})
    assert goal_distance(anything, anything.run(None)) == 0.0  # resting on the table


def test_moving_container_region():
    spec = load_puzzle_spec("Falling_A")
    points = spec.object("Container").points
    c0 = np.array(geometry.centroid(points))
    cup = _variant("Falling_A", goal={"kind": "in_goal", "goal": "Container",
                                      "objects": ["Ball"], "duration": 100.0})
    # by hand: at t=0 the ball is 100 px above the rim (y = 300); at t=1 the cup is upside down
    # (turned by pi about its centre) and 10 px right, its rim now the lowest edge, at
    # y = 2 c0_y - 300, and the ball right below it
    synthetic = Rollout(None, "unsolved", names=["Container", "Ball"],
                        times=np.array([0.0, 0.1]),
                        positions=np.array([[c0, [300, 400]], [c0 + [10, 0], [310, c0[1] - 150]]]),
                        angles=np.array([[0.0, 0.0], [math.pi, 0.0]]),
                        boxes=np.zeros((2, 2, 4)))
    rim = c0[1] - (300 - c0[1])
    np.testing.assert_allclose(goal_distances(cup, synthetic), [100.0, rim - (c0[1] - 150)])
    r = cup.run(("obj2", 220, 400))  # knocks the cup over and the ball out
    i, j = r.index("Container"), r.index("Ball")
    assert np.abs(r.angles[:, i]).max() > 0.3
    local = np.subtract(points, c0)
    want = []
    for t in range(len(r.times)):
        c, s = math.cos(r.angles[t, i]), math.sin(r.angles[t, i])
        (cx, cy), (bx, by) = r.positions[t, i].tolist(), r.positions[t, j].tolist()
        world = [(cx + c * x - s * y, cy + s * x + c * y) for x, y in local.tolist()]
        want.append(point_polygon_distance(bx, by, world))
    assert max(want) > 10
    np.testing.assert_allclose(goal_distances(cup, r), want, atol=1e-9)


def test_several_targets_take_the_minimum():
    spec = load_puzzle_spec("Falling_A")
    both = _variant("Falling_A", goal={**spec.goal.model_dump(), "objects": ["Ball", "Container"]})
    r = both.run(("obj2", 220, 400))
    single = [goal_distances(_variant("Falling_A", goal={**spec.goal.model_dump(),
                                                         "objects": [n]}), r)
              for n in ("Ball", "Container")]
    np.testing.assert_allclose(goal_distances(both, r), np.minimum(*single))
    assert goal_distance(both, r) == pytest.approx(min(s.min() for s in single))


def test_mental_rollouts_score_in_range(basic):
    mind = MentalSimulator(basic, seed=2)
    scores = [score(basic, r) for r in mind.run_many(("obj2", 90, 300), 5, seed=0)]
    assert all(0 <= s <= 1 for s in scores) and len(set(scores)) > 1


# A scalar, loop-based oracle for the vectorised distance in puzzles.score.
def point_polygon_distance(px: float, py: float, vertices: list) -> float:
    """Euclidean distance from a point to a convex polygon (0 inside or on it)."""
    px, py = float(px), float(py)
    inside = True
    sign = 0
    best = math.inf
    n = len(vertices)
    for i in range(n):
        ax, ay = vertices[i]
        bx, by = vertices[(i + 1) % n]
        ex, ey = bx - ax, by - ay
        cross = ex * (py - ay) - ey * (px - ax)
        s = (cross > 0) - (cross < 0)
        if s != 0:
            if sign == 0:
                sign = s
            elif s != sign:
                inside = False
        length2 = ex * ex + ey * ey
        t = 0.0 if length2 == 0 else max(0.0, min(1.0, ((px - ax) * ex + (py - ay) * ey) / length2))
        best = min(best, math.hypot(px - (ax + t * ex), py - (ay + t * ey)))
    return 0.0 if inside else best


@pytest.fixture(scope="module")
def unsupport() -> Puzzle:
    return load_puzzle("Unsupport")  # the noise alone solves most of its imagined worlds


def test_imagined_score_of_doing_nothing_is_zero_where_nothing_fails(unsupport, basic):
    for puzzle in (unsupport, basic):
        sim = MentalSimulator(puzzle, seed=2)
        failing = [s for s in range(8) if not sim.baseline(s).solved]
        assert failing
        for s in failing:
            assert imagined_score(puzzle, sim, None, s) == 0.0
            value = imagined_score(puzzle, sim, SOLVING, s)
            assert 0.0 <= value <= 1.0
    sim = MentalSimulator(basic, seed=2)
    assert imagined_score(basic, sim, SOLVING, 0) == score(basic, sim.run(SOLVING, seed=0),
                                                           d_0=goal_distance(basic,
                                                                             sim.baseline(0)))


@settings(max_examples=10, deadline=None)
@given(level=st.sampled_from(["Basic", "Unsupport", "Catapult", "Chaining", "Falling_A"]),
       seed=st.integers(0, 2**32 - 1), settle=st.booleans())
def test_compiled_and_pymunk_body_reads_give_the_same_rollouts(level, seed, settle):
    puzzle = load_puzzle(level)
    rule = SettleRule() if settle else None
    for action in [None, *puzzle.action_space.sample(3, np.random.default_rng(seed))]:
        runs = []
        for compiled in (True, False):
            with prefer_native(compiled, "body_reads"):
                runs.append(puzzle.run(action, settle=rule))
        a, b = runs
        assert _same_rollout(a, b) and a.names == b.names
        assert np.array_equal(a.velocities, b.velocities) and np.array_equal(a.boxes, b.boxes)
        assert np.array_equal(a.times, b.times)
