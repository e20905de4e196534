"""Pictures (render.py) and the ``puzzles`` command (cli.py)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from puzzles.cli import app
from puzzles.colors import to_rgba
from puzzles.families.vt.format import write_vt_level
from puzzles.families.vt.library import load_puzzle
from puzzles.render import draw_scene, draw_tools, render_puzzle, render_rollout, rollout_frames
from puzzles.spec import save_spec

runner = CliRunner()
SOLVING = ("obj1", 90.0, 400.0)  # Basic: solved at 7.1 s


@pytest.fixture(scope="module")
def basic():
    return load_puzzle("Basic")


@pytest.fixture(scope="module")
def solved_run(basic):
    r = basic.run(SOLVING)
    assert r.solved and math.isclose(r.time, 7.1, abs_tol=1e-6)
    return r


def pixel(img: Image.Image, x: float, y: float, scale: float = 1.0, height: float = 600):
    """Colour of the pixel showing world point (x, y)."""
    return img.convert("RGB").getpixel((int(x * scale), int((height - y) * scale)))


def test_colors():
    assert to_rgba("red") == (255, 0, 0, 255)
    assert to_rgba("green") == (0, 255, 0, 255)
    assert to_rgba("none") is None
    assert to_rgba((1, 2, 3)) == (1, 2, 3, 255)
    assert to_rgba((1, 2, 3, 100), 0.5) == (1, 2, 3, 50)


def test_scene_colours(basic):
    img = draw_scene(basic.spec, antialias=1)
    assert img.size == (600, 600)
    assert pixel(img, 100, 215) == (255, 0, 0)  # the red ball's centre
    assert pixel(img, 150, 100) == (0, 0, 0)  # the table, static black
    assert pixel(img, 500, 500) == (255, 255, 255)  # background
    inside = pixel(img, 352, 50)  # container inside: green, translucent
    assert inside[1] == 255 and inside[0] < 200 and inside[2] < 200
    assert pixel(img, 330, 50) == (0, 0, 0)  # container wall


def test_scale_and_poses(basic):
    img = draw_scene(basic, scale=0.5, antialias=2)
    assert img.size == (300, 300)
    moved = draw_scene(basic.spec, poses={"Ball": (450, 450, 0.3)}, antialias=1)
    assert pixel(moved, 450, 440) == (255, 0, 0)
    assert pixel(moved, 100, 225) == (255, 255, 255)  # no longer at its start


def test_tool_drawn_and_rotated(basic):
    img = draw_scene(basic.spec, tool=SOLVING, antialias=1)
    assert pixel(img, 70, 405) == (0, 0, 255)
    # obj3 is an 80 x 10 bar: rotated a quarter turn it covers (300, 330) instead of (330, 300)
    flat = draw_scene(basic.spec, tool=("obj3", 300, 300), antialias=1)
    turned = draw_scene(basic.spec, tool=("obj3", 300, 300, math.pi / 2), antialias=1)
    assert pixel(flat, 330, 300) == (0, 0, 255) and pixel(flat, 300, 330) == (255, 255, 255)
    assert pixel(turned, 300, 330) == (0, 0, 255) and pixel(turned, 330, 300) == (255, 255, 255)


def test_zones_drawn():
    spec = load_puzzle("Chaining").spec
    assert spec.zones
    img = np.asarray(draw_scene(spec, scale=0.5, antialias=1))
    grey = (img[..., 0] == img[..., 1]) & (img[..., 1] == img[..., 2])
    light = grey & (img[..., 0] > 200) & (img[..., 0] < 250)
    assert light.mean() > 0.05


def test_tool_panel(basic):
    panel = draw_tools(basic.spec, size=100, gap=5)
    assert panel.size == (100, 3 * 100 + 2 * 5)
    arr = np.asarray(panel)
    blue = (arr[..., 2] > 200) & (arr[..., 0] < 60) & (arr[..., 1] < 60)
    for i in range(3):
        assert blue[i * 105:i * 105 + 100].sum() > 50  # each box shows its tool


def test_render_puzzle_png(basic, tmp_path):
    out = tmp_path / "basic.png"
    img = render_puzzle(basic, out)
    assert out.exists() and img.height == 600 and img.width > 700
    with Image.open(out) as saved:
        assert saved.size == img.size and saved.format == "PNG"


def test_rollout_gif(basic, solved_run, tmp_path):
    path = render_rollout(basic, solved_run, tmp_path / "run.gif")
    with Image.open(path) as gif:
        assert gif.size == (300, 300)
        assert gif.n_frames == len(solved_run.times)
        first = np.asarray(gif.convert("RGB")).copy()
        gif.seek(gif.n_frames - 1)
        last = np.asarray(gif.convert("RGB"))
    assert (first != last).any(axis=-1).mean() > 0.005
    # the ball ends in the container: red there on the last frame, not on the first
    x, y = solved_run.track("Ball")[-1]
    assert tuple(last[int(300 - y / 2), int(x / 2)]) == (255, 0, 0)
    assert tuple(first[int(300 - y / 2), int(x / 2)]) != (255, 0, 0)
    assert path.stat().st_size < 3_000_000


def test_rollout_frames_every_and_illegal(basic, solved_run):
    frames = rollout_frames(basic, solved_run, every=10, label=False)
    assert len(frames) == len(range(0, len(solved_run.times), 10)) + 1  # the last is kept
    illegal = basic.run(("obj1", 90, 100))
    assert not illegal.legal
    (only,) = rollout_frames(basic, illegal, scale=1.0, label=False)
    assert pixel(only, 70, 105) == (0, 0, 255)  # the attempted tool is shown


# ---- CLI ----------------------------------------------------------------------------------
def test_cli_list():
    r = runner.invoke(app, ["list"])
    assert r.exit_code == 0, r.output
    assert "Basic" in r.output and "Unsupport" in r.output
    plain = runner.invoke(app, ["list", "--plain"])
    assert plain.output.split() == load_names()


def load_names():
    from puzzles.families.vt.library import list_puzzles

    return list_puzzles("original")


def test_cli_list_bad_set():
    r = runner.invoke(app, ["list", "--set", "bogus"])
    assert r.exit_code != 0 and "bogus" in r.output
    assert "Traceback" not in r.output


def test_cli_show(tmp_path):
    out = tmp_path / "basic.png"
    r = runner.invoke(app, ["show", "Basic", "-o", str(out)])
    assert r.exit_code == 0, r.output
    with Image.open(out) as img:
        assert img.height == 600


def test_cli_run_solved_with_gif(tmp_path):
    gif = tmp_path / "run.gif"
    r = runner.invoke(app, ["run", "Basic", "--tool", "obj1", "--at", "90", "400",
                            "--gif", str(gif)])
    assert r.exit_code == 0, r.output
    assert "solved at 7.1 s" in r.output
    assert gif.exists()


def test_cli_run_outcomes():
    r = runner.invoke(app, ["run", "Basic", "--tool", "obj1", "--at", "90", "100"])
    assert r.exit_code == 3 and "illegal placement: not simulated" in r.output
    r = runner.invoke(app, ["run", "Basic", "--tool", "obj3", "--at", "500", "500"])
    assert r.exit_code == 0 and "not solved (20.0 s)" in r.output


@pytest.mark.parametrize("args, bad", [
    (["run", "NoSuchLevel", "--tool", "obj1", "--at", "90", "400"], "NoSuchLevel"),
    (["run", "Basic", "--tool", "hammer", "--at", "90", "400"], "hammer"),
    (["run", "Basic", "--tool", "obj1", "--at", "nan", "400"], "nan"),
    (["run", "Basic", "--tool", "obj1"], "--at"),
    (["show", "NoSuchLevel"], "NoSuchLevel"),
    (["show", "/no/such/file.json"], "/no/such/file.json"),
])
def test_cli_errors(args, bad):
    r = runner.invoke(app, args)
    assert r.exit_code != 0
    assert bad in r.output
    assert "Traceback" not in r.output
    assert not isinstance(r.exception, Exception) or isinstance(r.exception, SystemExit)


def test_cli_files(basic, tmp_path):
    own, vt = tmp_path / "own.json", tmp_path / "vt_level.json"
    save_spec(basic.spec, own)
    write_vt_level(basic.spec, vt)
    assert isinstance(json.loads(vt.read_text())["world"]["objects"], dict)
    for path in (own, vt):
        r = runner.invoke(app, ["run", str(path), "--tool", "obj1", "--at", "90", "400"])
        assert r.exit_code == 0, r.output
        assert "solved at 7.1 s" in r.output
    bad = tmp_path / "bad.json"
    bad.write_text('{"name": "x"}')
    r = runner.invoke(app, ["show", str(bad)])
    assert r.exit_code != 0 and "bad.json" in r.output and "objects" in r.output
