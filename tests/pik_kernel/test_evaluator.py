"""The PHYRE-style Evaluator: PHYRE's logging rules, its AUCCESS, any family."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

import puzzles
from pik_kernel.evaluator import Evaluator
from puzzles.rollout import Status

WORDS = ["solved", "unsolved", "illegal"]


def phyre_auccess(log, n_tasks, max_attempts):
    r"""PHYRE's compute_metrics (phyre/metrics.py) restated: independent_solved_by_aucs[K]."""
    attempts, solved_at = {}, {}
    for task, status in log:
        if status == "illegal":
            continue
        attempts[task] = attempts.get(task, 0) + 1
        if status == "solved" and task not in solved_at:
            solved_at[task] = attempts[task]
    num = denom = 0.0
    for up_to in range(1, max_attempts + 1):
        weight = math.log(up_to + 1) - math.log(up_to)
        num += weight * sum(a <= up_to for a in solved_at.values()) / n_tasks
        denom += weight
    return 100 * num / denom


@given(st.lists(st.tuples(st.integers(0, 3), st.sampled_from(WORDS)), max_size=60),
       st.integers(1, 12))
def test_auccess_is_phyres(log, max_attempts):
    evaluator = Evaluator(["a", "b", "c", "d"], max_attempts=max_attempts)
    kept = []
    for task, status in log:
        if evaluator.get_attempts_for_task(task) == max_attempts and status != "illegal":
            continue  # PHYRE's loop stops at the cap
        logged = evaluator.maybe_log_attempt(task, status)
        assert logged == (status != "illegal")
        kept.append((task, status))
    assert evaluator.get_auccess() == pytest.approx(phyre_auccess(kept, 4, max_attempts))
    assert len(evaluator) == sum(s != "illegal" for _, s in kept)


def test_illegal_attempts_are_neither_logged_nor_counted():
    evaluator = Evaluator(["00007:008"], family="phyre")
    assert evaluator.max_attempts == 100
    assert not evaluator.maybe_log_attempt(0, Status.ILLEGAL)
    assert evaluator.get_attempts_for_task(0) == 0 and len(evaluator) == 0
    assert evaluator.maybe_log_attempt("00007:008", "unsolved")
    assert evaluator.maybe_log_attempt("phyre:00007:008", Status.SOLVED)  # qualified name
    assert evaluator.attempts_to_solve == {"00007:008": 2}
    assert evaluator.log == [("00007:008", Status.UNSOLVED), ("00007:008", Status.SOLVED)]
    assert evaluator.get_auccess() == pytest.approx(100 * (1 - math.log(2) / math.log(101)))


def test_the_family_caps_the_attempts():
    evaluator = Evaluator(["Basic", "Catapult"], family="vt")
    for _ in range(10):
        evaluator.maybe_log_attempt("Basic", "unsolved")
    assert not evaluator.maybe_log_attempt("Basic", "illegal")  # still skipped at the cap
    with pytest.raises(ValueError, match=r"'Basic' already has 10 attempts.*max_attempts=10"):
        evaluator.maybe_log_attempt("Basic", "solved")
    evaluator.maybe_log_attempt(1, "solved")
    assert evaluator.get_auccess() == pytest.approx(50.0)  # Catapult at once, Basic never


def test_a_rollout_is_a_status():
    puzzle = puzzles.load_puzzle("Basic")
    evaluator = Evaluator([puzzle.name], family=puzzle.family)
    assert evaluator.maybe_log_attempt(0, puzzle.run(puzzles.Action("obj1", 90.0, 400.0)))
    assert evaluator.get_auccess() == 100.0


def test_metrics_count_within_k():
    evaluator = Evaluator(["a", "b"], max_attempts=5)
    for status in ["unsolved", "unsolved", "solved"]:
        evaluator.maybe_log_attempt("a", status)
    metrics = evaluator.compute_all_metrics(attempts=2)
    assert metrics == {"auccess": 0.0, "solved_by": [0.0, 0.0], "tasks": 2, "tasks_solved": 0,
                       "total_attempts": 3, "max_attempts": 2}
    assert evaluator.compute_all_metrics()["solved_by"] == [0.0, 0.0, 0.5, 0.5, 0.5]
    assert evaluator.get_auccess(3) > 0.0


def test_bad_input_says_what_is_wrong():
    with pytest.raises(ValueError, match="needs a family"):
        Evaluator(["a"])
    with pytest.raises(ValueError, match="at least one task"):
        Evaluator([], max_attempts=3)
    with pytest.raises(ValueError, match="'a' is listed twice"):
        Evaluator(["a", "a"], max_attempts=3)
    evaluator = Evaluator(["a"], max_attempts=3)
    with pytest.raises(ValueError, match="not a rollout status: 'won'"):
        evaluator.maybe_log_attempt(0, "won")
    with pytest.raises(KeyError, match="'b' is not one of"):
        evaluator.maybe_log_attempt("b", "solved")
    with pytest.raises(IndexError, match="index 1 is out of range"):
        evaluator.maybe_log_attempt(1, "solved")
    with pytest.raises(ValueError, match=r"attempts must be in 1\.\.3"):
        evaluator.get_auccess(4)
