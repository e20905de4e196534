"""The commands for the people who use them: level files and folders, one-line errors before any
work, image formats, GIFs with the tool panel, exit codes, versions, ``python -m``, progress."""

from __future__ import annotations

import io
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

import pik_kernel
import puzzles
from pik_kernel.bench import level_sources
from pik_kernel.bench.cli import app as bench_app
from puzzles.cli import EXIT_ILLEGAL
from puzzles.cli import app as puzzles_app
from puzzles.families.vt.format import write_vt_level
from puzzles.families.vt.library import load_puzzle_spec
from puzzles.spec import save_spec

runner = CliRunner()
SRC = str(Path(puzzles.__file__).parents[1])
SOLVING = ["--tool", "obj1", "--at", "90", "400"]  # Basic: solved at 7.1 s


def one_error_line(result) -> str:
    r"""The only line of a failed command's output, an ``Error:`` line."""
    assert result.exit_code == 1, result.output
    (line,) = result.output.strip().splitlines()
    assert line.startswith("Error: ")
    return line


@pytest.fixture
def level_folder(tmp_path):
    folder = tmp_path / "levels"
    folder.mkdir()
    save_spec(load_puzzle_spec("Gap").model_copy(update={"name": "MyGap"}), folder / "gap.json")
    write_vt_level(load_puzzle_spec("Basic"), folder / "VTBasic.json")
    return folder


# ---- levels from files and folders ---------------------------------------------------------
def test_bench_levels_from_a_folder(level_folder):
    gap, vt = str((level_folder / "gap.json").resolve()), str(level_folder / "VTBasic.json")
    assert level_sources(str(level_folder)) == {"VTBasic": str(Path(vt).resolve()),
                                                "MyGap": gap}
    assert list(level_sources(f"Basic,{level_folder}")) == ["Basic", "VTBasic", "MyGap"]


def test_bench_vt_runs_a_folder(level_folder, tmp_path):
    out = tmp_path / "r.jsonl"
    r = runner.invoke(bench_app, ["vt", "--agent", "random", "--runs", "1", "--jobs", "1",
                                  "--max-attempts", "1", "--levels", str(level_folder),
                                  "--out", str(out), "--no-progress", "--no-per-level"])
    assert r.exit_code == 0, r.output
    assert "2 runs in" in r.output and len(out.read_text().splitlines()) == 2


