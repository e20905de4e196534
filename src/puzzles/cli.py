r"""The ``puzzles`` command: list, draw and run the puzzles of any family (Virtual Tools, PHYRE).

Examples::

    puzzles list [--set original|variations]
    puzzles list --family phyre [--split cross:0:test] [--template 00007] [--plain]
    puzzles show Basic -o basic.png            # or basic.jpg, ...: the format of the extension
    puzzles show phyre:00007:008               # writes phyre_00007_008.png
    puzzles run Basic --tool obj1 --at 90 400 [--gif run.gif [--tool-panel]]
    puzzles run phyre:00000:000 --action 0.85,0.61,0.50 --gif run.gif    # a PHYRE ball x,y,r
    puzzles --version

A puzzle name is what :func:`puzzles.load_puzzle` takes: ``FAMILY:NAME`` (``phyre:00007:008``,
``vt:Basic``) or a bare Virtual Tools name (``Basic``). A path to a level file also works, in
either format (the project's, or the Virtual Tools level-file format:
:func:`puzzles.levels.load_level` tells them apart); a level file is a tool-placement puzzle, and
a project-format file without a ``physics`` section runs under Virtual Tools'
(:data:`~puzzles.families.vt.physics.VT_PHYSICS`).

An action is ``--tool NAME --at X Y`` (a tool placement) or ``--action V1,V2,...``: the values of
one action of the puzzle's action space (a PHYRE ball ``X,Y,R`` in the unit cube; a tool
placement ``TOOL,X,Y``).

Errors are one line on stderr. Exit codes: 0 done (for ``run``: simulated, solved or not), 1 an
error (unknown puzzle, bad file or option, an output file that cannot be written), 2 a malformed
command line (an ``--action`` that is not an action of the puzzle too), 3 (``run``) an illegal
placement, not simulated (the line says why: outside the scene, overlapping an object, ...).

Output files (``-o``, ``--gif``) are checked before anything is simulated or drawn
(:mod:`puzzles.paths`): folders missing on the way are made; a folder given as the file, a path
under a file, or a folder that cannot be written is one line of error.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Annotated

import pymunk as pm
import typer
from rich.console import Console
from rich.table import Table

from puzzles import __version__
from puzzles.actions import ActionError, Placement, ToolPlacementSpace
from puzzles.families import (
    DEFAULT_FAMILY,
    Family,
    UnknownPuzzleError,
    get_family,
    load_puzzle,
    split_name,
)
from puzzles.geometry import translate
from puzzles.levels import load_level
from puzzles.paths import OutputPathError, check_output_file
from puzzles.puzzle import Puzzle
from puzzles.rollout import SOLVED
from puzzles.spec import ANY, MAX_COORDINATE, PuzzleFormatError, PuzzleSpec, within_bounds
from puzzles.suggest import close_names, suggestion

EXIT_ERROR = 1
EXIT_USAGE = 2  # as click exits on a malformed command line
EXIT_ILLEGAL = 3

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="List, draw and run the puzzles of any family (Virtual Tools, PHYRE).")
_err = Console(stderr=True, highlight=False, soft_wrap=True)


class CliError(Exception):
    """A user error reported as one line and exit code 1."""


def _fail(message: str, code: int = EXIT_ERROR) -> typer.Exit:
    _err.print(f"Error: {message}", markup=False)
    return typer.Exit(code=code)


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


def load_any_puzzle(name_or_path: str) -> Puzzle:
    r"""A puzzle from a name of any family (:func:`puzzles.load_puzzle`: ``phyre:00007:008``,
    ``Basic``) or a level file of either format (:func:`~puzzles.levels.load_level`; a tool
    placement puzzle, under Virtual Tools' physics if the file states none).

    Raises:
        CliError: no such puzzle or file, or the file is not a valid puzzle.
    """
    path = Path(name_or_path)
    if path.suffix.lower() == ".json" or path.is_file():
        try:
            spec = load_level(path)
        except PuzzleFormatError as err:
            raise CliError(str(err)) from None
        if spec.physics is None:
            spec = spec.model_copy(update={"physics": get_family(DEFAULT_FAMILY).physics})
        return Puzzle(spec)
    try:
        return load_puzzle(name_or_path)
    except UnknownPuzzleError as err:
        raise CliError(f"{err}{_puzzle_hint(name_or_path)}") from None


def _puzzle_names(family: Family) -> list[str]:
    r"""Every puzzle name of a family (its ``all`` split, else the union of its splits)."""
    if "all" in family.splits:
        return family.puzzle_names("all")
    return list(dict.fromkeys(n for split in family.splits for n in family.puzzle_names(split)))


def _puzzle_hint(name: str) -> str:
    r"""Did-you-mean for an unknown puzzle name, among the puzzles of the family it names (a
    bare name: Virtual Tools'), spelled as :func:`puzzles.load_puzzle` takes them."""
    family_name, bare = split_name(name)
    try:
        family = get_family(family_name)
    except ValueError:
        return ""
    return suggestion([_qualified(family, n) for n in close_names(bare, _puzzle_names(family))])


def load_any(name_or_path: str) -> PuzzleSpec:
    r"""The spec of :func:`load_any_puzzle`.

    Raises:
        CliError: no such puzzle or file, or the file is not a valid puzzle.
    """
    return load_any_puzzle(name_or_path).spec


def _goal_text(spec: PuzzleSpec) -> str:
    g = spec.goal
    if g.kind == "touch":
        a, b = g.objects
        return f"touch {a} - {'any' if b == ANY else b} ({g.duration:g} s)"
    who = "any" if g.any_object else ", ".join(g.objects)
    return f"{who} in {g.goal} ({g.duration:g} s)"


def _qualified(family: Family, name: str) -> str:
    r"""The name :func:`puzzles.load_puzzle` takes (bare where a bare name is this family's:
    Virtual Tools')."""
    if name.startswith(f"{family.name}:") or split_name(name) == (family.name, name):
        return name
    return f"{family.name}:{name}"


def _list_names(family: Family, set_name: str | None, split: str | None) -> tuple[str, list[str]]:
    r"""The title and the puzzle names of ``list``'s options (by default the family's first
    set, else its ``all`` split, else its test split)."""
    if set_name is not None and split is not None:
        raise _fail("give --set or --split, not both")
    if set_name is None and split is None and family.sets:
        set_name = next(iter(family.sets))
    if set_name is not None:
        if not family.sets:
            raise _fail(f"family {family.name!r} has no sets (--set); use --split (e.g. "
                        f"{family.test_split})")
        if set_name not in family.sets:
            raise _fail(f"unknown puzzle set {set_name!r}; sets are {tuple(family.sets)}")
        return f"{set_name} puzzles", family.puzzle_names(family.sets[set_name])
    if split is None:
        split = "all" if "all" in family.splits else family.test_split
    try:
        return f"{family.name} {split} puzzles", family.puzzle_names(split)
    except ValueError as err:
        raise _fail(str(err)) from None


def _template_filter(family: Family, template: str) -> str:
    r"""The template ``--template`` names (:meth:`Family.template_named
    <puzzles.families.base.Family.template_named>`), or a one-line failure."""
    try:
        return family.template_named(template)
    except ValueError as err:
        raise _fail(str(err)) from None


@app.command("list")
def list_cmd(
    family_name: Annotated[str, typer.Option(
        "--family", "-f", help="Family: vt (Virtual Tools) or phyre (PHYRE's BALL tier).")] = "vt",
    set_name: Annotated[str | None, typer.Option(
        "--set", "-s", help="Virtual Tools set: original (the default) or variations.")] = None,
    split: Annotated[str | None, typer.Option(
        help="A split of the family (vt: test, train; phyre: cross:K:test|train|dev, "
             "within:K:..., K in 0-9, or all; default: phyre all).")] = None,
    template: Annotated[str | None, typer.Option(
        help="Only the puzzles of one template (phyre: 00000-00024 or 7; vt: an original "
             "level and its variations).")] = None,
    plain: Annotated[bool, typer.Option("--plain", help="Names only, one per line.")] = False,
) -> None:
    """List the puzzles of a family, set or split with their dynamic objects, goal and tools."""
    try:
        family = get_family(family_name)
    except ValueError as err:
        raise _fail(str(err)) from None
    title, names = _list_names(family, set_name, split)
    if template is not None:
        template = _template_filter(family, template)
        names = [n for n in names if family.template_of(n) == template]
        title += f" of template {template}"
    if plain:
        for n in names:
            typer.echo(_qualified(family, n))
        return
    specs = [family.load_puzzle(n).spec for n in names]
    templated = family.template_column and bool(family.templates())
    tools = any(spec.tools for spec in specs) or not specs
    table = Table(title=f"{title} ({len(names)})")
    for col in ("name", "template" * templated, "dynamic", "goal", "tools" * tools):
        if col:
            table.add_column(col, no_wrap=col == "name")
    for n, spec in zip(names, specs, strict=True):
        dyn = sum(1 for o in spec.objects if getattr(o, "dynamic", False))
        row = [_qualified(family, n), *[family.template_of(n)] * templated, str(dyn),
               _goal_text(spec), *[", ".join(spec.tool_names)] * tools]
        table.add_row(*row)
    Console(soft_wrap=False).print(table)


def _load_or_fail(puzzle: str) -> Puzzle:
    try:
        return load_any_puzzle(puzzle)
    except CliError as err:
        raise _fail(str(err)) from None


def _require_positive(option: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0):
        raise _fail(f"{option} must be a positive number, got {value}")


def _require_writable(option: str, path: Path) -> None:
    r"""Fail unless a file can be written at ``path`` (:func:`~puzzles.paths.check_output_file`):
    checked before any work, so that a bad path costs no simulation."""
    try:
        check_output_file(path, option)
    except OutputPathError as err:
        raise _fail(str(err)) from None


def _make_folder_of(path: Path) -> None:
    r"""Make the folders missing on the way to an output file (checked by
    :func:`_require_writable`), just before it is written."""
    path.parent.mkdir(parents=True, exist_ok=True)


def _require_image_path(option: str, path: Path, check: Callable[[Path], object]) -> None:
    try:
        check(path)
    except ValueError as err:
        raise _fail(f"{option} {err}") from None
    _require_writable(option, path)


def _gif_format(path: Path) -> None:
    if path.suffix.lower() not in ("", ".gif"):
        raise ValueError(f"{path}: the animation is a GIF; name the file *.gif")


def _parsed_action(p: Puzzle, text: str):
    r"""The action of ``--action`` (:meth:`~puzzles.actions.ActionSpace.parse`), or a one-line
    usage failure (exit code 2) that says how the puzzle's actions are spelled."""
    try:
        return p.action_space.parse(text)
    except ActionError as err:
        raise _fail(f"--action {text!r}: {err}; {p.name} takes "
                    f"{p.action_space.describe()['form']}", EXIT_USAGE) from None


def _checked_action(p: Puzzle, tool: str | None, at: tuple[float, float] | None,
                    action: str | None = None):
    """The action of ``--action`` or of ``--tool`` and ``--at`` (``None`` for none), or a
    one-line failure."""
    if action is not None:
        if tool is not None or at is not None:
            raise _fail("give --action or --tool and --at, not both", EXIT_USAGE)
        return _parsed_action(p, action)
    if tool is None and at is None:
        return None
    if not isinstance(p.action_space, ToolPlacementSpace):
        raise _fail(f"{p.name} has no tools: give its action as --action "
                    f"{p.action_space.describe()['form']}")
    if tool is None or at is None:
        raise _fail("give both --tool NAME and --at X Y")
    x, y = at
    if not (math.isfinite(x) and math.isfinite(y)):
        raise _fail(f"--at must be finite numbers, got {x:g} {y:g}")
    try:
        return p.check_action((tool, x, y))
    except ActionError as err:
        raise _fail(str(err)) from None


def _illegal_reason(p: Puzzle, action) -> str:
    r"""Why :meth:`Puzzle.run` refused an action, in the terms of the placement rule: outside
    the action space's valid actions (a PHYRE ball not inside the scene), its point outside the
    scene, a disc's radius, or the objects the placed body would overlap."""
    space, rule, world = p.action_space, p.physics.placement, p.spec.world
    placed = space.placement(action)
    x, y, radius = placed.x, placed.y, placed.radius
    at = f"({x:.1f}, {y:.1f})"
    scene = f"the scene is 0 < x < {world.width:g}, 0 < y < {world.height:g}"
    if not space.admits(action):
        if radius is not None and not (radius <= x <= world.width - radius
                                       and radius <= y <= world.height - radius):
            return f"the ball of radius {radius:.1f} at {at} is not inside the scene; {scene}"
        return "outside the valid actions of its space"
    if not within_bounds(x, y) or (rule.inside_world and not world.contains(x, y)):
        return f"{at} is outside the scene; {scene}"
    if radius is not None and not (math.isfinite(radius) and 0 < radius < MAX_COORDINATE):
        return f"the radius {radius:g} is not a positive size"
    hits = _overlapped(p, placed)
    if hits:
        return f"{'the ball' if radius is not None else 'the tool'} at {at} overlaps " \
               f"{', '.join(hits)}"
    return f"the placement rule refuses it at {at}"


def _overlapped(p: Puzzle, placed: Placement) -> list[str]:
    r"""The objects a placement overlaps in the puzzle's fresh world, stepped once as the
    placement check steps it (sensors only if they block placements)."""
    rule = p.physics.placement
    sim = p.new_simulation()
    sim.space.step(rule.check_step)
    body = pm.Body(1, 1)
    if placed.radius is not None:
        body.position = (placed.x, placed.y)
        probes = [pm.Circle(body, max(placed.radius - rule.disc_overlap, 1e-9))]
    else:
        probes = [pm.Poly(body, [tuple(v) for v in translate(part, placed.x, placed.y)])
                  for part in placed.parts]
    found: dict[str, None] = {}
    for probe in probes:
        probe.sensor = True
        for hit in sim.space.shape_query(probe):
            shape = hit.shape
            if shape is not None and (rule.sensors_block or not shape.sensor):
                found.setdefault(str(getattr(shape, "name", "an object")), None)
    return list(found)


def _file_name(name: str) -> str:
    r"""A puzzle name as a file name: ``phyre:00007:008`` is ``phyre_00007_008``."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name)


SHOW_SIZE = 600
"""Pixels on the longer side of ``show``'s scene by default (Virtual Tools: 1 per unit)."""


@app.command()
def show(
    puzzle: Annotated[str, typer.Argument(
        help="Puzzle name (Basic, vt:Basic, phyre:00007:008) or level file (either format).")],
    output: Annotated[Path | None, typer.Option(
        "--output", "-o", help="Image file to write, in the format of its extension (.png, "
                               ".jpg, .gif, .bmp, .tiff, .webp; default NAME.png, ':' as '_').")
                      ] = None,
    scale: Annotated[float | None, typer.Option(
        help="Pixels per world unit (default: the scene 600 px on its longer side; Virtual "
             "Tools 1, PHYRE 2.34).")] = None,
    action: Annotated[str | None, typer.Option(
        help="Also draw what this action places, legal or not (phyre: X,Y,R; vt: TOOL,X,Y).")
                      ] = None,
) -> None:
    r"""Draw a puzzle (with its tools, if it has any) to an image file.

    Exit codes: 0 written, 1 an error (unknown puzzle, bad file, unwritable or unknown image
    type), 2 a malformed command line (or --action)."""
    from puzzles.render import image_format, render_puzzle

    p = _load_or_fail(puzzle)
    if scale is None:
        scale = SHOW_SIZE / max(p.width, p.height)
    _require_positive("--scale", scale)
    out = output or Path(f"{_file_name(p.name)}.png")
    _require_image_path("--output", out, image_format)
    placed = None if action is None else _parsed_action(p, action)
    _make_folder_of(out)
    img = render_puzzle(p, out, scale=scale, action=placed)
    typer.echo(f"wrote {out} ({img.width} x {img.height})")


@app.command()
def run(
    puzzle: Annotated[str, typer.Argument(
        help="Puzzle name (Basic, vt:Basic, phyre:00007:008) or level file (either format).")],
    tool: Annotated[str | None, typer.Option("--tool", "-t", help="Tool name.")] = None,
    at: Annotated[tuple[float, float] | None,
                  typer.Option("--at", help="Placement point X Y (pixels, y up).")] = None,
    action: Annotated[str | None, typer.Option(
        "--action", "-a", help="The action as comma-separated values: phyre X,Y,R (the ball, "
                               "unit values), vt TOOL,X,Y (as --tool and --at).")] = None,
    gif: Annotated[Path | None, typer.Option(help="Write an animated GIF (*.gif).")] = None,
    tool_panel: Annotated[bool, typer.Option(
        "--tool-panel", help="Draw the tool panel beside the scene in the GIF.")] = False,
    max_time: Annotated[float | None, typer.Option(
        help="Time limit, seconds (default: the puzzle's).")] = None,
) -> None:
    r"""Place a tool (or a PHYRE ball) and run the puzzle; with no action, run the scene
    untouched.

    Exit codes: 0 simulated (solved or not), 1 an error (unknown puzzle or tool, bad file or
    option, unwritable GIF), 2 a malformed command line (or an --action that is not one of
    the puzzle's actions), 3 an illegal placement (not simulated; the GIF, if asked for,
    shows the attempted tool)."""
    p = _load_or_fail(puzzle)
    if max_time is not None:
        _require_positive("--max-time", max_time)
    if gif is not None:
        _require_image_path("--gif", gif, _gif_format)
    elif tool_panel:
        raise _fail("--tool-panel draws in the GIF; give --gif FILE too")
    if tool_panel and not p.tool_names:
        raise _fail(f"{p.name} has no tools for --tool-panel to draw")
    if max_time is not None:
        try:
            p = p.with_time_limit(max_time)
        except ValueError as err:
            raise _fail(str(err)) from None
    chosen = _checked_action(p, tool, at, action)
    rollout = p.run(chosen, record=gif is not None)
    if not rollout.legal:
        typer.echo(f"illegal placement: not simulated ({_illegal_reason(p, rollout.action)})")
    elif rollout.status == SOLVED:
        typer.echo(f"solved at {rollout.time:.1f} s")
    else:
        typer.echo(f"not solved ({rollout.time:.1f} s)")
    if gif is not None:
        from puzzles.render import render_rollout

        _make_folder_of(gif)
        render_rollout(p, rollout, gif, tools=tool_panel)
        typer.echo(f"wrote {gif}")
    if not rollout.legal:
        raise typer.Exit(code=EXIT_ILLEGAL)


if __name__ == "__main__":  # pragma: no cover
    app()
