r"""The ``puzzles`` command: list, draw and run Virtual Tools puzzles.

Examples::

    puzzles list [--set original|variations]
    puzzles show Basic -o basic.png
    puzzles run Basic --tool obj1 --at 90 400 [--gif run.gif]

Wherever a puzzle name is expected, a path to a puzzle JSON file also works: the project's
format, or a Virtual Tools level file (recognised by a top-level ``world`` whose ``objects`` is
a dictionary). A project-format file without a ``physics`` section runs under Virtual Tools'
(:data:`~puzzles.families.vt.physics.VT_PHYSICS`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from puzzles.actions import ActionError
from puzzles.puzzle import Puzzle
from puzzles.rollout import SOLVED
from puzzles.spec import ANY, PuzzleFormatError, PuzzleSpec, parse_spec, read_json

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="List, draw and run Virtual Tools puzzles.")
_err = Console(stderr=True, highlight=False, soft_wrap=True)


class CliError(Exception):
    """A user error reported as one line and exit code 1."""


def _fail(message: str) -> typer.Exit:
    _err.print(f"Error: {message}", markup=False)
    return typer.Exit(code=1)


def load_any(name_or_path: str) -> PuzzleSpec:
    r"""A puzzle spec from a library name or a JSON file (project or Virtual Tools format).

    Raises:
        CliError: no such puzzle or file, or the file is not a valid puzzle.
    """
    from puzzles.families.vt.library import load_puzzle_spec

    path = Path(name_or_path)
    if path.suffix.lower() == ".json" or path.is_file():
        try:
            data = read_json(path)
            world = data.get("world") if isinstance(data, dict) else None
            if isinstance(world, dict) and isinstance(world.get("objects"), dict):
                from puzzles.families.vt.format import from_vt_dict

                return from_vt_dict(data, path.stem, source=str(path))
            spec = parse_spec(data, source=str(path))
        except PuzzleFormatError as err:
            first, *rest = str(err).splitlines()
            raise CliError(" ".join([first, "; ".join(r.strip() for r in rest)]).strip()) from None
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


@app.command()
def show(
    puzzle: Annotated[str, typer.Argument(help="Library name or puzzle JSON file.")],
    output: Annotated[Path | None,
                      typer.Option("--output", "-o", help="PNG file to write.")] = None,
    scale: Annotated[float, typer.Option(help="Pixels per world unit.")] = 1.0,
) -> None:
    """Draw a puzzle with its tools to a PNG file."""
    from puzzles.render import render_puzzle

    spec = _load_or_fail(puzzle)
    _require_positive("--scale", scale)
    out = output or Path(f"{spec.name}.png")
    img = render_puzzle(spec, out, scale=scale)
    typer.echo(f"wrote {out} ({img.width} x {img.height})")


@app.command()
def run(
    puzzle: Annotated[str, typer.Argument(help="Library name or puzzle JSON file.")],
    tool: Annotated[str | None, typer.Option("--tool", "-t", help="Tool name.")] = None,
    at: Annotated[tuple[float, float] | None,
                  typer.Option("--at", help="Placement point X Y (pixels, y up).")] = None,
    gif: Annotated[Path | None, typer.Option("--gif", help="Write an animated GIF.")] = None,
    max_time: Annotated[float | None, typer.Option(
        help="Time limit, seconds (default: the puzzle's).")] = None,
) -> None:
    """Place a tool and run the puzzle; without --tool, run the scene untouched."""
    spec = _load_or_fail(puzzle)
    if max_time is not None:
        _require_positive("--max-time", max_time)
    p = Puzzle(spec, max_time=max_time)
    action = None
    if tool is not None or at is not None:
        if tool is None or at is None:
            raise _fail("give both --tool NAME and --at X Y")
        x, y = at
        if not (math.isfinite(x) and math.isfinite(y)):
            raise _fail(f"--at must be finite numbers, got {x:g} {y:g}")
        try:
            action = p.check_action((tool, x, y))
        except ActionError as err:
            raise _fail(str(err)) from None
    rollout = p.run(action, record=gif is not None)
    if not rollout.legal:
        typer.echo("illegal placement: not simulated")
    elif rollout.status == SOLVED:
        typer.echo(f"solved at {rollout.time:.1f} s")
    else:
        typer.echo(f"not solved ({rollout.time:.1f} s)")
    if gif is not None:
        from puzzles.render import render_rollout

        render_rollout(p, rollout, gif)
        typer.echo(f"wrote {gif}")


if __name__ == "__main__":  # pragma: no cover
    app()
