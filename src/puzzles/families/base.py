r"""What a benchmark family supplies: its puzzles and splits, action space, attempt cap, physics.

A family is a folder under :mod:`puzzles.families` plus one entry in the registry
(:data:`puzzles.families.FAMILIES`), as PHYRE registers its action tiers. Everything that is
particular to one benchmark (level names, file formats, the time limit, the attempt cap, how a
tool snaps onto a surface) lives in its folder; the engine (:mod:`puzzles.world`,
:mod:`puzzles.rollout`, :mod:`puzzles.puzzle`) knows none of it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any

from puzzles.actions import ActionSpace, ToolPlacementSpace
from puzzles.colors import VT_COLORS, Palette
from puzzles.physics import Physics
from puzzles.puzzle import Puzzle
from puzzles.spec import PuzzleSpec

__all__ = ["Family", "UnknownPuzzleError"]


class UnknownPuzzleError(KeyError):
    r"""A puzzle name that the family does not have (the message lists what it has)."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class Family(ABC):
    r"""A benchmark family.

    Attributes:
        name: the registry name (``"vt"``).
        description: one line for listings.
        max_attempts: real attempts an agent gets per puzzle (the AUCCESS ``K``).
        splits: the split names, the evaluation one first (VT: ``("test", "train")``).
        physics: the run rules of the family's puzzles (:class:`~puzzles.physics.Physics`).
        action_space: the class of its puzzles' action space (default: tool placements).
        effect_defaults: how causal effects are measured in this family's puzzles, as plain
            numbers in its own units: fields of ``pik_kernel``'s ``EffectParams`` (e.g.
            ``{"counterfactual": True, "threshold": 43.0}``) over that class's defaults, which
            are Virtual Tools' (600 px scenes). Empty: those defaults.
        objective: how a rollout is scored (a name in :data:`puzzles.score.OBJECTIVES`):
            ``"paper"``, the Causal-PIK paper's score, or ``"hold"``, how long and how near
            the goal held.
        palette: the RGB its puzzles' colour words are drawn in (:mod:`puzzles.colors`;
            default the reference Virtual Tools engine's, :data:`~puzzles.colors.VT_COLORS`).
        training_data: how training rollouts of the family's learned dynamics model are
            drawn, as plain values: fields of ``pik_kernel``'s ``DataConfig`` over that
            class's defaults (e.g. ``{"actions": 200, "stride": 6}``). Empty: those defaults.
        training_tasks_per_template: how many puzzles of each template the shipped networks
            trained on (the ``--tasks-per-template`` of the command that reproduces them);
            ``None``: every training puzzle.
        folded: whether results are reported per evaluation fold (PHYRE's protocol: AUCCESS
            per fold, then the mean over folds), so that two agents are compared puzzle by
            puzzle within each fold rather than by puzzle and seed.
        sets: named sets of its puzzles, each the name of one of :attr:`splits` (Virtual
            Tools: ``{"original": "test", "variations": "train"}``); the first is what
            ``puzzles list`` shows by default. Empty: the family is listed by split.
        template_column: whether ``puzzles list`` shows each puzzle's template (see
            :meth:`templates`) in a column of its own.
    """

    name: str
    description: str
    max_attempts: int
    splits: tuple[str, ...]
    physics: Physics
    action_space: Callable[[Puzzle], ActionSpace] = ToolPlacementSpace
    effect_defaults: Mapping[str, Any] = MappingProxyType({})
    objective: str = "paper"
    palette: Palette = VT_COLORS
    training_data: Mapping[str, Any] = MappingProxyType({})
    training_tasks_per_template: int | None = None
    folded: bool = False
    sets: Mapping[str, str] = MappingProxyType({})
    template_column: bool = True

    def __repr__(self) -> str:
        return f"<family {self.name!r}: {self.description}>"

    @property
    def test_split(self) -> str:
        r"""The split agents are evaluated on."""
        return self.splits[0]

    def puzzle_names(self, split: str | None = None) -> list[str]:
        r"""Names of the puzzles of ``split`` (default: :attr:`test_split`), in the family's
        order. Raises ``ValueError`` naming the splits for an unknown one."""
        split = self.test_split if split is None else split
        if split not in self.splits:
            raise ValueError(f"family {self.name!r} has no split {split!r}; "
                             f"splits are {list(self.splits)}")
        return list(self.split_names(split))

    @abstractmethod
    def split_names(self, split: str) -> list[str]:
        r"""Names of the puzzles of ``split`` (one of :attr:`splits`), in the family's order."""

    @abstractmethod
    def load_puzzle(self, name: str) -> Puzzle:
        r"""The puzzle called ``name``, with the family's physics and action space; raises
        :class:`UnknownPuzzleError` naming where to look."""

    def puzzle_from_spec(self, spec: PuzzleSpec) -> Puzzle:
        r"""A puzzle of this family from a spec (a puzzle file of the family's kind): the
        family's action space, and the spec's own physics or else the family's."""
        return Puzzle(spec, action_space=self.action_space, physics=spec.physics or self.physics,
                      family=self)

    @property
    def model_family(self) -> str:
        r"""The family whose learned models (shipped weights) this family's puzzles use: its
        own :attr:`name`, unless it is another simulator of the same puzzles."""
        return self.name

    def model_split(self, name: str, fold: int | str | None = None) -> str | None:
        r"""The training split of the learned model to use on puzzle ``name``: one that never
        held the puzzle. ``None``: the family's one default training set.

        Args:
            name: a puzzle of the family.
            fold: which of the family's evaluation folds (for families that have them); ``None``
                picks one by the family's documented rule.

        Raises:
            ValueError: ``fold`` given to a family without folds, or a fold that does not hold
                ``name`` out (the message names the folds that do).
        """
        if fold is not None:
            raise ValueError(f"family {self.name!r} has no folds, got fold={fold!r}")
        return None

    def templates(self) -> list[str]:
        r"""The templates the family's puzzles are made from, in order (empty: none)."""
        return []

    def template_of(self, name: str) -> str | None:
        r"""The template of puzzle ``name`` (one of :meth:`templates`), ``None`` for none."""
        return None

    def templates_text(self) -> str:
        r"""The templates in one line, for listings and errors (here: all of them, by comma)."""
        return ", ".join(self.templates())

    def template_named(self, text: str) -> str:
        r"""The template ``text`` names, as typed on a command line.

        Raises:
            ValueError: the family has no templates, or none of that name (the message names
                the templates, :meth:`templates_text`).
        """
        if not self.templates():
            raise ValueError(f"family {self.name!r} has no templates")
        if text not in self.templates():
            raise ValueError(f"family {self.name!r} has no template {text!r}; templates are "
                             f"{self.templates_text()}")
        return text

    def has_puzzle(self, name: str) -> bool:
        r"""Whether :meth:`load_puzzle` knows ``name``."""
        try:
            self.load_puzzle(name)
        except UnknownPuzzleError:
            return False
        return True

    def describe(self) -> dict[str, Any]:
        r"""Plain data for listings: name, description, attempt cap, puzzles per split."""
        return {"name": self.name, "description": self.description,
                "max_attempts": self.max_attempts,
                "splits": {s: len(self.puzzle_names(s)) for s in self.splits}}
