r"""PHYRE-1B (Bakhtin et al. 2019), BALL tier: 25 templates x 100 tasks; place one red ball so
that the green object touches the blue or purple one for 3 s; 100 attempts.

The tasks were exported once from the real PHYRE (``scripts/phyre/export_tasks.py``, under
Python 3.9 with ``phyre==0.2.2``) into the project's puzzle format and ship in ``data/``
(Apache-2.0, Copyright (c) Facebook, Inc. and its affiliates; see ``data/README.md``).
The folder holds PHYRE's physics as data (:mod:`~puzzles.families.phyre.physics`), its ball
action (:mod:`~puzzles.families.phyre.actions`), the tasks and PHYRE's evaluation folds
(:mod:`~puzzles.families.phyre.tasks`), and a bridge to the real simulator
(:mod:`~puzzles.families.phyre.bridge`).

Puzzle names are PHYRE's task ids (``"00007:008"``, or qualified ``"phyre:00007:008"``). The
family's splits are the folds: ``"cross:K:test"``, ``"cross:K:train"``, ``"cross:K:dev"``
(PHYRE's ``ball_cross_template`` with seed ``K``, 0-9) and the same for ``"within:K:..."``
(``ball_within_template``), plus ``"all"``; the first, ``"cross:0:test"``, is the default.
"""

from __future__ import annotations

from types import MappingProxyType

from puzzles.families.base import Family, UnknownPuzzleError
from puzzles.families.phyre import tasks
from puzzles.families.phyre.actions import BallAction, BallSpace
from puzzles.families.phyre.physics import PHYRE_PHYSICS, SCENE_SIZE
from puzzles.puzzle import Puzzle

__all__ = ["FAMILY", "PHYRE_COLORS", "PHYRE_PHYSICS", "BallAction", "BallSpace", "PhyreFamily"]

MAX_ATTEMPTS = 100

#: PHYRE's colours (``phyre/vis.py``, ``WAD_COLORS``) for the colour names of its objects.
PHYRE_COLORS: dict[str, tuple[int, int, int]] = {
    "white": (255, 255, 255),
    "red": (0xF3, 0x4F, 0x46),
    "green": (0x6B, 0xCE, 0xBB),
    "blue": (0x18, 0x77, 0xF2),
    "purple": (0x4B, 0x4A, 0xA4),
    "gray": (0xB9, 0xCA, 0xD2),
    "grey": (0xB9, 0xCA, 0xD2),
    "black": (0, 0, 0),
}

_PER_VT_PX = SCENE_SIZE / 600  # PHYRE's 256 px scene against Virtual Tools' 600 px


class PhyreFamily(Family):
    r"""PHYRE's BALL tier (see the module docstring for names and splits)."""

    name = "phyre"
    description = "PHYRE-1B BALL tier: place a red ball so the green object touches its target"
    max_attempts = MAX_ATTEMPTS
    splits = ("cross:0:test", *tasks.split_names()[1:])
    physics = PHYRE_PHYSICS
    action_space = BallSpace
    objective = "hold"
    r"""PHYRE's near misses (a brief touch, or one held 2.9 of the 3 s) are told apart by how
    long the goal held (:func:`puzzles.score.hold_score`; ``research/phyre_objectives.py``
    compares the objectives on a training fold)."""
    effect_defaults = MappingProxyType({
        "counterfactual": True, "threshold": 100 * _PER_VT_PX, "scale": 100 * _PER_VT_PX,
        "min_change": 2.0})
    r"""Counterfactual effects (each object's motion relative to its no-action motion: in
    many tasks the objects move whatever the ball does), the event distance and the
    velocity scale of Virtual Tools' definition in PHYRE's pixels, and 2 px as the least
    displacement that counts (``research/phyre_effects.py`` measures how many candidates
    have an effect under each choice, on a training fold)."""

    palette = PHYRE_COLORS
    training_data = MappingProxyType({"actions": 200, "stride": 6, "solve_share": 0.3})
    r"""The paper's solving / failing / no-action mix (30 / 60 / 10%), 200 actions per task
    instead of the paper's 500, and every 6th step of the 1/60 s clock stored (0.1 s, so that
    60 predicted steps are the effects' 6 s)."""
    training_tasks_per_template = 2
    folded = True

    def split_names(self, split: str) -> list[str]:
        return tasks.split_tasks(split)

    def templates(self) -> list[str]:
        r"""The 25 BALL templates, ``"00000"`` to ``"00024"``."""
        return tasks.templates()

    def template_of(self, name: str) -> str | None:
        r"""The template of task ``"TTTTT:NNN"``: ``"TTTTT"``."""
        return name.partition(":")[0]

    def templates_text(self) -> str:
        r"""``"00000 to 00024"``."""
        known = self.templates()
        return f"{known[0]} to {known[-1]}"

    def template_named(self, text: str) -> str:
        r"""As :meth:`Family.template_named`, a number zero-padded (``7`` is ``"00007"``)."""
        return super().template_named(text.zfill(5) if text.isdigit() else text)

    def model_split(self, name: str, fold: int | str | None = None) -> str:
        r"""The training split of a fold that holds task ``name`` out: fold ``fold`` (a
        cross-template seed, or ``"within:K"``), by default the first cross-template fold
        whose test set holds the task (:func:`~puzzles.families.phyre.tasks.folds_of`), so
        its network never saw the task's template.

        Raises:
            ValueError: an unknown task, or a fold that trained on it (names those that did
                not).
        """
        task = name.removeprefix(f"{self.name}:").removeprefix("phyre:")
        setup, seed = _setup_seed(fold)
        held_out = tasks.folds_of(task, setup)
        if seed is None:
            seed = held_out[0]
        elif seed not in held_out:
            raise ValueError(f"PHYRE task {task} is not a test task of {setup}-template fold "
                             f"{seed}: its network trained on it; folds holding it out are "
                             f"{held_out}")
        return f"{setup}:{seed}:train"

    def puzzle_names(self, split: str | None = None) -> list[str]:
        r"""As :meth:`Family.puzzle_names`, but an unknown split's ``ValueError`` names the
        forms of the splits (:func:`~puzzles.families.phyre.tasks.split_tasks`), not all 61."""
        return tasks.split_tasks(self.test_split if split is None else split)

    def load_puzzle(self, name: str) -> Puzzle:
        task_id = name.removeprefix(f"{self.name}:")
        try:
            spec = tasks.task_spec(task_id)
        except KeyError:
            raise UnknownPuzzleError(
                f"no PHYRE task named {name!r}; tasks are PHYRE's BALL task ids TTTTT:NNN, "
                "templates 00000-00024 (e.g. 00007:008; `puzzles list --family phyre`)") from None
        return self.puzzle_from_spec(spec)


def _setup_seed(fold: int | str | None) -> tuple[str, int | None]:
    r"""``(setup, seed)`` of a fold given as a seed (cross-template), ``"within:K"``,
    ``"cross:K"`` or ``None``."""
    if fold is None or isinstance(fold, int):
        setup, seed = "cross", fold
    else:
        setup, _, k = str(fold).partition(":")
        seed = int(k) if k.isdigit() else -1
    if setup not in tasks.SETUPS or (seed is not None and seed not in tasks.SEEDS):
        raise ValueError(f"unknown PHYRE fold {fold!r}; folds are 0-9 (cross-template) or "
                         "'cross:K' / 'within:K'")
    return setup, seed


FAMILY = PhyreFamily()
