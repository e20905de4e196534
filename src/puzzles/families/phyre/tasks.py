r"""The exported PHYRE BALL tasks and PHYRE's evaluation folds, read from the package's data.

``data/tasks/TTTTT.json.gz`` holds one template's 100 tasks as puzzle specs (format
``pik-phyre-tasks/1``); ``data/folds.json.gz`` holds ``phyre.get_fold(setup, seed)`` for the
two BALL setups and seeds 0-9 (format ``pik-phyre-folds/1``). Both were written by the export
scripts in ``scripts/phyre/`` and are read once per process.
"""

from __future__ import annotations

import gzip
import json
from functools import lru_cache
from pathlib import Path

from puzzles.families.phyre.physics import BALL_TOUCHING_THRESHOLD, PHYRE_WORLD
from puzzles.spec import PuzzleSpec, parse_spec

__all__ = ["DATA", "FOLD_PARTS", "SETUPS", "first_tasks", "fold", "folds_of", "split_names",
           "split_tasks", "task_ids", "task_spec", "templates"]

DATA = Path(__file__).parent / "data"
SETUPS = {"cross": "ball_cross_template", "within": "ball_within_template"}
"""Short split prefixes and the PHYRE evaluation setups they stand for."""
FOLD_PARTS = ("test", "train", "dev")
SEEDS = range(10)
N_TEMPLATES = 25


TEMPLATES = tuple(f"{t:05d}" for t in range(N_TEMPLATES))


def templates() -> list[str]:
    r"""The 25 BALL templates, ``"00000"`` to ``"00024"``."""
    return list(TEMPLATES)


def task_ids(template: str | None = None) -> list[str]:
    r"""PHYRE's task ids (``"00007:008"``), of one template or all 2,500, in PHYRE's order
    (a template's task numbers are not always 000-099)."""
    chosen = templates() if template is None else [template]
    return [t for tpl in chosen for t in _template_specs(tpl)]


def _read(path: Path, fmt: str) -> dict:
    try:
        with gzip.open(path, "rt", encoding="utf-8") as f:
            data = json.load(f)
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: missing; the package's PHYRE data is incomplete "
                                "(reinstall pik-kernel, or rerun scripts/phyre/export_tasks.py)"
                                ) from None
    except (OSError, ValueError) as err:
        raise ValueError(f"{path}: not a readable gzip JSON file ({err})") from None
    if data.get("format") != fmt:
        raise ValueError(f"{path}: format {data.get('format')!r}, expected {fmt!r}")
    return data


@lru_cache(maxsize=N_TEMPLATES)
def _template_specs(template: str) -> dict[str, dict]:
    return _read(DATA / "tasks" / f"{template}.json.gz", "pik-phyre-tasks/1")["tasks"]


@lru_cache(maxsize=256)
def task_spec(task_id: str) -> PuzzleSpec:
    r"""The puzzle spec of a PHYRE task, with PHYRE's world (size, gravity, step, material).

    Raises:
        KeyError: no such BALL task.
    """
    template = task_id.partition(":")[0]
    if template not in TEMPLATES:
        raise KeyError(task_id)
    raw = _template_specs(template).get(task_id)
    if raw is None:
        raise KeyError(task_id)
    goal = {**raw["goal"], "tolerance": BALL_TOUCHING_THRESHOLD}
    return parse_spec({**raw, "world": PHYRE_WORLD, "goal": goal}, source=f"phyre:{task_id}")


@lru_cache(maxsize=1)
def _folds() -> dict:
    return _read(DATA / "folds.json.gz", "pik-phyre-folds/1")["folds"]


def fold(setup: str, seed: int) -> dict[str, list[str]]:
    r"""``{"train", "dev", "test"}`` task ids of PHYRE's ``get_fold(setup, seed)``.

    Args:
        setup: ``"cross"``/``"within"`` or PHYRE's ``"ball_cross_template"`` /
            ``"ball_within_template"``.
        seed: the fold, 0-9.

    Raises:
        ValueError: an unknown setup or seed (names the ones there are).
    """
    name = SETUPS.get(setup, setup)
    if name not in SETUPS.values():
        raise ValueError(f"unknown PHYRE setup {setup!r}; setups are {list(SETUPS)}")
    if seed not in SEEDS:
        raise ValueError(f"unknown fold seed {seed!r}; seeds are 0-9")
    return _folds()[name][str(seed)]


def split_names() -> list[str]:
    r"""Every split name: ``"cross:K:test"`` ... ``"within:K:dev"`` for K in 0-9, ``"all"``."""
    return [f"{s}:{k}:{part}" for s in SETUPS for k in SEEDS for part in FOLD_PARTS] + ["all"]


def split_tasks(split: str) -> list[str]:
    r"""The task ids of a split (see :func:`split_names`)."""
    if split == "all":
        return task_ids()
    setup, _, rest = split.partition(":")
    seed, _, part = rest.partition(":")
    if setup not in SETUPS or not seed.isdigit() or part not in FOLD_PARTS:
        raise ValueError(f"unknown PHYRE split {split!r}; splits are 'SETUP:K:PART' with SETUP "
                         f"in {list(SETUPS)}, K in 0-9, PART in {list(FOLD_PARTS)}, or 'all'")
    return list(fold(setup, int(seed))[part])


def first_tasks(split: str, per_template: int) -> list[str]:
    r"""The first ``per_template`` tasks (in the split's order) of each template of a split,
    templates in order."""
    by_template: dict[str, list[str]] = {}
    for task in split_tasks(split):
        by_template.setdefault(task.partition(":")[0], []).append(task)
    return [t for tpl in sorted(by_template) for t in by_template[tpl][:per_template]]


def folds_of(task_id: str, setup: str = "cross", part: str = "test") -> list[int]:
    r"""The fold seeds whose ``part`` holds ``task_id`` (``"00007:008"``: a test task of the
    cross-template folds ``[7, 9]``, so the networks of those folds never saw its template).

    Raises:
        ValueError: an unknown setup, part or task (names the forms).
    """
    if part not in FOLD_PARTS:
        raise ValueError(f"unknown fold part {part!r}; parts are {list(FOLD_PARTS)}")
    if task_id not in _task_set():
        raise ValueError(f"no PHYRE task {task_id!r}; task ids are TTTTT:NNN (e.g. 00007:008)")
    return [k for k in SEEDS if task_id in fold(setup, k)[part]]


@lru_cache(maxsize=1)
def _task_set() -> frozenset[str]:
    return frozenset(task_ids())
