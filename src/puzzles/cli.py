r"""The ``puzzles`` command: list, draw and run Virtual Tools puzzles.

Examples::

    puzzles list [--set original|variations]
    puzzles show Basic -o basic.png            # or basic.jpg, ...: the format of the extension
    puzzles run Basic --tool obj1 --at 90 400 [--gif run.gif [--tool-panel]]
    puzzles --version

Wherever a puzzle name is expected, a path to a level file also works, in either format (the
project's, or the Virtual Tools level-file format: :func:`puzzles.levels.load_level` tells them
apart). A project-format file without a ``physics`` section runs under Virtual Tools'
(:data:`~puzzles.families.vt.physics.VT_PHYSICS`).

Errors are one line on stderr. Exit codes: 0 done (for ``run``: simulated, solved or not), 1 an
error (unknown puzzle, bad file or option, an output file that cannot be written), 2 a malformed
command line, 3 (``run``) an illegal placement, not simulated.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from puzzles import __version__
from puzzles.actions import ActionError
from puzzles.levels import load_level
from puzzles.puzzle import Puzzle
from puzzles.rollout import SOLVED
from puzzles.spec import ANY, PuzzleFormatError, PuzzleSpec

EXIT_ERROR = 1
EXIT_ILLEGAL = 3  # click itself exits with 2 on a malformed command line

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="List, draw and run Virtual Tools puzzles.")
_err = Console(stderr=True, highlight=False, soft_wrap=True)


class CliError(Exception):
    """A user error reported as one line and exit code 1."""


def _fail(message: str) -> typer.Exit:
    _err.print(f"Error: {message}", markup=False)
    return typer.Exit(code=EXIT_ERROR)


def add_version_option(cli: typer.Typer, program: str, version: str) -> None:
    r"""Give ``cli`` a ``--version`` option that prints ``program version`` and exits."""

    def show_version(value: bool) -> None:
        if value:
            typer.echo(f"{program} {version}")
            raise typer.Exit()

    # a plain default, not Annotated: typer resolves annotations in this module's globals,
    # where the local show_version is not
    def options(version: bool = typer.Option(False, "--version", callback=show_version,
                                             is_eager=True,
                                             help="Print the version and exit.")) -> None:
        pass

    cli.callback()(options)


add_version_option(app, "puzzles", __version__)


def load_any(name_or_path: str) -> PuzzleSpec:
    r"""A puzzle spec from a library name or a level file of either format
    (:func:`~puzzles.levels.load_level`).

    Raises:
        CliError: no such puzzle or file, or the file is not a valid puzzle.
    """
    from puzzles.families.vt.library import load_puzzle_spec

    path = Path(name_or_path)
    if path.suffix.lower() == ".json" or path.is_file():
        try:
            spec = load_level(path)
        except PuzzleFormatError as err:
            raise CliError(str(err)) from None
        if spec.physics is None:
            from puzzles.families.vt.physics import VT_PHYSICS

            spec = spec.model_copy(update={"physics": VT_PHYSICS})
        return spec
    try:
        return load_puzzle_spec(name_or_path)
    except KeyError as err:
        raise CliError(err.args[0] if err.args else str(err)) from None


def _goal_text(spec: PuzzleSpec) -> str:
    g = spec.goal
    if g.kind == "touch":
        a, b = g.objects
        return f"touch {a} - {'any' if b == ANY else b} ({g.duration:g} s)"
    who = "any" if g.any_object else ", ".join(g.objects)
    return f"{who} in {g.goal} ({g.duration:g} s)"


@app.command("list")
def list_cmd(
    set_name: Annotated[str, typer.Option("--set", "-s",
                                          help="Puzzle set: original or variations.")] = "original",
    plain: Annotated[bool, typer.Option("--plain", help="Names only, one per line.")] = False,
) -> None:
    """List the puzzles of a set with their dynamic objects, goal and tools."""
    from puzzles.families.vt.library import list_puzzles, load_puzzle_spec

    try:
        names = list_puzzles(set_name)
    except ValueError as err:
        raise _fail(str(err)) from None
    if plain:
        for n in names:
            typer.echo(n)
        return
    table = Table(title=f"{set_name} puzzles ({len(names)})")
    for col in ("name", "dynamic", "goal", "tools"):
        table.add_column(col, no_wrap=col == "name")
    for n in names:
        spec = load_puzzle_spec(n)
        dyn = sum(1 for o in spec.objects if getattr(o, "dynamic", False))
        table.add_row(n, str(dyn), _goal_text(spec), ", ".join(spec.tool_names))
    Console(soft_wrap=False).print(table)


def _load_or_fail(puzzle: str) -> PuzzleSpec:
    try:
        return load_any(puzzle)
    except CliError as err:
        raise _fail(str(err)) from None


def _require_positive(option: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0):
        raise _fail(f"{option} must be a positive number, got {value}")


def _require_writable(option: str, path: Path) -> None:
    r"""Fail unless a file can be written at ``path``: checked before any work, so that a bad
    path costs no simulation."""
    if path.is_dir():
        raise _fail(f"{option} {path}: is a folder, not a file")
    if not path.parent.is_dir():
        raise _fail(f"{option} {path}: no such folder {path.parent}")
    existed = path.exists()
    try:
        with open(path, "ab"):  # appending nothing: an existing file is left as it was
            pass
    except OSError as err:
        raise _fail(f"{option} {path}: cannot write it ({err.strerror})") from None
    if not existed:
        path.unlink()  # so that a later failure leaves no empty file behind


def _require_image_path(option: str, path: Path, check: Callable[[Path], object]) -> None:
    try:
        check(path)
    except ValueError as err:
        raise _fail(f"{option} {err}") from None
    _require_writable(option, path)


def _gif_format(path: Path) -> None:
    if path.suffix.lower() not in ("", ".gif"):
        raise ValueError(f"{path}: the animation is a GIF; name the file *.gif")


@app.command()
def show(
    puzzle: Annotated[str, typer.Argument(help="Library name or level file (either format).")],
    output: Annotated[Path | None, typer.Option(
        "--output", "-o", help="Image file to write, in the format of its extension (.png, "
                               ".jpg, .gif, .bmp, .tiff, .webp; default NAME.png).")] = None,
    scale: Annotated[float, typer.Option(help="Pixels per world unit.")] = 1.0,
) -> None:
    r"""Draw a puzzle with its tools to an image file.

    Exit codes: 0 written, 1 an error (unknown puzzle, bad file, unwritable or unknown image
    type), 2 a malformed command line."""
    from puzzles.render import image_format, render_puzzle

    spec = _load_or_fail(puzzle)
    _require_positive("--scale", scale)
    out = output or Path(f"{spec.name}.png")
    _require_image_path("--output", out, image_format)
    img = render_puzzle(spec, out, scale=scale)
    typer.echo(f"wrote {out} ({img.width} x {img.height})")


def _checked_action(p: Puzzle, tool: str | None, at: tuple[float, float] | None):
    """The action of ``--tool`` and ``--at`` (``None`` for neither), or a one-line failure."""
    if tool is None and at is None:
        return None
    if tool is None or at is None:
        raise _fail("give both --tool NAME and --at X Y")
    x, y = at
    if not (math.isfinite(x) and math.isfinite(y)):
        raise _fail(f"--at must be finite numbers, got {x:g} {y:g}")
    try:
        return p.check_action((tool, x, y))
    except ActionError as err:
        raise _fail(str(err)) from None


@app.command()
def run(
    puzzle: Annotated[str, typer.Argument(help="Library name or level file (either format).")],
    tool: Annotated[str | None, typer.Option("--tool", "-t", help="Tool name.")] = None,
    at: Annotated[tuple[float, float] | None,
                  typer.Option("--at", help="Placement point X Y (pixels, y up).")] = None,
    gif: Annotated[Path | None, typer.Option(help="Write an animated GIF (*.gif).")] = None,
    tool_panel: Annotated[bool, typer.Option(
        "--tool-panel", help="Draw the tool panel beside the scene in the GIF.")] = False,
    max_time: Annotated[float | None, typer.Option(
        help="Time limit, seconds (default: the puzzle's).")] = None,
) -> None:
    r"""Place a tool and run the puzzle; without --tool, run the scene untouched.

    Exit codes: 0 simulated (solved or not), 1 an error (unknown puzzle or tool, bad file or
    option, unwritable GIF), 2 a malformed command line, 3 an illegal placement (not
    simulated; the GIF, if asked for, shows the attempted tool)."""
    spec = _load_or_fail(puzzle)
    if max_time is not None:
        _require_positive("--max-time", max_time)
    if gif is not None:
        _require_image_path("--gif", gif, _gif_format)
    elif tool_panel:
        raise _fail("--tool-panel draws in the GIF; give --gif FILE too")
    p = Puzzle(spec, max_time=max_time)
    action = _checked_action(p, tool, at)
    rollout = p.run(action, record=gif is not None)
    if not rollout.legal:
        typer.echo("illegal placement: not simulated")
    elif rollout.status == SOLVED:
        typer.echo(f"solved at {rollout.time:.1f} s")
    else:
        typer.echo(f"not solved ({rollout.time:.1f} s)")
    if gif is not None:
        from puzzles.render import render_rollout

        render_rollout(p, rollout, gif, tools=tool_panel)
        typer.echo(f"wrote {gif}")
    if not rollout.legal:
        raise typer.Exit(code=EXIT_ILLEGAL)


if __name__ == "__main__":  # pragma: no cover
    app()
