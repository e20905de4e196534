r"""The ``pik-bench`` command: run a benchmark family (Virtual Tools by default), summarise.

Examples::

    pik-bench vt --agent causal-pik --runs 100 [--levels Basic,Gap,puzzle.json,my_levels/]
                 [--out results/vt-causal-pik.jsonl] [--jobs -1] [--executor joblib|ray]
                 [--ray-address HOST:6379]
                 [--max-attempts 10] [--seed 0]
                 [--config '{"deliberation": {"num_top": 3}}'] [--label NAME]
                 [--plots docs/img] [--family vt|module:attribute]
    pik-bench summary results/*.jsonl [--plots docs/img] [--markdown docs/results-table.md]
                      [--runs 25] [--first-seed 8]
    pik-bench compare A.jsonl B.jsonl [--runs 100] [--first-seed 0] [--per-level]
    pik-bench compare docs/results/phyre/*.jsonl.gz --family phyre --tasks-per-template 10
                      --labels causal-pik-oracle rbf
    pik-bench ladder [results/] [--runs 50]
    pik-bench stats docs/results/vt-*.jsonl.gz [--family phyre --tasks-per-template 10]
    pik-bench agents
    pik-bench phyre --agent causal-pik-oracle [--folds 0-9] [--setup cross]
                    [--tasks-per-template 2] [--runs 1] [--out results/phyre-cross-A.jsonl]
                    [--backend ours|real]    # real: the genuine PHYRE ($PIK_PHYRE_PYTHON)
    pik-bench train-dynamics [--family vt] [--epochs 30] [--seed 0] [--ship]
    pik-bench train-dynamics --family phyre --split cross:0:train --tasks-per-template 2 --ship
    pik-bench --version                  # also: python -m pik_kernel ...

``vt`` appends one JSON line per finished run to ``--out`` and, started again, skips the runs
already there (an interrupted benchmark resumes; Ctrl-C says how many runs are saved, and the
run started again says how many it found). Then it prints the summary table.

Every output (``--out``, ``--plots``, ``--markdown``, training and cache folders) is checked
before any work (:mod:`puzzles.paths`): folders missing on the way are made, and a path that is
a folder where a file is wanted (or a file where a folder is), lies under a file, or cannot be
written is one line of error. Warnings are one line each on stderr.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console

from pik_kernel import __version__
from pik_kernel.bench.errors import BenchmarkError, BenchmarkInterrupted
from pik_kernel.bench.executors import EXECUTORS
from pik_kernel.bench.levels import family_max_attempts
from pik_kernel.bench.registry import AGENTS, agent_factory
from pik_kernel.bench.runner import run_benchmark
from pik_kernel.bench.store import read_results
from pik_kernel.bench.summary import summarise
from pik_kernel.bench.tables import agent_table, level_table, to_markdown
from puzzles.cli import add_version_option
from puzzles.paths import OutputPathError, check_output_file, check_output_folder

if TYPE_CHECKING:
    from pik_kernel.bench.phyre import PhyreProtocol

# Plain (click) help: rich's option tables give the help text a third of 80 columns and cut
# long words (agent names, default paths) with an ellipsis.
app = typer.Typer(add_completion=False, no_args_is_help=True, rich_markup_mode=None,
                  help="Run the Virtual Tools benchmark (AUCCESS) and summarise results.")
_out = Console(highlight=False)
if not _out.is_terminal:  # piped or logged: the summary table needs ~110 columns
    _out = Console(highlight=False, width=max(_out.width, 140))
_err = Console(stderr=True, highlight=False, soft_wrap=True)
add_version_option(app, "pik-bench", __version__)


AGENT_HELP = "Agent name, e.g. causal-pik (all: pik-bench agents)."
"""The ``--agent`` help: the full list of names (``pik-bench agents``) does not fit 80 columns."""


def _fail(message: str) -> typer.Exit:
    _err.print(f"Error: {message}", markup=False)
    return typer.Exit(code=1)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:  # noqa: ANN001
    _err.print(f"Warning: {message}", markup=False)


@contextmanager
def _one_line_warnings() -> Iterator[None]:
    r"""Show the warnings raised inside as ``Warning: ...`` lines on stderr (no file, line or
    source code), and restore the warning machinery afterwards."""
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        yield


def _note(message: str) -> None:
    r"""A line for the person running the command (resuming, ...), on stderr."""
    _err.print(message, markup=False)


def _interrupted(saved: int, path: Path) -> typer.Exit:
    runs = "run" if saved == 1 else "runs"
    _err.print(f"interrupted: {saved} {runs} saved in {path}; rerun the same command to resume",
               markup=False)
    return typer.Exit(code=130)  # the shell's code for a process stopped by Ctrl-C


def _check_outputs(files: Mapping[str, Path | None] | None = None,
                   folders: Mapping[str, Path | None] | None = None) -> None:
    r"""Fail in one line, before any work, unless every output given (by its option's name:
    ``{"--out": path}``; ``None`` paths are skipped) can be written (:mod:`puzzles.paths`)."""
    try:
        for option, path in (files or {}).items():
            if path is not None:
                check_output_file(path, option)
        for option, path in (folders or {}).items():
            if path is not None:
                check_output_folder(path, option)
    except OutputPathError as err:
        raise _fail(str(err)) from None


def _load(files: list[Path]) -> list[dict]:
    missing = [str(f) for f in files if not f.is_file()]
    if missing:
        raise _fail(f"no such results file: {', '.join(missing)}")
    records = read_results(files)
    if not records:
        raise _fail(f"no results in {', '.join(str(f) for f in files)}")
    return records


def _report(records: list[dict], max_attempts: int, per_level: bool, plots: Path | None,
            markdown: Path | None, family: str = "vt") -> None:
    summary = summarise(records, max_attempts=max_attempts, family=family)
    if per_level:
        _out.print(level_table(summary))
    _out.print(agent_table(summary))
    if plots is not None:
        from pik_kernel.bench.plots import write_plots

        for p in write_plots(summary, plots):
            _out.print(f"wrote {p}")
    if markdown is not None:
        markdown.parent.mkdir(parents=True, exist_ok=True)
        markdown.write_text(to_markdown(summary))
        _out.print(f"wrote {markdown}")


@app.command("run")
@app.command("vt")
def run(
    agent: Annotated[str, typer.Option("--agent", "-a", metavar="NAME", help=AGENT_HELP)],
    runs: Annotated[int, typer.Option(help="Runs per level.", min=1)] = 10,
    levels: Annotated[str | None, typer.Option(
        help="Comma-separated level names, level files (.json, the project's or the "
             "Virtual Tools format) and folders of them (their .json files); default: the 20 "
             "original levels.")] = None,
    out: Annotated[Path | None, typer.Option(
        help="JSON Lines results file (default results/vt-<label>.jsonl).")] = None,
    jobs: Annotated[int, typer.Option(help="Parallel workers (-1 = all cores).")] = -1,
    executor: Annotated[str, typer.Option(help="joblib (this machine) or ray (a cluster).")]
        = "joblib",
    max_attempts: Annotated[int | None, typer.Option(
        help="Attempts per run (default: the family's, 10 for Virtual Tools).", min=1)] = None,
    seed: Annotated[int, typer.Option(help="Seed of run 0; run r uses seed + r.")] = 0,
    config: Annotated[str | None, typer.Option(
        help="Agent config overrides: a JSON object or @file.json.")] = None,
    label: Annotated[str | None, typer.Option(
        help="The agent's name in the results (default: --agent).")] = None,
    ray_address: Annotated[str | None, typer.Option(
        help="Ray cluster address (default: RAY_ADDRESS, 'auto', else a local Ray).")] = None,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
    per_level: Annotated[bool, typer.Option(help="Also print the per-level table.")] = True,
    plots: Annotated[Path | None, typer.Option(help="Write the plots into this folder.")] = None,
    family: Annotated[str, typer.Option(
        help="Benchmark family: a registered name or module:attribute.")] = "vt",
) -> None:
    r"""Run an agent on a family's levels (Virtual Tools by default), then print the summary.

    ``pik-bench vt`` and ``pik-bench run`` are the same command."""
    name = label or agent
    stem = family.rpartition(":")[2].lower() if ":" in family else family
    out = out or Path("results") / f"{stem}-{name}.jsonl"
    _check_outputs(files={"--out": out}, folders={"--plots": plots})
    try:
        max_attempts = max_attempts or family_max_attempts(family)
        with _one_line_warnings():
            records = run_benchmark(agent, levels, runs, out, max_attempts=max_attempts,
                                    n_jobs=jobs, executor=executor, seed0=seed,
                                    progress=progress, agent_config=config, label=label,
                                    ray_address=ray_address, family=family, notify=_note)
            _out.print(f"{len(records)} runs in {out}")
            _report(records, max_attempts, per_level, plots, None, family)
    except BenchmarkInterrupted as stop:
        raise _interrupted(stop.saved, out) from None
    except BenchmarkError as err:
        raise _fail(str(err)) from None


def _folds(text: str) -> tuple[int, ...]:
    """``"3"``, ``"0-9"`` or ``"0,2,5"`` as fold seeds."""
    try:
        if "-" in text:
            lo, hi = (int(x) for x in text.split("-", 1))
            return tuple(range(lo, hi + 1))
        return tuple(int(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise BenchmarkError(f"--folds must be K, A-B or a comma-separated list, got {text!r}"
                             ) from None


def _phyre_table(records: list[dict], protocol, per_fold: dict | None = None) -> None:
    from rich.table import Table

    from pik_kernel.bench.phyre import PUBLISHED, fold_cells

    head, rows = fold_cells(records, protocol, per_fold)
    table = Table(title=f"PHYRE {protocol.setup}-template AUCCESS, per fold "
                        f"({protocol.tasks_per_template or 'all'} tasks per test template)")
    for i, name in enumerate(head):
        table.add_column(name, justify="left" if i == 0 else "right")
    for row in rows:
        table.add_row(*row)
    _out.print(table)
    _out.print("Published (cross-template, K=100): " + ", ".join(
        f"{k} {v}" for k, v in PUBLISHED.items()) + "; humans at K=10: 36.6.")


def _check_real_phyre() -> None:
    """Start this process's real PHYRE (the runs in it reuse it), or fail in one line saying
    how to set it up."""
    from puzzles.families.phyre.real import PhyreUnavailable, real_phyre

    try:
        real_phyre()
    except PhyreUnavailable as err:
        raise BenchmarkError(f"--backend real needs the real PHYRE: {err}") from None


@app.command("phyre")
def phyre(
    agent: Annotated[str, typer.Option("--agent", "-a", metavar="NAME", help=AGENT_HELP)],
    folds: Annotated[str, typer.Option(
        "--folds", "--fold", help="Fold seeds: K, A-B or a list (PHYRE's 0-9).")] = "0-9",
    setup: Annotated[str, typer.Option(help="cross (cross-template) or within.")] = "cross",
    tasks_per_template: Annotated[int, typer.Option(
        help="Test tasks per test template of a fold, the first in PHYRE's order "
             "(0: all of them, PHYRE's full protocol).", min=0)] = 2,
    runs: Annotated[int, typer.Option(help="Runs (seeds) per task.", min=1)] = 1,
    out: Annotated[Path | None, typer.Option(
        help="JSON Lines results file (default results/phyre-<setup>-<label>.jsonl).")] = None,
    jobs: Annotated[int, typer.Option(help="Parallel workers (-1 = all cores).")] = -1,
    executor: Annotated[str, typer.Option(help="joblib (this machine) or ray (a cluster).")]
        = "joblib",
    max_attempts: Annotated[int, typer.Option(help="Attempts per run.", min=1)] = 100,
    seed: Annotated[int, typer.Option(help="Seed of run 0; run r uses seed + r.")] = 0,
    config: Annotated[str | None, typer.Option(
        help="Agent config overrides (JSON or @file.json), over the PHYRE preset.")] = None,
    preset: Annotated[str, typer.Option(
        help="The agents' PHYRE settings: imagine (the paper's loop) or real-only (BO on "
             "real outcomes alone).")] = "imagine",
    label: Annotated[str | None, typer.Option(help="The agent's name in the results.")] = None,
    ray_address: Annotated[str | None, typer.Option(help="Ray cluster address.")] = None,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
    backend: Annotated[str, typer.Option(
        help="Simulator of the real attempts: ours (our engine, family phyre) or real (the "
             "genuine PHYRE through $PIK_PHYRE_PYTHON, family phyre-real; default out "
             "results/phyre-real-<setup>-<label>.jsonl).")] = "ours",
) -> None:
    r"""Run an agent on PHYRE-1B's BALL tier: the test tasks of the chosen folds, 100
    attempts, then AUCCESS per fold (at 100 and at 10 attempts). Resumable like ``vt``.

    The BO agents imagine as the paper's Algorithm 1 does (``--preset imagine``; imagined
    rollouts are not attempts) or not at all (``--preset real-only``); ``--config`` sets
    anything else. ``--backend real`` runs the attempts in the genuine PHYRE (agents still
    imagine on our engine)."""
    from pik_kernel.bench.phyre import (
        NETWORK_LABEL,
        PhyreProtocol,
        fold_network_runs,
        phyre_agent_config,
        uses_fold_networks,
    )
    from pik_kernel.bench.registry import parse_config

    name = label or agent
    families = {"ours": "phyre", "real": "phyre-real"}
    if backend not in families:
        raise _fail(f"--backend must be ours or real, got {backend!r}")
    family = families[backend]
    out = out or Path("results") / f"{family}-{setup}-{name}.jsonl"
    _check_outputs(files={"--out": out})
    try:
        protocol = PhyreProtocol(setup, _folds(folds), tasks_per_template or None)
        if backend == "real":
            _check_real_phyre()
        overrides = phyre_agent_config(agent, parse_config(config), preset)
        per_fold = None
        plan = [(protocol.all_tasks(), overrides, label)]
        if uses_fold_networks(agent, overrides):  # each fold with its own network
            plan = fold_network_runs(protocol, overrides, name)
            per_fold = {name: NETWORK_LABEL.format(label=name, fold="{fold}")}
        records = []
        with _one_line_warnings():
            for tasks_, overrides_, label_ in plan:
                # one run_benchmark per fold network: say whose runs a message counts
                notify = _note if len(plan) == 1 else \
                    (lambda m, who=label_ or name: _note(f"{who}: {m}"))
                records += run_benchmark(agent, tasks_, runs, out, max_attempts=max_attempts,
                                         n_jobs=jobs, executor=executor, seed0=seed,
                                         progress=progress, agent_config=overrides_,
                                         label=label_, ray_address=ray_address, family=family,
                                         notify=notify)
        _out.print(f"{len(records)} runs in {out}")
        _phyre_table(records, protocol, per_fold)
    except BenchmarkInterrupted as stop:
        raise _interrupted(len(records) + stop.saved, out) from None
    except (BenchmarkError, ValueError) as err:
        raise _fail(str(err)) from None


@app.command("phyre-summary")
def phyre_summary(
    files: Annotated[list[Path], typer.Argument(help="Results files (.jsonl or .jsonl.gz).")],
    folds: Annotated[str, typer.Option("--folds", help="Fold seeds: K, A-B or a list.")]
        = "0-9",
    setup: Annotated[str, typer.Option(help="cross or within.")] = "cross",
    tasks_per_template: Annotated[int, typer.Option(
        help="The protocol's tasks per test template (0: all).", min=0)] = 2,
    markdown: Annotated[bool, typer.Option(help="Print a Markdown table.")] = False,
    per_fold: Annotated[list[str] | None, typer.Option(
        help="ROW=PATTERN: one row from runs labelled PATTERN with {fold} filled in per fold "
             "(a model trained for each fold), e.g. 'causal-pik, per-fold network="
             "causal-pik-fold{fold}-net'.")] = None,
) -> None:
    r"""AUCCESS per PHYRE fold (at 100 and 10 attempts) of stored PHYRE runs."""
    from pik_kernel.bench.phyre import PhyreProtocol, fold_markdown

    try:
        with _one_line_warnings():
            protocol = PhyreProtocol(setup, _folds(folds), tasks_per_template or None)
            records = _load(files)
            rows = _per_fold_rows(per_fold)
            if markdown:
                _out.print(fold_markdown(records, protocol, rows), markup=False, soft_wrap=True)
            else:
                _phyre_table(records, protocol, rows)
    except (BenchmarkError, ValueError) as err:
        raise _fail(str(err)) from None


def _per_fold_rows(per_fold: list[str] | None) -> dict[str, str]:
    r"""``--per-fold ROW=PATTERN`` options as ``{row: pattern}``; a one-line error for one
    without ``=`` or without ``{fold}`` in its pattern."""
    rows = dict(p.split("=", 1) for p in per_fold or [] if "=" in p)
    if len(rows) != len(per_fold or []) or any("{fold}" not in v for v in rows.values()):
        raise BenchmarkError(f"--per-fold must be ROW=PATTERN with {{fold}} in PATTERN, "
                             f"got {per_fold}")
    return rows


@app.command("train-dynamics")
def train_dynamics(
    family: Annotated[str, typer.Option(help="Family whose training split is the data.")] = "vt",
    out: Annotated[Path | None, typer.Option(
        help="Training folder; started again, the run resumes from its checkpoint "
             "(default $PIK_CACHE/dynamics/<family>/train-seed<seed>).")] = None,
    cache: Annotated[Path | None, typer.Option(
        help="Cache of generated rollouts (default $PIK_CACHE/dynamics/<family>; "
             "PIK_CACHE defaults to ~/.cache/pik-kernel).")] = None,
    epochs: Annotated[int, typer.Option(min=1, help="Passes over the data.")] = 40,
    batch_size: Annotated[int, typer.Option(min=1, help="Actions per batch.")] = 256,
    seed: Annotated[int, typer.Option(help="Seed of the weights and batch order.")] = 0,
    actions: Annotated[int | None, typer.Option(
        min=10, help="Actions per training puzzle (default: VT 300, PHYRE 200).")] = None,
    puzzles: Annotated[int | None, typer.Option(
        min=2, help="Only the first N training puzzles (a smoke run).")] = None,
    split: Annotated[str | None, typer.Option(
        help="The training split (default the family's; PHYRE: cross:K:train or "
             "within:K:train, one network per fold).")] = None,
    tasks_per_template: Annotated[int | None, typer.Option(
        min=1, help="Only the first N tasks of each template (PHYRE; the next task of every "
                    "4th template validates).")] = None,
    stride: Annotated[int | None, typer.Option(
        min=1, help="Clock steps between stored steps (default: VT 1, PHYRE 6 = 0.1 s).")]
        = None,
    solve_share: Annotated[float | None, typer.Option(
        min=0.0, max=1.0, help="Share of solving actions (default: VT 0, the hit mix; PHYRE "
                               "0.3, the paper's).")] = None,
    solve_tries: Annotated[int | None, typer.Option(
        min=0, help="Extra simulations per task looking for solving actions.")] = None,
    none_share: Annotated[float | None, typer.Option(
        min=0.0, max=1.0, help="Share of no-action rollouts (default 0.1, the paper's).")]
        = None,
    jobs: Annotated[int, typer.Option(help="Processes that generate data (-1 = all).")] = 2,
    threads: Annotated[int, typer.Option(min=1, help="Torch threads for training.")] = 2,
    ship: Annotated[bool, typer.Option(
        help="Copy the weights into the package (pik_kernel/data) with their checksum.")]
        = False,
    progress: Annotated[bool, typer.Option(help="Show progress bars.")] = True,
) -> None:
    r"""Train the dynamics network behind the default effect model (data generated first)."""
    from dataclasses import replace

    from pik_kernel.dynamics.data import default_cache
    from pik_kernel.dynamics.train import TrainConfig, family_data, train_family
    from pik_kernel.dynamics.weights import weights_name

    if jobs == 0:
        raise _fail("--jobs must be a positive number of processes or -1 (all cores)")
    try:
        data = family_data(family)
    except ValueError as err:
        raise _fail(str(err)) from None
    given = {"actions": actions, "stride": stride, "solve_share": solve_share,
             "solve_tries": solve_tries, "none_share": none_share}
    data = replace(data, **{k: v for k, v in given.items() if v is not None})
    name = weights_name(family, split)
    out = out or default_cache(family) / (f"train-seed{seed}" if name == family
                                          else f"train-{name}-seed{seed}")
    _check_outputs(folders={"--out": out, "--cache": cache or default_cache(family)})
    try:
        with _one_line_warnings():
            summary = train_family(family, out, cache, data,
                                   config=replace(TrainConfig(), epochs=epochs,
                                                  batch_size=batch_size, seed=seed,
                                                  threads=threads),
                                   puzzles=puzzles, n_jobs=jobs, ship=ship, progress=progress,
                                   split=split, tasks_per_template=tasks_per_template)
    except (ValueError, FileNotFoundError, KeyError) as err:
        raise _fail(str(err)) from None
    got = summary.get("data_obtained")
    if got:
        _out.print(f"data: {got['tasks']} tasks, {got['actions']} actions: {got['none']} no "
                   f"action, {got['solving']} solving ({100 * got['solving_share']:.1f}%; "
                   f"{got['tasks_with_solving']} tasks with any), {got['failing']} failing")
    val = summary["validation"] or {}
    _out.print(f"weights: {summary['weights']}\n"
               f"validation box-centre error: {val.get('error_px', float('nan')):.1f} px over "
               f"{summary['validation_actions']} held-out actions; "
               f"{summary['train_actions']} training actions, {summary['seconds']:.0f} s")


@app.command("summary")
def summary(
    files: Annotated[list[Path], typer.Argument(help="Results files (JSON Lines).")],
    plots: Annotated[Path | None, typer.Option(help="Write the plots into this folder.")] = None,
    markdown: Annotated[Path | None, typer.Option(help="Also write the tables as Markdown.")]
        = None,
    max_attempts: Annotated[int | None, typer.Option(
        help="K of the AUCCESS (default: the family's attempt cap).", min=1)] = None,
    per_level: Annotated[bool, typer.Option(help="Also print the per-level table.")] = True,
    runs: Annotated[int | None, typer.Option(
        help="Only runs with seed < RUNS (compare files with different run counts on the "
             "same seeds).", min=1)] = None,
    first_seed: Annotated[int, typer.Option(
        help="Only runs with seed >= FIRST_SEED (e.g. seeds a probe did not see).", min=0)] = 0,
    family: Annotated[str, typer.Option(
        help="The runs' benchmark family (its level order and published figures).")] = "vt",
) -> None:
    r"""Print the combined summary of several results files (and write the plots)."""
    _check_outputs(files={"--markdown": markdown}, folders={"--plots": plots})
    with _one_line_warnings():
        results = _load(files)
        results = [r for r in results if int(r["seed"]) >= first_seed
                   and (runs is None or int(r["seed"]) < runs)]
        try:
            k = max_attempts or family_max_attempts(family)
            _report(results, k, per_level, plots, markdown, family)
        except BenchmarkError as err:
            raise _fail(str(err)) from None


def _protocol(setup: str, folds: str, tasks_per_template: int) -> PhyreProtocol:
    from pik_kernel.bench.phyre import PhyreProtocol

    return PhyreProtocol(setup, _folds(folds), tasks_per_template or None)


def _pairs_by_fold(family: str) -> bool:
    r"""Runs of a folded family (PHYRE) are compared puzzle by puzzle within its folds, other
    families' by puzzle and seed."""
    from puzzles.families import get_family

    return get_family(family).folded


