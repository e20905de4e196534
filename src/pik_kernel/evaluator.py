r"""A PHYRE-style evaluator for your own agent, over the puzzles of any family.

Log every attempt's outcome and read off AUCCESS, as with ``phyre.Evaluator``::

    from pik_kernel.evaluator import Evaluator
    from puzzles.families import get_family

    family = get_family("phyre")
    tasks = family.puzzle_names("cross:0:test")
    evaluator = Evaluator(tasks, family="phyre")          # 100 attempts per task
    for i, task in enumerate(tasks):
        puzzle = family.load_puzzle(task)
        while evaluator.get_attempts_for_task(i) < evaluator.max_attempts:
            rollout = puzzle.run(my_agent.act(puzzle))
            evaluator.maybe_log_attempt(i, rollout.status)  # illegal: not logged, not counted
            if rollout.solved:
                break
    evaluator.get_auccess()                                # in [0, 100]

The rules are PHYRE's (``phyre/metrics.py``): an illegal action (PHYRE's invalid input) is
neither logged nor counted; a task allows at most the family's ``max_attempts`` logged attempts
(PHYRE's ``MAX_TEST_ATTEMPTS``; 100 for PHYRE, 10 for Virtual Tools), and logging one more is
an error, as it means a bug in the loop; a task is solved at its number of logged attempts when
its first solved status came; AUCCESS weighs "solved within ``k`` attempts" by
``log(k + 1) - log(k)`` (:func:`pik_kernel.auccess.auccess`), and a task never attempted counts
as unsolved. Unlike ``phyre.Evaluator.get_auccess``, which gives a fraction, AUCCESS here is in
``[0, 100]``, as everywhere in this package.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from pik_kernel.auccess import auccess, success_curve
from puzzles.families import Family, get_family
from puzzles.rollout import Status

__all__ = ["Evaluator"]


def _status(status: Any) -> Status:
    r"""A :class:`~puzzles.rollout.Status` from a status, its word or a rollout."""
    status = getattr(status, "status", status)  # a Rollout
    try:
        return Status(status)
    except ValueError:
        words = ", ".join(repr(s.value) for s in Status)
        raise ValueError(f"not a rollout status: {status!r}; a status is a puzzles.rollout.Status "
                         f"or one of {words} (or a Rollout)") from None


class Evaluator:
    r"""Records the outcome of each attempt on a fixed list of tasks and computes AUCCESS.

    Args:
        task_ids: the tasks (puzzle names of ``family``), in the order their indices refer to.
        family: the family whose attempt cap applies (its name, ``"module:attribute"`` or
            object); may be left out when ``max_attempts`` is given.
        max_attempts: the attempt cap per task (default the family's ``max_attempts``).

    Attributes:
        task_ids: the tasks, as given.
        max_attempts: the attempt cap per task, ``K`` of AUCCESS.

    Raises:
        ValueError: no tasks, a task listed twice, or no cap (neither ``family`` nor
            ``max_attempts``, or one below 1).
    """

    def __init__(self, task_ids: Sequence[str], family: str | Family | None = None,
                 max_attempts: int | None = None) -> None:
        self.task_ids = tuple(str(t) for t in task_ids)
        if not self.task_ids:
            raise ValueError("Evaluator needs at least one task")
        self._family = None if family is None else get_family(family)
        if max_attempts is None:
            if self._family is None:
                raise ValueError("Evaluator needs a family (e.g. family='phyre') or "
                                 "max_attempts")
            max_attempts = self._family.max_attempts
        if int(max_attempts) < 1:
            raise ValueError(f"max_attempts must be at least 1, got {max_attempts}")
        self.max_attempts = int(max_attempts)
        self._index: dict[str, int] = {}
        for i, task in enumerate(self.task_ids):
            if self._index.setdefault(task, i) != i:
                raise ValueError(f"task {task!r} is listed twice")
        self._attempts = [0] * len(self.task_ids)
        self._solved_at: list[int | None] = [None] * len(self.task_ids)
        self._log: list[tuple[str, Status]] = []

    def __len__(self) -> int:
        r"""The number of logged attempts, over all tasks."""
        return len(self._log)

    def __repr__(self) -> str:
        return (f"Evaluator({len(self.task_ids)} tasks, max_attempts={self.max_attempts}, "
                f"{len(self)} attempts logged)")

    def task_index(self, task: int | str) -> int:
        r"""The index of a task given by index or name (a qualified ``"family:name"`` too).

        Raises:
            IndexError: an index out of range.
            KeyError: a name that is not one of :attr:`task_ids`.
        """
        if isinstance(task, str):
            name = task
            if name not in self._index and self._family is not None:
                name = name.removeprefix(f"{self._family.name}:")
            if name not in self._index:
                raise KeyError(f"task {task!r} is not one of the evaluator's "
                               f"{len(self.task_ids)} tasks")
            return self._index[name]
        index = int(task)
        if not 0 <= index < len(self.task_ids):
            raise IndexError(f"task index {task} is out of range for "
                             f"{len(self.task_ids)} tasks")
        return index

    def maybe_log_attempt(self, task: int | str, status: Any) -> bool:
        r"""Log an attempt on ``task`` unless its action was illegal.

        Args:
            task: the task's index in :attr:`task_ids`, or its name.
            status: the attempt's :class:`~puzzles.rollout.Status`, its word
                (``"solved"``, ``"unsolved"``, ``"illegal"``) or its
                :class:`~puzzles.rollout.Rollout`.

        Returns:
            Whether the attempt was logged (``False`` for an illegal action).

        Raises:
            ValueError: the task already has :attr:`max_attempts` logged attempts, or ``status``
                is no status.
        """
        index, status = self.task_index(task), _status(status)
        if not status.legal:
            return False
        if self._attempts[index] >= self.max_attempts:
            raise ValueError(f"task {self.task_ids[index]!r} already has {self._attempts[index]} "
                             f"attempts, the most allowed (max_attempts={self.max_attempts})")
        self._attempts[index] += 1
        if status is Status.SOLVED and self._solved_at[index] is None:
            self._solved_at[index] = self._attempts[index]
        self._log.append((self.task_ids[index], status))
        return True

    def get_attempts_for_task(self, task: int | str) -> int:
        r"""The number of logged attempts on ``task`` (by index or name)."""
        return self._attempts[self.task_index(task)]

    @property
    def attempts_to_solve(self) -> dict[str, int | None]:
        r"""Per task, the logged attempt that first solved it, or ``None``."""
        return dict(zip(self.task_ids, self._solved_at))

    @property
    def log(self) -> list[tuple[str, Status]]:
        r"""The logged attempts, ``(task, status)`` in order (a copy)."""
        return list(self._log)

    def _k(self, attempts: int | None) -> int:
        k = self.max_attempts if attempts is None else int(attempts)
        if not 1 <= k <= self.max_attempts:
            raise ValueError(f"attempts must be in 1..{self.max_attempts}, got {attempts}")
        return k

    def get_auccess(self, attempts: int | None = None) -> float:
        r"""AUCCESS over all tasks, in ``[0, 100]``, counting solutions within ``attempts``.

        Args:
            attempts: ``K`` of AUCCESS's weights (default :attr:`max_attempts`).

        Raises:
            ValueError: ``attempts`` outside ``1..max_attempts``.
        """
        return auccess(self._solved_at, self._k(attempts))

    def compute_all_metrics(self, attempts: int | None = None) -> dict[str, Any]:
        r"""AUCCESS and the counts behind it.

        Args:
            attempts: ``K`` (default :attr:`max_attempts`).

        Returns:
            ``auccess`` (:meth:`get_auccess`), ``solved_by`` (``K`` fractions: of the tasks
            solved within ``k = 1..K`` attempts), ``tasks``, ``tasks_solved`` (within ``K``),
            ``total_attempts`` (logged) and ``max_attempts`` (``K``).
        """
        k = self._k(attempts)
        return {"auccess": auccess(self._solved_at, k),
                "solved_by": success_curve(self._solved_at, k).tolist(),
                "tasks": len(self.task_ids),
                "tasks_solved": sum(a is not None and a <= k for a in self._solved_at),
                "total_attempts": len(self._log),
                "max_attempts": k}
