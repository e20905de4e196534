"""The commands for the people who use them: level files and folders, one-line errors before any
work (output paths of every command), image formats, GIFs with the tool panel, exit codes and
the reason of an illegal placement, versions, ``python -m``, progress, warnings, interrupt and
resume, did-you-mean, help at 80 columns."""

from __future__ import annotations

import io
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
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
from puzzles.paths import OutputPathError, check_output_file, check_output_folder
from puzzles.spec import save_spec
from puzzles.suggest import close_names, did_you_mean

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
    (["show", "Basic", "-o", "{tmp}/a_file/x.png"], "a_file is a file, not a folder"),
    (["show", "Basic", "-o", "{tmp}"], "is a folder"),
    (["show", "Basic", "-o", "{tmp}/x.bmpx"], "extension '.bmpx'"),
    (["run", "Basic", *SOLVING, "--gif", "{tmp}/a_file/deeper/run.gif"], "a_file is a file"),
    (["run", "Basic", *SOLVING, "--gif", "{tmp}/run.png"], "name the file *.gif"),
    (["run", "Basic", *SOLVING, "--tool-panel"], "give --gif"),
])
def test_output_errors_come_first_in_one_line(no_simulation, tmp_path, args, says):
    (tmp_path / "a_file").write_text("not a folder")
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
    assert f"{args[-1]}: cannot write in /proc" in line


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


# ---- output paths: one checker, every output option of both commands ------------------------
def test_output_file_checks(tmp_path):
    (tmp_path / "a_file").write_text("x")
    assert check_output_file(tmp_path / "new" / "deeper" / "x.png") == \
        tmp_path / "new" / "deeper" / "x.png"
    assert not (tmp_path / "new").exists()  # checked, not made: the writer makes it
    with pytest.raises(OutputPathError, match=r"^--out .*: is a folder, not a file$"):
        check_output_file(tmp_path, "--out")
    with pytest.raises(OutputPathError, match="a_file is a file, not a folder"):
        check_output_file(tmp_path / "a_file" / "sub" / "x.png")
    existing = tmp_path / "a_file"
    check_output_file(existing)
    assert existing.read_text() == "x" and sorted(p.name for p in tmp_path.iterdir()) == \
        ["a_file"]  # the write probes leave nothing behind


def test_output_folder_checks(tmp_path):
    (tmp_path / "a_file").write_text("x")
    check_output_folder(tmp_path)
    check_output_folder(tmp_path / "new" / "deeper")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]
    with pytest.raises(OutputPathError, match=r"^--plots .*a_file: is a file, not a folder$"):
        check_output_folder(tmp_path / "a_file", "--plots")
    with pytest.raises(OutputPathError, match="a_file is a file, not a folder"):
        check_output_folder(tmp_path / "a_file" / "plots")


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc")
def test_output_paths_where_nothing_can_be_written():
    for check in (check_output_file, check_output_folder):
        with pytest.raises(OutputPathError, match=r"cannot write in /proc \(it takes no new"):
            check(Path("/proc/new/x.png"))


