"""The phyre family through the project's interfaces: tasks and splits, the ball action space
(against a restatement of PHYRE's ``SingleBallActionMapper``), ``puzzles.load_puzzle``, pictures
and the ``puzzles`` command. Fast: the shipped data, a few short rollouts."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image
from typer.testing import CliRunner

import puzzles
from puzzles.actions import Placement
from puzzles.cli import EXIT_ILLEGAL, EXIT_USAGE, app
from puzzles.colors import VT_COLORS
from puzzles.families import FAMILIES, UnknownPuzzleError, get_family
from puzzles.families.phyre import PHYRE_COLORS, BallAction, BallSpace
from puzzles.families.phyre.actions import _outline
from puzzles.families.phyre.tasks import split_tasks, task_ids, templates
from puzzles.render import draw_scene, palette_of, render_rollout

runner = CliRunner()
FAMILY = get_family("phyre")
DEV_SOLVED = ("00000:000", (0.847103, 0.607800, 0.498283))  # solved by the real PHYRE (dev.csv)
TASK_ID = re.compile(r"^000(0\d|1\d|2[0-4]):\d{3}$")


@pytest.fixture(scope="module")
def task0():
    return puzzles.load_puzzle(f"phyre:{DEV_SOLVED[0]}")


# ---- tasks and splits ------------------------------------------------------------------------
def test_all_2500_tasks_are_listed():
    ids = task_ids()
    assert len(ids) == len(set(ids)) == 2500
    assert all(TASK_ID.match(t) for t in ids)
    assert templates() == [f"{t:05d}" for t in range(25)]
    for template in templates():
        own = task_ids(template)
        assert len(own) == 100 and all(t.startswith(f"{template}:") for t in own)
    assert FAMILY.puzzle_names("all") == ids


@pytest.mark.parametrize("setup", ["cross", "within"])
@pytest.mark.parametrize("seed", [0, 9])
def test_splits_are_folds_of_the_tasks(setup, seed):
    known = set(task_ids())
    parts = {part: split_tasks(f"{setup}:{seed}:{part}") for part in ("test", "train", "dev")}
    for names in parts.values():
        assert names and set(names) <= known and len(set(names)) == len(names)
    test, train, dev = (set(parts[p]) for p in ("test", "train", "dev"))
    assert not test & train and not test & dev and not train & dev
    assert test | train | dev == known
    template_sets = [{t.partition(":")[0] for t in s} for s in (test, train | dev)]
    if setup == "cross":  # unseen templates
        assert not template_sets[0] & template_sets[1]
    else:  # unseen tasks of seen templates
        assert template_sets[0] == template_sets[1] == set(templates())


def test_family_splits():
    assert FAMILY.test_split == "cross:0:test"
    assert FAMILY.puzzle_names() == split_tasks("cross:0:test")
    assert len(FAMILY.splits) == 61 and FAMILY.splits[-1] == "all"
    assert FAMILY.max_attempts == 100


@pytest.mark.parametrize("bad", ["bogus", "cross:0:val", "across:0:test", "cross:x:test",
                                 "cross:10:test", "test"])
def test_unknown_split_is_a_value_error_naming_the_forms(bad):
    with pytest.raises(ValueError, match=r"SETUP:K:PART|seeds are 0-9") as info:
        FAMILY.puzzle_names(bad)
    assert "\n" not in str(info.value)
    with pytest.raises(ValueError):
        split_tasks(bad)


# ---- loading and running ---------------------------------------------------------------------
@pytest.mark.parametrize("name", ["phyre:00007:008", "00007:008"])
def test_family_loads_both_forms(name):
    p = FAMILY.load_puzzle(name)
    assert p.name == "phyre:00007:008" and isinstance(p.action_space, BallSpace)
    assert p.physics == FAMILY.physics


def test_load_puzzle_forms():
    phyre = puzzles.load_puzzle("phyre:00007:008")
    assert phyre.name == "phyre:00007:008" and isinstance(phyre.action_space, BallSpace)
    assert puzzles.load_puzzle(phyre.name).spec == phyre.spec  # the name loads it again
    for name in ("vt:Basic", "Basic"):
        vt = puzzles.load_puzzle(name)
        assert vt.name == "Basic" and vt.tool_names == ["obj1", "obj2", "obj3"]
    assert {"vt", "phyre"} <= set(FAMILIES)


@pytest.mark.parametrize("name, says", [
    ("phyre:99999:000", "no PHYRE task"),
    ("phyre:Basic", "no PHYRE task"),
    ("vt:NoSuchLevel", "NoSuchLevel"),
    ("NoSuchLevel", "NoSuchLevel"),
    ("nofamily:Basic", "'nofamily' is no family"),
    ("00007:008", "did you mean 'phyre:00007:008'"),
])
def test_load_puzzle_errors_are_one_line_naming_the_families(name, says):
    with pytest.raises(UnknownPuzzleError) as info:
        puzzles.load_puzzle(name)
    message = str(info.value)
    assert says in message and "vt, phyre" in message and "\n" not in message
    assert isinstance(info.value, KeyError)
    with pytest.raises(TypeError):
        puzzles.load_puzzle(7)


def test_the_dev_solving_action_runs_legally(task0):
    task, action = DEV_SOLVED
    r = task0.run(action)  # a plain tuple
    assert r.legal and r.status in ("solved", "unsolved")
    assert r.names == [*task0.dynamic_objects(), "ball"] == ["green4", "blue5", "ball"]
    assert r.action == BallAction(*action)
    # PHYRE's placement: centre (216.0, 154.98) truncated, radius 16.95 rounded
    assert task0.action_space.placement(r.action)[1:] == (216.0, 154.0, 17.0)
    x, y = r.track("ball")[0]
    assert (x, y) == pytest.approx((216.0, 154.0), abs=1.0)
    assert r.times[-1] <= task0.max_time + 1e-9 and len(r.times) <= 1001


@pytest.mark.parametrize("template, k", [("00002", 5), ("00012", 3), ("00020", 50),
                                         ("00024", 99)])
def test_a_few_tasks_load_and_run(template, k):
    task = task_ids(template)[k]
    p = puzzles.load_puzzle(f"phyre:{task}")
    action = p.action_space.sample_legal(np.random.default_rng(k))
    r = p.run(action, record=False)
    assert r.legal and r.status in ("solved", "unsolved")
    assert p.run(None, record=False).legal  # the scene untouched
    assert p.spec.goal.kind == "touch" and set(p.targets()) <= {o.name for o in p.spec.objects}


# ---- the action space ------------------------------------------------------------------------
def phyre_ball(action) -> tuple[bool, tuple[int, int, int] | None]:
    r"""PHYRE's ``SingleBallActionMapper.action_to_user_input`` (phyre 0.2.2) restated: whether
    the action is valid before the occlusion test, and the quantized ball ``(x, y, radius)``."""
    if not all(0 <= v <= 1 for v in action):
        return False, None
    x, y, r = action
    x, y, radius = x * (256 - 1 - 0) + 0, y * (256 - 1 - 0) + 0, r * (32 - 2) + 2
    if not (radius <= x <= 256 - radius and radius <= y <= 256 - radius):
        return False, None
    return True, (int(x), int(y), round(radius))


def test_the_space_is_the_unit_cube(task0):
    space = task0.action_space
    assert (space.dim, space.cat_dims, space.cube_dim, space.categories) == (3, [], 3, [None])
    assert space.lower.tolist() == [0, 0, 0] and space.upper.tolist() == [1, 1, 1]
    assert space.bounds().tolist() == [[0, 0, 0], [1, 1, 1]]
    assert space.inside(np.array([[0, 0, 0], [1, 1, 1], [0.5, 1.01, 0.5], [-0.01, 0.5, 0.5]])
                        ).tolist() == [True, True, False, False]
    assert space.check((0.5, 0.5, 0.5)) == space.check([0.5, 0.5, 0.5]) == \
        space.check(np.array([0.5, 0.5, 0.5])) == space.check({"x": 0.5, "y": 0.5, "r": 0.5})
    assert space.from_record(space.to_record(BallAction(0.1, 0.2, 0.3))) == \
        BallAction(0.1, 0.2, 0.3)


@pytest.mark.parametrize("bad", [(0.5, 0.5), (0.5, 0.5, 0.5, 0.5), ("0.5", 0.5, 0.5),
                                 (0.5, math.nan, 0.5), (0.5, 0.5, math.inf), "0.5,0.5,0.5",
                                 (True, 0.5, 0.5), {"x": 0.5, "y": 0.5}])
def test_check_rejects_what_is_no_ball(task0, bad):
    with pytest.raises(puzzles.ActionError):
        task0.action_space.check(bad)


@pytest.mark.parametrize("action, ok", [
    ((0.5, 0.5, 0.5), True),
    ((0.0, 0.0, 0.0), False),  # pixel (0, 0), radius 2: the ball leaves the scene
    ((1.0, 1.0, 0.0), False),  # pixel (255, 255)
    ((1.01, 0.5, 0.0), False), ((0.5, -0.01, 0.0), False), ((0.5, 0.5, 1.01), False),
    ((1 / 255, 0.5, 0.0), False), ((2 / 255 + 1e-9, 0.5, 0.0), True),  # radius 2 px
    ((0.5, 254 / 255 - 1e-9, 0.0), True), ((0.5, 254.5 / 255, 0.0), False),
    ((32.001 / 255, 0.5, 1.0), True), ((31.9 / 255, 0.5, 1.0), False),  # radius 32 px
])
def test_admits_is_phyres_validity(task0, action, ok):
    space = task0.action_space
    a = space.check(action)
    assert space.admits(a) is ok is phyre_ball(action)[0]
    if not ok:
        assert not task0.is_legal(a) and not task0.legal_mask([a])[0]
        assert task0.run(a).status == "illegal"


@pytest.mark.parametrize("action, ball", [
    ((0.5, 0.9, 0.25), (127, 229, 10)),  # 127.5, 229.5 truncated; 9.5 rounds to 10
    ((0.5, 0.5, 0.75), (127, 127, 24)),  # 24.5 rounds to even, as Python's round
    ((0.5, 0.5, 0.5), (127, 127, 17)),
    ((0.2, 0.3, 0.0), (51, 76, 2)),      # 76.5 truncated
])
def test_placement_truncates_the_centre_and_rounds_the_radius(task0, action, ball):
    p = task0.action_space.placement(task0.action_space.check(action))
    assert isinstance(p, Placement) and p.radius is not None
    assert (p.x, p.y, p.radius) == ball == phyre_ball(action)[1]
    assert len(p.parts) == 1 and len(p.parts[0]) == 16  # the outline for polygon readers
    assert max(math.hypot(*v) for v in p.parts[0]) == pytest.approx(p.radius)


unit = st.floats(0.0, 1.0, allow_nan=False)
near_unit = st.floats(-0.05, 1.05, allow_nan=False)


@st.composite
def pixel_balls(draw):
    r"""Actions whose balls land on whole pixels, radius ``R`` and centre ``(X, Y)`` (so that
    balls resting exactly on a floor or a wall come up)."""
    radius = draw(st.integers(2, 32))
    x, y = draw(st.integers(0, 255)), draw(st.integers(0, 255))
    return ((x + 0.5) / 255, (y + 0.5) / 255, (radius - 2) / 30)


actions = st.one_of(st.tuples(near_unit, near_unit, near_unit), pixel_balls())


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(U=st.lists(st.tuples(unit, unit, unit), min_size=1, max_size=8))
def test_unit_round_trip(task0, U):
    space = task0.action_space
    U = np.array(U, dtype=float)
    actions = space.from_unit(U)
    assert all(isinstance(a, BallAction) for a in actions)
    assert np.array_equal(space.to_unit(actions), U)
    assert np.array_equal(space.to_unit(space.from_cube(U)), U)
    assert space.from_unit(space.to_unit(actions)) == actions


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(action=actions)
def test_admits_and_placement_agree_with_phyre(task0, action):
    space = task0.action_space
    a = space.check(action)
    valid, ball = phyre_ball(action)
    assert space.admits(a) is valid
    if valid:
        p = space.placement(a)
        assert (p.x, p.y, p.radius) == ball


LEGALITY_TASKS = ("00000:000", "00007:008", "00012:009", "00020:050")


@pytest.fixture(scope="module")
def legality_tasks():
    return [puzzles.load_puzzle(f"phyre:{t}") for t in LEGALITY_TASKS]


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(which=st.integers(0, len(LEGALITY_TASKS) - 1),
       batch=st.lists(actions, min_size=1, max_size=6))
def test_legal_mask_agrees_with_is_legal(legality_tasks, which, batch):
    p = legality_tasks[which]
    mask = p.action_space.legal_mask(batch)
    exact = [p.action_space.is_legal(a) for a in batch]
    assert mask.tolist() == exact, [(a, m, e) for a, m, e in zip(batch, mask, exact,
                                                                 strict=True) if m != e]


# ---- pictures --------------------------------------------------------------------------------
def test_palettes():
    assert palette_of(FAMILY.load_puzzle("00007:008")) is PHYRE_COLORS
    assert palette_of(puzzles.load_puzzle("Basic")) is VT_COLORS
    assert set(PHYRE_COLORS) >= {"white", "red", "green", "blue", "purple", "gray", "black"}


def test_a_disc_placement_is_a_red_circle(task0):
    scale, x, y, radius = 4.0, 128.0, 180.0, 30.0
    disc = Placement(_outline(30), x, y, radius)
    img = draw_scene(task0, tool=disc, scale=scale, antialias=1).convert("RGB")

    def at(angle: float, distance: float):
        px = x + distance * math.cos(angle)
        py = y + distance * math.sin(angle)
        return img.getpixel((int(px * scale), int((256 - py) * scale)))

    red = PHYRE_COLORS["red"]
    assert at(math.pi / 2, 0.5 * radius) == red  # (angle 0 has the rotation marker)
    # between two outline vertices, inside the circle but outside its inscribed 16-gon
    assert at(math.pi / 16, 0.995 * radius) == red
    assert at(math.pi / 16, 1.02 * radius) == (255, 255, 255)
    polygon = draw_scene(task0, tool=disc._replace(radius=None), scale=scale,
                         antialias=1).convert("RGB")
    assert polygon.getpixel((int((x + 0.995 * radius * math.cos(math.pi / 16)) * scale),
                             int((256 - y - 0.995 * radius * math.sin(math.pi / 16)) * scale))
                            ) == (255, 255, 255)  # a body of parts: its polygon, in blue
    assert polygon.getpixel((int(x * scale), int((256 - y) * scale))) == PHYRE_COLORS["blue"]


def test_scene_colours_are_phyres():
    p = puzzles.load_puzzle("phyre:00000:000")  # green4 at (89.6, 58.7), blue5 at (192, 66.7)
    img = draw_scene(p, scale=1.0, antialias=1)
    assert img.size == (256, 256)
    assert img.getpixel((89, 256 - 59)) == PHYRE_COLORS["green"]
    assert img.getpixel((192, 256 - 67)) == PHYRE_COLORS["blue"]
    arr = np.asarray(img)
    assert (arr[:, 0] == 255).all() and (arr[0] == 255).all()  # walls outside: no edge lines


def test_rollout_gif(task0, tmp_path):
    r = task0.run(DEV_SOLVED[1])
    path = render_rollout(task0, r, tmp_path / "run.gif")
    with Image.open(path) as gif:
        assert gif.size == (300, 300)  # 256 px at 300 / 256
        kept = list(range(0, len(r.times), 6))  # ten frames per clock second of 60 steps
        assert gif.n_frames == len(kept) + (kept[-1] != len(r.times) - 1)
        first = np.asarray(gif.convert("RGB")).astype(int)
    s = 300 / 256
    x, y = r.track("ball")[0]
    centre = first[int((256 - y) * s), int(x * s)]
    assert np.abs(centre - PHYRE_COLORS["red"]).max() < 30  # the ball, red


# ---- the command -----------------------------------------------------------------------------
def test_cli_list_template():
    r = runner.invoke(app, ["list", "--family", "phyre", "--template", "7"])
    assert r.exit_code == 0, r.output
    assert "phyre:00007:008" in r.output and "template" in r.output and "(100)" in r.output
    assert "touch green4 - purple5" in r.output and "tools" not in r.output


def test_cli_list_split_plain():
    r = runner.invoke(app, ["list", "-f", "phyre", "--split", "cross:0:test", "--plain"])
    assert r.exit_code == 0, r.output
    assert r.output.split() == [f"phyre:{t}" for t in split_tasks("cross:0:test")]
    both = runner.invoke(app, ["list", "-f", "phyre", "--split", "cross:0:test", "--template",
                               "00003", "--plain"])
    assert both.output.split() == [f"phyre:{t}" for t in split_tasks("cross:0:test")
                                   if t.startswith("00003:")]


@pytest.mark.parametrize("args, says", [
    (["list", "-f", "phyre", "--split", "bogus"], "SETUP:K:PART"),
    (["list", "-f", "phyre", "--template", "99"], "no template '00099'"),
    (["list", "-f", "phyre", "--set", "original"], "--split"),
    (["list", "-f", "nope"], "families are: vt, phyre"),
    (["show", "phyre:99999:000"], "no PHYRE task"),
    (["run", "nofamily:x"], "is no family"),
])
def test_cli_errors_are_one_line(args, says):
    r = runner.invoke(app, args)
    assert r.exit_code == 1, r.output
    (line,) = r.output.strip().splitlines()
    assert line.startswith("Error: ") and says in line


def test_cli_show(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["show", "phyre:00007:008"])
    assert r.exit_code == 0, r.output
    with Image.open(tmp_path / "phyre_00007_008.png") as img:  # ':' makes no file name
        assert img.size == (600, 600)
    out = tmp_path / "ball.png"
    r = runner.invoke(app, ["show", "phyre:00000:000", "-o", str(out), "--scale", "1",
                            "--action", "0.5,0.5,0.5"])
    assert r.exit_code == 0, r.output
    with Image.open(out) as img:
        assert img.size == (256, 256)
        assert np.abs(np.array(img.convert("RGB").getpixel((127, 256 - 127)))
                      - PHYRE_COLORS["red"]).max() < 30


def test_cli_run_with_gif(tmp_path):
    task, (x, y, r_) = DEV_SOLVED
    gif = tmp_path / "run.gif"
    r = runner.invoke(app, ["run", f"phyre:{task}", "--action", f"{x},{y},{r_}",
                            "--gif", str(gif)])
    assert r.exit_code == 0, r.output
    assert re.search(r"(solved at|not solved \()\d+\.\d s", r.output) and gif.exists()
    spaced = runner.invoke(app, ["run", f"phyre:{task}", "-a", f"{x} {y} {r_}", "--max-time",
                                 "1"])
    assert spaced.exit_code == 0 and "(1.0 s)" in spaced.output, spaced.output


def test_cli_run_illegal_exits_3():
    for action in ("0.01,0.5,0.5", "1.5,0.5,0.5", "-0.1,0.5,0.5"):
        r = runner.invoke(app, ["run", "phyre:00000:000", "--action", action])
        assert r.exit_code == EXIT_ILLEGAL, (action, r.output)
        assert "illegal placement: not simulated" in r.output


@pytest.mark.parametrize("args, says", [
    (["--action", "0.5,0.5"], "X,Y,R"),
    (["--action", "a,b,c"], "X,Y,R"),
    (["--action", "0.5,nan,0.5"], "'nan' is not a finite number"),
    (["--action", ""], "no values"),
    (["--action", "0.5,0.5,0.5", "--tool", "obj1"], "not both"),
])
def test_cli_bad_actions_are_usage_errors(args, says):
    r = runner.invoke(app, ["run", "phyre:00000:000", *args])
    assert r.exit_code == EXIT_USAGE == 2, r.output
    (line,) = r.output.strip().splitlines()
    assert line.startswith("Error: ") and says in line


def test_cli_tools_on_a_ball_task_say_how_to_act(tmp_path):
    r = runner.invoke(app, ["run", "phyre:00000:000", "--tool", "obj1", "--at", "90", "400"])
    assert r.exit_code == 1 and "--action X,Y,R" in r.output, r.output
    r = runner.invoke(app, ["run", "phyre:00000:000", "--gif", str(tmp_path / "x.gif"),
                            "--tool-panel"])
    assert r.exit_code == 1 and "no tools" in r.output, r.output


def test_cli_action_works_for_tools_too():
    r = runner.invoke(app, ["run", "vt:Basic", "--action", "obj1,90,400"])
    assert r.exit_code == 0 and "solved at 7.1 s" in r.output, r.output


# ---- Gymnasium -------------------------------------------------------------------------------
def test_gym_env_of_a_task():
    from puzzles.gym import PuzzleEnv

    env = PuzzleEnv("00000:000", family="phyre", obs_type="image", image_scale=0.5)
    obs, info = env.reset(seed=0)
    assert obs.shape == (128, 128, 3) and info["max_attempts"] == 100
    obs, reward, terminated, truncated, info = env.step((0, np.array(DEV_SOLVED[1])))
    assert info["legal"] and info["action"] == BallAction(*DEV_SOLVED[1])
    assert 0.0 <= reward <= 1.0 and terminated == (info["status"] == "solved")
    _, reward, _, _, info = env.step((0, np.array([0.0, 0.5, 0.5])))
    assert not info["legal"] and reward == 0.0 and info["attempts"] == 1