def test_bench_bad_folder_and_file_are_one_line(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    line = one_error_line(runner.invoke(bench_app, ["vt", "--agent", "random", "--levels",
                                                    str(empty)]))
    assert str(empty) in line and "without level files" in line
    bad = tmp_path / "bad.json"
    bad.write_text('{"world": {"objects": {}}, "tools": {}}')
    line = one_error_line(runner.invoke(bench_app, ["vt", "--agent", "random", "--levels",
                                                    str(bad)]))
    assert "read as the Virtual Tools format" in line and "world.gcond" in line


def test_puzzles_commands_read_either_format(level_folder, tmp_path):
    for name in ("gap.json", "VTBasic.json"):
        r = runner.invoke(puzzles_app, ["show", str(level_folder / name),
                                        "-o", str(tmp_path / "x.png")])
        assert r.exit_code == 0, r.output
    bad = tmp_path / "bad.json"
    bad.write_text('{"name": "x", "objects": []}')
    line = one_error_line(runner.invoke(puzzles_app, ["show", str(bad)]))
    assert "read as the project's format" in line


# ---- output files: checked before any work --------------------------------------------------
@pytest.fixture
def no_simulation(monkeypatch):
    r"""Fails the test if a puzzle is simulated or drawn."""
    from puzzles import render
    from puzzles.puzzle import Puzzle

    def forbidden(*args, **kwargs):
        raise AssertionError("worked before checking the output path")

    monkeypatch.setattr(Puzzle, "run", forbidden)
    monkeypatch.setattr(render, "render_puzzle", forbidden)


@pytest.mark.parametrize("args, says", [
    (["show", "Basic", "-o", "{tmp}/missing/x.png"], "no such folder"),
    (["show", "Basic", "-o", "{tmp}"], "is a folder"),
    (["show", "Basic", "-o", "{tmp}/x.bmpx"], "extension '.bmpx'"),
    (["run", "Basic", *SOLVING, "--gif", "{tmp}/missing/run.gif"], "no such folder"),
    (["run", "Basic", *SOLVING, "--gif", "{tmp}/run.png"], "name the file *.gif"),
    (["run", "Basic", *SOLVING, "--tool-panel"], "give --gif"),
])
def test_output_errors_come_first_in_one_line(no_simulation, tmp_path, args, says):
    args = [a.format(tmp=tmp_path) for a in args]
    line = one_error_line(runner.invoke(puzzles_app, args))
    assert says in line
    assert not list(tmp_path.glob("x.*")) and not list(tmp_path.glob("run.*"))


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc")
@pytest.mark.parametrize("args", [["show", "Basic", "-o", "/proc/x.png"],
                                  ["run", "Basic", *SOLVING, "--gif", "/proc/x.gif"]])
def test_a_folder_nobody_writes_in_is_refused(no_simulation, args):
    # /proc takes no new files even from root, for whom permission bits do not count
    line = one_error_line(runner.invoke(puzzles_app, args))
    assert f"{args[-1]}: cannot write it" in line


def test_unwritable_existing_file_is_refused(no_simulation, tmp_path):
    locked = tmp_path / "locked.png"
    locked.write_bytes(b"old")
    locked.chmod(0o444)
    try:
        with open(locked, "ab"):
            pytest.skip("this user writes read-only files (root)")
    except PermissionError:
        pass
    line = one_error_line(runner.invoke(puzzles_app, ["show", "Basic", "-o", str(locked)]))
    assert "cannot write" in line and locked.read_bytes() == b"old"


@pytest.mark.parametrize("suffix, fmt", [(".jpg", "JPEG"), (".jpeg", "JPEG"), (".png", "PNG"),
                                         (".webp", "WEBP"), (".bmp", "BMP")])
def test_image_format_follows_the_extension(tmp_path, suffix, fmt):
    out = tmp_path / f"basic{suffix}"
    r = runner.invoke(puzzles_app, ["show", "Basic", "-o", str(out), "--scale", "0.25"])
    assert r.exit_code == 0, r.output
    with Image.open(out) as img:
        assert img.format == fmt


def test_existing_output_is_replaced(tmp_path):
    out = tmp_path / "basic.png"
    out.write_bytes(b"old")
    assert runner.invoke(puzzles_app, ["show", "Basic", "-o", str(out)]).exit_code == 0
    with Image.open(out) as img:
        assert img.format == "PNG"


def test_gif_with_tool_panel(tmp_path):
    plain, panel = tmp_path / "plain.gif", tmp_path / "panel.gif"
    for path, extra in ((plain, []), (panel, ["--tool-panel"])):
        r = runner.invoke(puzzles_app, ["run", "Basic", *SOLVING, "--gif", str(path), *extra])
        assert r.exit_code == 0 and "solved at 7.1 s" in r.output, r.output
    with Image.open(plain) as a, Image.open(panel) as b:
        assert a.size == (300, 300) and b.size[1] == 300 and b.size[0] > 380
        assert a.n_frames == b.n_frames
        right = np.asarray(b.convert("RGB").crop((310, 0, b.size[0], 300))).astype(int)
    blue = (right[..., 2] > 200) & (right[..., 0] < 60) & (right[..., 1] < 60)
    assert blue.sum() > 300  # the three tools, in blue


# ---- exit codes ------------------------------------------------------------------------------
def test_illegal_placement_exits_3(tmp_path):
    gif = tmp_path / "illegal.gif"
    r = runner.invoke(puzzles_app, ["run", "Basic", "--tool", "obj1", "--at", "90", "100",
                                    "--gif", str(gif)])
    assert r.exit_code == EXIT_ILLEGAL == 3
    assert "illegal placement: not simulated" in r.output and gif.exists()
    assert "3 an illegal placement" in runner.invoke(puzzles_app, ["run", "--help"]).output


def test_not_solved_still_exits_0():
    r = runner.invoke(puzzles_app, ["run", "Basic", "--tool", "obj3", "--at", "500", "500"])
    assert r.exit_code == 0 and "not solved" in r.output


# ---- versions and python -m -----------------------------------------------------------------
def test_versions():
    from importlib.metadata import version

    assert puzzles.__version__ == pik_kernel.__version__ == version("pik-kernel")
    assert runner.invoke(puzzles_app, ["--version"]).output == f"puzzles {puzzles.__version__}\n"
    assert runner.invoke(bench_app, ["--version"]).output == \
        f"pik-bench {pik_kernel.__version__}\n"


@pytest.mark.parametrize("module, program", [("puzzles", "puzzles"),
                                             ("pik_kernel", "pik-bench")])
def test_python_dash_m(module, program):
    env = {"PYTHONPATH": SRC, "PATH": "/usr/bin:/bin"}
    done = subprocess.run([sys.executable, "-m", module, "--version"], capture_output=True,
                          text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout == f"{program} {puzzles.__version__}\n"


# ---- progress from solve --------------------------------------------------------------------
def test_solve_reports_progress_and_changes_nothing(monkeypatch):
    from pik_kernel.agents.random_agent import RandomAgent
    from puzzles.families import get_family

    puzzle = get_family("vt").load_puzzle("Basic")
    quiet = RandomAgent().solve(puzzle, max_attempts=3, seed=4)
    seen = []
    stderr = io.StringIO()
    monkeypatch.setattr(sys, "stderr", stderr)
    loud = RandomAgent().solve(puzzle, max_attempts=3, seed=4, verbose=True,
                               progress=lambda n, attempt: seen.append((n, attempt)))
    assert [n for n, _ in seen] == list(range(1, len(loud.attempts) + 1))
    assert [a for _, a in seen] == loud.attempts
    strip = [(a.action, a.solved, a.score) for a in quiet.attempts]
    assert [(a.action, a.solved, a.score) for a in loud.attempts] == strip
    lines = stderr.getvalue().splitlines()
    assert len(lines) == len(loud.attempts)
    first = loud.attempts[0]
    assert lines[0].startswith(f"Basic attempt 1/3: {first.action.tool} at ({first.action.x:.1f}, ")