def test_a_read_only_folder_is_refused(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        (locked / "probe").touch()
        pytest.skip("this user writes in read-only folders (root)")
    except PermissionError:
        pass
    with pytest.raises(OutputPathError, match="cannot write in .*locked.*Permission denied"):
        check_output_file(locked / "x.png")


# (app, command line before the path, the path's kind, a file name the option accepts)
OUTPUT_OPTIONS = [
    ("bench", ["vt", "--agent", "random", "--out"], "file", "r.jsonl"),
    ("bench", ["run", "--agent", "random", "--plots"], "folder", "plots"),
    ("bench", ["phyre", "--agent", "random", "--folds", "0", "--out"], "file", "r.jsonl"),
    ("bench", ["summary", "results.jsonl", "--markdown"], "file", "t.md"),
    ("bench", ["summary", "results.jsonl", "--plots"], "folder", "plots"),
    ("bench", ["train-dynamics", "--out"], "folder", "train"),
    ("bench", ["train-dynamics", "--cache"], "folder", "cache"),
    ("puzzles", ["show", "Basic", "--output"], "file", "x.png"),
    ("puzzles", ["run", "Basic", *SOLVING, "--gif"], "file", "x.gif"),
]
BAD_PATHS = {  # how a path goes wrong: (the path in tmp, what the error says)
    "wrong kind": (lambda tmp, kind, name: tmp / ("a_file" if kind == "folder" else name),
                   lambda kind: f"is a {'file' if kind == 'folder' else 'folder'}, not a "
                                f"{kind}"),
    "under a file": (lambda tmp, kind, name: tmp / "a_file" / name,
                     lambda kind: "a_file is a file, not a folder"),
    "not writable": (lambda tmp, kind, name: Path("/proc") / "new" / name,
                     lambda kind: "cannot write in /proc"),
}


@pytest.fixture
def no_work(monkeypatch, no_simulation):
    r"""Fails the test if any command starts its work (runs, training, reading results)."""
    from pik_kernel.bench import cli
    from pik_kernel.dynamics import train

    def forbidden(*args, **kwargs):
        raise AssertionError("worked before checking the output path")

    monkeypatch.setattr(cli, "run_benchmark", forbidden)
    monkeypatch.setattr(cli, "_load", forbidden)
    monkeypatch.setattr(train, "train_family", forbidden)


@pytest.mark.parametrize("how", list(BAD_PATHS))
@pytest.mark.parametrize("app_name, args, kind, name", OUTPUT_OPTIONS,
                         ids=[" ".join(o[1][:1] + o[1][-1:]) for o in OUTPUT_OPTIONS])
def test_every_output_option_is_checked_first(no_work, tmp_path, app_name, args, kind, name,
                                              how):
    if how == "not writable" and not Path("/proc/self").is_dir():
        pytest.skip("needs Linux's /proc")
    (tmp_path / "a_file").write_text("x")
    if kind == "file":
        (tmp_path / name).mkdir()  # an existing folder where the file is wanted
    where, says = BAD_PATHS[how]
    path = where(tmp_path, kind, name)
    app = bench_app if app_name == "bench" else puzzles_app
    line = one_error_line(runner.invoke(app, [*args, str(path)]))
    assert f"{args[-1]} {path}: " in line and says(kind) in line


def test_missing_folders_of_outputs_are_made(tmp_path):
    out = tmp_path / "new" / "results" / "r.jsonl"
    r = runner.invoke(bench_app, ["vt", "--agent", "random", "--levels", "Basic", "--runs", "1",
                                  "--jobs", "1", "--max-attempts", "1", "--out", str(out),
                                  "--no-progress", "--no-per-level"])
    assert r.exit_code == 0 and out.is_file(), r.output
    md = tmp_path / "tables" / "new" / "t.md"
    r = runner.invoke(bench_app, ["summary", str(out), "--markdown", str(md), "--no-per-level"])
    assert r.exit_code == 0 and md.is_file(), r.output
    image = tmp_path / "pictures" / "basic.png"
    r = runner.invoke(puzzles_app, ["show", "Basic", "-o", str(image), "--scale", "0.25"])
    assert r.exit_code == 0 and image.is_file(), r.output


def test_run_benchmark_checks_its_file(tmp_path):
    from pik_kernel.bench import run_benchmark
    from pik_kernel.bench.errors import BenchmarkError

    with pytest.raises(BenchmarkError, match="results file .*: is a folder, not a file"):
        run_benchmark("random", "Basic", 1, tmp_path, n_jobs=1, progress=False)
    assert list(tmp_path.iterdir()) == []


# ---- warnings: the dependencies' known noise silenced, the rest one line each -----------------
JIT_NOTICE = "`torch.jit.script` is deprecated. Please switch to `torch.compile` or `torch.export`."


def test_torch_jit_notice_is_silenced_and_nothing_else():
    code = (
        "import warnings, sys\n"
        "import pik_kernel.kernels, pik_kernel.agents.causal_pik\n"  # imports linear_operator
        "for category in (DeprecationWarning, FutureWarning):\n"
        f"    warnings.warn_explicit({JIT_NOTICE!r}, category, 'torch/jit/_script.py', 1491,\n"
        "                           module='torch.jit._script')\n"
        "warnings.warn_explicit('another notice', FutureWarning, 'torch/jit/_script.py', 7,\n"
        "                       module='torch.jit._script')\n"
        f"warnings.warn_explicit({JIT_NOTICE!r}, FutureWarning, 'mine.py', 1, module='mine')\n"
    )
    done = subprocess.run([sys.executable, "-W", "default", "-c", code], capture_output=True,
                          text=True, env={"PYTHONPATH": SRC, "PATH": "/usr/bin:/bin"},
                          timeout=300)
    assert done.returncode == 0, done.stderr
    notices = [line for line in done.stderr.splitlines() if "Warning:" in line]
    assert len(notices) == 2, done.stderr  # only the two that are not torch's jit notice
    assert "another notice" in notices[0] and notices[1].startswith("mine.py:1: FutureWarning")


def test_commands_print_warnings_as_one_line(monkeypatch):
    from pik_kernel.bench import cli

    def warns(name):
        import warnings

        warnings.warn(f"{name} is noisy", FutureWarning, stacklevel=2)
        return type(name, (), {})

    monkeypatch.setattr(cli, "agent_factory", warns)
    r = runner.invoke(bench_app, ["agents"])
    assert r.exit_code == 0, r.output
    lines = r.output.splitlines()
    assert "Warning: random is noisy" in lines
    assert not any("FutureWarning" in line or "warnings.warn" in line for line in lines)


# ---- interrupt and resume -------------------------------------------------------------------
@pytest.fixture
def ctrl_c_after(monkeypatch):
    r"""``ctrl_c_after(n)``: the runner's runs raise KeyboardInterrupt after the first ``n``."""
    from pik_kernel.bench import runner as bench_runner

    real = bench_runner.run_one

    def arm(n: int) -> None:
        done = []

        def run_one(task):
            if len(done) == n:
                raise KeyboardInterrupt
            done.append(task)
            return real(task)

        monkeypatch.setattr(bench_runner, "run_one", run_one)

    yield arm
    monkeypatch.setattr(bench_runner, "run_one", real)


def test_vt_says_interrupted_then_resuming(ctrl_c_after, monkeypatch, tmp_path):
    out = tmp_path / "r.jsonl"
    args = ["vt", "--agent", "random", "--levels", "Basic,Gap,Bridge", "--runs", "1", "--jobs",
            "1", "--max-attempts", "1", "--out", str(out), "--no-progress", "--no-per-level"]
    ctrl_c_after(1)
    r = runner.invoke(bench_app, args)
    assert r.exit_code == 130, r.output
    assert r.output.strip().splitlines()[-1] == \
        f"interrupted: 1 run saved in {out}; rerun the same command to resume"
    assert len(out.read_text().splitlines()) == 1
    monkeypatch.undo()
    r = runner.invoke(bench_app, args)
    assert r.exit_code == 0, r.output
    assert f"resuming: 1 of 3 runs already in {out}" in r.output.splitlines()
    assert "3 runs in" in r.output and len(out.read_text().splitlines()) == 3
    r = runner.invoke(bench_app, args)
    assert f"all 3 runs already in {out}: nothing to run" in r.output.splitlines()


def test_phyre_says_interrupted_then_resuming(ctrl_c_after, monkeypatch, tmp_path):
    out = tmp_path / "p.jsonl"
    args = ["phyre", "--agent", "random", "--folds", "0", "--tasks-per-template", "1",
            "--max-attempts", "1", "--jobs", "1", "--out", str(out), "--no-progress"]
    ctrl_c_after(2)
    r = runner.invoke(bench_app, args)
    assert r.exit_code == 130, r.output
    assert f"interrupted: 2 runs saved in {out}; rerun the same command to resume" in \
        r.output.splitlines()
    monkeypatch.undo()
    r = runner.invoke(bench_app, args)
    assert r.exit_code == 0, r.output
    (resumed,) = [line for line in r.output.splitlines() if line.startswith("resuming: ")]
    assert resumed.startswith("resuming: 2 of ") and resumed.endswith(f"runs already in {out}")


def test_run_benchmark_interrupted_is_a_keyboard_interrupt(ctrl_c_after, tmp_path):
    from pik_kernel.bench import run_benchmark
    from pik_kernel.bench.errors import BenchmarkInterrupted

    ctrl_c_after(1)
    with pytest.raises(KeyboardInterrupt) as stop:
        run_benchmark("random", "Basic,Gap", 1, tmp_path / "r.jsonl", max_attempts=1, n_jobs=1,
                      progress=False)
    assert isinstance(stop.value, BenchmarkInterrupted)
    assert (stop.value.saved, stop.value.total) == (1, 2)


# ---- did you mean ---------------------------------------------------------------------------
@pytest.mark.parametrize("app_name, args, says", [
    ("bench", ["vt", "--agent", "causal-pk"], "unknown agent 'causal-pk' (did you mean "
                                                "'causal-pik'"),
    ("bench", ["vt", "--agent", "random", "--levels", "Basc"],
     "unknown level 'Basc' (did you mean 'Basic'?)"),
    ("bench", ["vt", "--agent", "random", "--levels", "seesaw"], "(did you mean 'SeeSaw'?)"),
    ("bench", ["vt", "--agent", "random", "--family", "phyre", "--levels", "00007:8"],
     "unknown level '00007:8' (did you mean '00007:008'"),
    ("bench", ["vt", "--agent", "random", "--family", "phyr"],
     "unknown family 'phyr' (did you mean 'phyre'?); families are: vt, phyre"),
    ("bench", ["vt", "--agent", "causal-pik", "--config", '{"deliberation": {"num_topp": 3}}'],
     "num_topp (did you mean 'num_top'?) of CausalPIKAgent.deliberation (DeliberationConfig); "
     "fields are: act_on_imagined"),
    ("bench", ["vt", "--agent", "causal-pik", "--config", '{"num_topp": 3}'],
     "num_topp (did you mean 'deliberation.num_top'?)"),
    ("bench", ["vt", "--agent", "causal-pik", "--config", '{"deliberaton": {}}'],
     "deliberaton (did you mean 'deliberation'?)"),
    ("puzzles", ["show", "basc"], "(did you mean 'Basic'?)"),
    ("puzzles", ["show", "phyre:00007:8"], "(did you mean 'phyre:00007:008'"),
    ("puzzles", ["list", "--family", "phyr"], "unknown family 'phyr' (did you mean 'phyre'?)"),
])
def test_did_you_mean(app_name, args, says):
    app = bench_app if app_name == "bench" else puzzles_app
    line = one_error_line(runner.invoke(app, args))
    assert says in line


@settings(max_examples=60, deadline=None)
@given(st.lists(st.text(st.characters(codec="ascii", categories=["L", "N"]), min_size=1,
                        max_size=12), min_size=1, max_size=20, unique_by=str.casefold),
       st.data())
def test_a_name_that_exists_is_its_own_best_match(names, data):
    name = data.draw(st.sampled_from(names))
    assert close_names(name, names)[0] == name
    assert close_names(name.swapcase(), names)[0] == name  # case is ignored
    assert all(n in names for n in close_names(name + "x", names))


def test_nothing_close_suggests_nothing():
    assert did_you_mean("zzzzzz", ["Basic", "Gap"]) == ""
    assert did_you_mean("Gapp", ["Basic", "Gap"]) == " (did you mean 'Gap'?)"


# ---- illegal placements say why, folders that are not there ---------------------------------
@pytest.mark.parametrize("args, says", [
    (["run", "Basic", "--tool", "obj1", "--at", "900", "400"],
     "(900.0, 400.0) is outside the scene; the scene is 0 < x < 600, 0 < y < 600"),
    (["run", "Basic", "--tool", "obj1", "--at", "90", "100"],
     "the tool at (90.0, 100.0) overlaps Table"),
    (["run", "phyre:00000:000", "--action", "0.5,0.05,0.5"],
     "the ball of radius 17.0 at (127.0, 12.0) is not inside the scene"),
])
def test_illegal_placement_says_why(args, says):
    r = runner.invoke(puzzles_app, args)
    assert r.exit_code == EXIT_ILLEGAL, r.output
    assert r.output.strip() == f"illegal placement: not simulated ({says})" or \
        r.output.strip().startswith(f"illegal placement: not simulated ({says}")


def test_a_level_folder_that_is_not_there(tmp_path):
    for folder in ("nodir/", str(tmp_path / "nodir")):
        line = one_error_line(runner.invoke(bench_app, ["vt", "--agent", "random",
                                                        "--levels", folder]))
        assert line == f"Error: no such folder: {folder}"


# ---- help at 80 columns ---------------------------------------------------------------------
@pytest.mark.parametrize("command", ["run", "vt", "phyre", "phyre-summary", "train-dynamics",
                                     "summary", "agents"])
def test_help_fits_80_columns(command):
    r = runner.invoke(bench_app, [command, "--help"], env={"COLUMNS": "80"}, terminal_width=80)
    assert r.exit_code == 0, r.output
    lines = r.output.splitlines()
    assert all(len(line) <= 80 for line in lines), max(lines, key=len)
    assert "…" not in r.output
    if command in ("run", "vt", "phyre"):
        assert "(all: pik-bench agents)" in " ".join(r.output.split())