@app.command("compare")
def compare(
    files: Annotated[list[Path], typer.Argument(help="Results files (.jsonl or .jsonl.gz).")],
    labels: Annotated[tuple[str, str] | None, typer.Option(
        help="FIRST SECOND: compare these two labels of the files' runs (PHYRE: a label with "
             "{fold} names each fold's runs, e.g. causal-pik-fold{fold}-net); default: the "
             "two files.")] = None,
    family: Annotated[str, typer.Option(
        help="The runs' family: its test levels (vt) or its folds (phyre).")] = "vt",
    runs: Annotated[int, typer.Option(help="Seeds F..F+RUNS-1 at most.", min=1)] = 100,
    first_seed: Annotated[int, typer.Option(help="F, the first seed read.", min=0)] = 0,
    boot: Annotated[int, typer.Option(help="Bootstrap resamples.", min=1)] = 2000,
    per_level: Annotated[bool, typer.Option(
        help="Also each level's AUCCESS and paired difference.")] = False,
    folds: Annotated[str, typer.Option(help="PHYRE: fold seeds, K, A-B or a list.")] = "0-9",
    setup: Annotated[str, typer.Option(help="PHYRE: cross or within.")] = "cross",
    tasks_per_template: Annotated[int, typer.Option(
        help="PHYRE: the protocol's tasks per test template (0: all).", min=0)] = 2,
    split: Annotated[str | None, typer.Option(
        help="The family's split whose levels are compared (default its test split; VT: "
             "train for the variations).")] = None,
    resample: Annotated[str, typer.Option(
        help="What the intervals resample: runs (within each level) or levels (for one run "
             "per level).")] = "runs",
) -> None:
    r"""AUCCESS of two result sets and their difference paired by (level, seed), or on PHYRE
    by task within each fold, with bootstrap 95 % intervals."""
    from pik_kernel.bench.compare import (
        file_comparison_markdown,
        phyre_comparison_markdown,
        run_scores_by_level,
    )
    from puzzles.families import get_family

    try:
        with _one_line_warnings():
            if _pairs_by_fold(family):
                if labels is None:
                    raise BenchmarkError("--family phyre compares two labels: give --labels "
                                         "FIRST SECOND")
                protocol = _protocol(setup, folds, tasks_per_template)
                text = phyre_comparison_markdown(_load(files), protocol, *labels, boot=boot)
            else:
                levels = get_family(family).puzzle_names(split)
                if labels is None:
                    if len(files) != 2:
                        raise BenchmarkError(f"compare needs two results files (or --labels), "
                                             f"got {len(files)}")
                    sets = {f.name: _load([f]) for f in files}
                else:
                    records = _load(files)
                    sets = {name: [r for r in records if (r.get("label") or r["agent"]) == name]
                            for name in labels}
                named = {name: run_scores_by_level(recs, levels, first_seed, runs)
                         for name, recs in sets.items()}
                text = file_comparison_markdown(named, levels, runs, boot, per_level,
                                                resample=resample)
    except (BenchmarkError, ValueError) as err:
        raise _fail(str(err)) from None
    typer.echo(text)


