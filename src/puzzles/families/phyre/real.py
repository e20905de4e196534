r"""PHYRE on the real simulator: the family ``phyre-real``, whose real attempts run in PHYRE.

The same tasks, splits and attempt cap as ``phyre`` (:mod:`puzzles.families.phyre`), but a
puzzle's real attempts (:meth:`RealPhyrePuzzle.run` with an action and neither ``spec`` nor
``on_build``) are simulated by the genuine PHYRE through the bridge
(:class:`~puzzles.families.phyre.bridge.RealPhyre`, one worker per process, started on first
use), so any agent is scored on the genuine benchmark::

    from puzzles.families import get_family
    from pik_kernel.episode import run_episode

    puzzle = get_family("phyre-real").load_puzzle("00000:000")   # $PIK_PHYRE_PYTHON
    rollout = puzzle.run([0.847103, 0.6078, 0.498283])            # PHYRE's own answer
    episode = run_episode(agent, puzzle, max_attempts=100)

    pik-bench phyre --backend real --agent random --folds 0

What stays on our engine (Chipmunk, :class:`~puzzles.puzzle.Puzzle`):

* runs with ``spec=`` or ``on_build=``: an agent's imagination through noisy scenes
  (:class:`~puzzles.noise.MentalSimulator`) is its model of the world, not the world;
* the puzzle with another time limit (:meth:`RealPhyrePuzzle.with_time_limit`, which the
  effect models use for short imagined rollouts): PHYRE's runs are always 1000 steps;
* the no-action run (``run(None)``, :attr:`~puzzles.puzzle.Puzzle.baseline`, hence the
  score's ``d_0``): PHYRE's action simulator always places a ball. Every BALL task is unsolved
  without one in both simulators.

A real rollout is the bridge's (:meth:`RealPhyre.rollouts`: every step at stride 1, times
``0, 1/60, ...`` as our engine's rows, the tracked objects named and ordered as our engine's)
with two additions: ``boxes`` are the spec's shapes at PHYRE's positions and angles
(:func:`real_boxes`, the computation of our engine's recorder), so the score of a touch goal
(box distances, :func:`puzzles.score.goal_distances`) and the effects read off the rollout
(box centres) are right; and ``action`` is the checked :class:`~.actions.BallAction`.
PHYRE's invalid flag gives an :data:`~puzzles.rollout.ILLEGAL` rollout (never counted as an
attempt), as does an action outside the unit cube (not sent to PHYRE).
"""

from __future__ import annotations

import atexit
import threading
from collections.abc import Callable
from functools import cached_property
from typing import Any

import numpy as np

from puzzles.families.base import UnknownPuzzleError
from puzzles.families.phyre import MAX_ATTEMPTS, PhyreFamily
from puzzles.families.phyre.actions import BallAction, BallSpace
from puzzles.families.phyre.bridge import PhyreUnavailable, RealPhyre
from puzzles.physics import Physics
from puzzles.puzzle import Puzzle
from puzzles.rollout import ILLEGAL, Rollout, SettleRule, _boxes
from puzzles.spec import PuzzleSpec
from puzzles.world import Simulation

__all__ = ["FAMILY", "PhyreUnavailable", "RealPhyreFamily", "RealPhyrePuzzle", "real_boxes",
           "real_phyre"]

_LOCK = threading.Lock()
_REAL: RealPhyre | None = None


def real_phyre() -> RealPhyre:
    r"""This process's :class:`RealPhyre` (``$PIK_PHYRE_PYTHON``), started on first use and
    again if its worker died; closed at exit.

    Raises:
        PhyreUnavailable: no PHYRE interpreter (the message says how to set one up).
    """
    global _REAL
    with _LOCK:
        if _REAL is None or _REAL._proc is None or _REAL._proc.poll() is not None:
            _REAL = RealPhyre()
            atexit.register(_REAL.close)
        return _REAL


def task_id(spec: PuzzleSpec) -> str:
    r"""PHYRE's task id of an exported task's spec (``"phyre:00007:008"`` -> ``"00007:008"``)."""
    return spec.name.removeprefix("phyre:")


def real_boxes(sim: Simulation, rollout: Rollout, radius: float) -> np.ndarray:
    r"""``T x n x 4`` boxes of a bridge rollout: the shapes of ``sim``'s dynamic entities (a
    world of the task, nothing placed) at the rollout's positions and angles, as our engine's
    recorder computes them, then the placed ball's (a disc of ``radius`` px).

    Raises:
        ValueError: the rollout's names are not ``sim``'s dynamic objects then the ball.
    """
    entities = sim.dynamic_entities()
    names = [e.name for e in entities] + [rollout.placed]
    if names != list(rollout.names):
        raise ValueError(f"the real rollout tracks {list(rollout.names)}, our world's dynamic "
                         f"objects and the ball are {names}")
    states = np.concatenate([rollout.positions, rollout.angles[..., None]], axis=-1)
    boxes = [_boxes(e, states[:, i]) for i, e in enumerate(entities)]
    ball = rollout.positions[:, -1]
    boxes.append(np.concatenate([ball - radius, ball + radius], axis=-1))
    return np.stack(boxes, axis=1)