@app.command("ladder")
def ladder(
    results: Annotated[list[Path] | None, typer.Argument(
        help="Folders searched for each row's file before docs/results.")] = None,
    runs: Annotated[int, typer.Option(help="Seeds 0..RUNS-1 of every row.", min=1)] = 50,
    boot: Annotated[int, typer.Option(help="Bootstrap resamples.", min=1)] = 2000,
    archive: Annotated[Path, typer.Option(help="The archives' folder, searched last.")]
        = Path("docs/results"),
) -> None:
    r"""The ablation ladder: the paper's loop to the defaults one change at a time, then each
    change removed, paired on the same levels and seeds (Markdown)."""
    from pik_kernel.bench.ladder import ladder_markdown
    from puzzles.families import get_family

    folders = [*(results if results is not None else [Path("results")]), archive]
    with _one_line_warnings():
        typer.echo(ladder_markdown(folders, get_family("vt").puzzle_names(), runs, boot))


@app.command("stats")
def stats(
    files: Annotated[list[Path], typer.Argument(help="Results files (.jsonl or .jsonl.gz).")],
    family: Annotated[str, typer.Option(
        help="phyre adds its per-fold AUCCESS with intervals, per-template solves, imagination "
             "against reality and imagination's budget.")] = "vt",
    folds: Annotated[str, typer.Option(help="PHYRE: fold seeds, K, A-B or a list.")] = "0-9",
    setup: Annotated[str, typer.Option(help="PHYRE: cross or within.")] = "cross",
    tasks_per_template: Annotated[int, typer.Option(
        help="PHYRE: the protocol's tasks per test template (0: all).", min=0)] = 2,
    act_threshold: Annotated[float, typer.Option(
        help="PHYRE: the imagined score that counts as imagined solved.")] = 0.99,
    per_fold: Annotated[list[str] | None, typer.Option(
        help="PHYRE: NAME=PATTERN, one row of each fold's own model's runs (PATTERN with "
             "{fold}, e.g. 'causal-pik, per-fold network=causal-pik-fold{fold}-net').")] = None,
) -> None:
    r"""Per-label statistics of stored runs: decision times (every attempt of every run) and,
    for PHYRE, where the attempts go (Markdown)."""
    from pik_kernel.bench.stats import (
        decision_markdown,
        decision_times,
        merge_folds,
        phyre_stats_markdown,
    )

    try:
        with _one_line_warnings():
            records = _load(files)
            if _pairs_by_fold(family):
                protocol = _protocol(setup, folds, tasks_per_template)
                rows = _per_fold_rows(per_fold)
                typer.echo(phyre_stats_markdown(records, protocol, act_threshold, rows))
                typer.echo("\nDecision times\n")
                records = merge_folds(records, rows, protocol.folds)
            typer.echo(decision_markdown(decision_times(records)))
    except (BenchmarkError, ValueError) as err:
        raise _fail(str(err)) from None


@app.command("agents")
def agents() -> None:
    r"""List the agent names and whether each can be built here."""
    width = max(map(len, AGENTS))
    for name in AGENTS:
        try:
            with _one_line_warnings():
                f = agent_factory(name)
            status = f"{getattr(f, '__module__', '?')}.{getattr(f, '__qualname__', f)}"
        except BenchmarkError as err:
            status = f"not available ({err.__cause__!r})" if err.__cause__ else str(err)
        _out.print(f"{name:{width}s}  {status}", markup=False)
    _out.print(f"executors: {', '.join(EXECUTORS)}")


if __name__ == "__main__":  # pragma: no cover
    app()