class RealPhyrePuzzle(Puzzle):
    r"""A PHYRE task whose real attempts run in the genuine PHYRE (see the module docstring).

    Args:
        spec: the exported task's spec (its name is the task id, ``"phyre:00007:008"``).
        physics: our engine's PHYRE physics (for imagination and the no-action run).
        action_space: the ball space (default :class:`~.actions.BallSpace`).
        real: the :class:`RealPhyre` to ask (default :func:`real_phyre`, the process's own,
            started on the first real attempt).
    """

    def __init__(self, spec: PuzzleSpec, *, physics: Physics,
                 action_space: Callable[[Puzzle], Any] = BallSpace,
                 real: RealPhyre | None = None, family: Any = None):
        super().__init__(spec, action_space=action_space, physics=physics, family=family)
        self.task_id = task_id(spec)
        self._real = real

    def __repr__(self) -> str:
        return f"RealPhyrePuzzle({self.name!r})"

    def __getstate__(self) -> dict:
        state = super().__getstate__()
        state.pop("_scene_world", None)
        state["_real"] = None  # a worker process does not pickle: the receiver starts its own
        return state

    @cached_property
    def _scene_world(self) -> Simulation:
        """A world of the task with nothing placed: the shapes of the real rollouts' boxes."""
        return self.new_simulation()

    @property
    def real(self) -> RealPhyre:
        r"""The :class:`RealPhyre` the real attempts ask."""
        return self._real if self._real is not None else real_phyre()

    def with_time_limit(self, max_time: float) -> Puzzle:
        r"""Our engine's puzzle with another time limit (imagination only: PHYRE's runs are
        1000 steps)."""
        return Puzzle(self.spec, max_time=max_time, action_space=self._space_factory,
                      physics=self.physics, family=self.family)

    def run(self, action: Any = None, record: bool = True, spec: PuzzleSpec | None = None,
            on_build: Callable[[Simulation], None] | None = None,
            settle: SettleRule | None = None) -> Rollout:
        r"""A real attempt in PHYRE; our engine for ``action=None``, ``spec=`` or
        ``on_build=`` (see the module docstring; ``settle`` only applies there).

        Raises:
            ActionError: not a ball action.
            PhyreUnavailable: no PHYRE interpreter.
            PhyreWorkerError: PHYRE failed, or its worker died.
        """
        if action is None or spec is not None or on_build is not None:
            return super().run(action, record, spec, on_build, settle)
        a: BallAction = self.check_action(action)
        if not self.action_space.inside(np.array([a.x, a.y, a.r])):
            return Rollout(a, ILLEGAL)
        rollout = self.real.rollout(self.task_id, [a.x, a.y, a.r])
        rollout.action = a
        if not rollout.legal:
            return Rollout(a, ILLEGAL)
        if not record:
            return Rollout(a, rollout.status, time=rollout.time, placed=rollout.placed)
        radius = self.action_space.placement(a).radius
        rollout.boxes = real_boxes(self._scene_world, rollout, radius)
        return rollout


class RealPhyreFamily(PhyreFamily):
    r"""PHYRE's BALL tier with real attempts in the genuine PHYRE (:class:`RealPhyrePuzzle`);
    names and splits as ``phyre``."""

    name = "phyre-real"
    description = ("PHYRE-1B BALL tier on the real PHYRE simulator "
                   "($PIK_PHYRE_PYTHON; imagination on our engine)")
    max_attempts = MAX_ATTEMPTS
    objective = "paper"
    r"""The real PHYRE reports whether and when a task was solved, not how long the goal held
    short of that, so its attempts (and, for consistency, the imagined ones) are scored by the
    paper's score rather than the hold objective."""

    @property
    def model_family(self) -> str:
        r"""``"phyre"``: the same tasks, so the same networks."""
        return "phyre"

    def load_puzzle(self, name: str) -> Puzzle:
        return super().load_puzzle(name.removeprefix("phyre:"))

    def puzzle_from_spec(self, spec: PuzzleSpec) -> Puzzle:
        from puzzles.families.phyre import tasks

        tid = task_id(spec)
        try:
            tasks.task_spec(tid)
        except KeyError:
            raise UnknownPuzzleError(f"{spec.name!r} is no PHYRE task: the real PHYRE runs its "
                                     "own BALL tasks only (names TTTTT:NNN)") from None
        return RealPhyrePuzzle(spec, physics=spec.physics or self.physics,
                               action_space=self.action_space, family=self)


FAMILY = RealPhyreFamily()
