"""The clock-step loop in C (``puzzles._native._body_states.run_loop``) against the Python loop: the
same rollouts, bit for bit, for every kind of goal timer, with and without the settle rule,
recording or not."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import puzzles.stepping as stepping_module
from puzzles._native import prefer_native
from puzzles.families.vt.library import load_puzzle
from puzzles.noise import MentalSimulator
from puzzles.puzzle import Puzzle
from puzzles.rollout import SettleRule
from puzzles.spec import InGoal, Touch
from puzzles.stepping import simulate

pytestmark = pytest.mark.skipif(stepping_module._compiled is None,
                                reason="puzzles._native._body_states was not built")


def _identical(a, b) -> bool:
    return (a.status == b.status and a.time == b.time and a.names == b.names
            and a.placed == b.placed
            and all(np.array_equal(getattr(a, f), getattr(b, f))
                    for f in ("times", "positions", "angles", "velocities", "boxes")))


def _both_loops(run) -> tuple:
    r"""``run()`` with the loop in C (checking that it ran there) and in Python."""
    calls = []
    compiled = stepping_module._compiled_loop

    def spy(*args):
        calls.append(1)
        return compiled(*args)

    stepping_module._compiled_loop = spy
    try:
        fast = run()
    finally:
        stepping_module._compiled_loop = compiled
    with prefer_native(False, "rollout_loop"):
        slow = run()
    return fast, slow, len(calls)


def _with_goal(level: str, goal) -> Puzzle:
    puzzle = load_puzzle(level)
    return Puzzle(puzzle.spec.model_copy(update={"goal": goal}), max_time=puzzle.max_time)


@settings(max_examples=12, deadline=None)
@given(level=st.sampled_from(["Basic", "Catapult", "Chaining", "Shafts_A", "Unsupport",
                              "Falling_A", "Launch_B"]),
       seed=st.integers(0, 2**32 - 1), settle=st.booleans(), record=st.booleans())
def test_mental_rollouts_are_the_same_in_either_loop(level, seed, settle, record):
    puzzle = load_puzzle(level)
    sim = MentalSimulator(puzzle, seed=seed, settle=SettleRule() if settle else None)
    for action in [None, *puzzle.action_space.sample(2, np.random.default_rng(seed))]:
        fast, slow, calls = _both_loops(lambda a=action: sim.run(a, seed=7, record=record))
        assert calls == (1 if fast.legal else 0)
        assert _identical(fast, slow)


@pytest.mark.parametrize("goal", [
    Touch(objects=("Ball", "*"), duration=0.5),
    InGoal(goal="Goal", any_object=True, exclude=["Ball"], duration=1.0),
    InGoal(goal="Goal", any_object=True, duration=0.0),
], ids=["touch-any", "any-object", "instant"])
def test_contact_and_any_object_timers_are_the_same_in_either_loop(goal):
    puzzle = _with_goal("Basic", goal)
    for action in [None, *puzzle.action_space.sample(6, np.random.default_rng(3))]:
        fast, slow, _ = _both_loops(lambda a=action: puzzle.run(a))
        assert _identical(fast, slow)
    actions = puzzle.action_space.sample(30, np.random.default_rng(3))
    assert any(puzzle.run(a).solved for a in actions)  # the timer does run to a win


@pytest.mark.parametrize("name, paths", [("Basic", ("body_reads",)),
                                         ("phyre:00007:008", ("rollout_loop",)),
                                         ("Basic", ())])
def test_the_loop_runs_in_python_when_switched_off(name, paths):
    from puzzles.families import load_puzzle as load_any

    puzzle = load_any(name)
    _, _, calls = _both_loops(lambda: puzzle.run(None))
    assert calls == 1
    with prefer_native(False, *paths):
        _, _, calls = _both_loops(lambda: puzzle.run(None))
    assert calls == 0


def test_polled_goals_and_angular_damping_run_in_c_with_the_same_rollout():
    from puzzles.families import get_family

    puzzle = get_family("phyre").load_puzzle("00000:000")
    fast, slow, calls = _both_loops(lambda: puzzle.run(None))
    assert calls == 1
    assert (fast.status, fast.time, fast.goal_held) == (slow.status, slow.time, slow.goal_held)
    np.testing.assert_array_equal(fast.positions, slow.positions)


def test_a_run_without_a_time_limit_is_refused():
    puzzle = load_puzzle("Basic")
    with pytest.raises(ValueError, match="max_time must be a finite"):
        simulate(puzzle.new_simulation(), float("inf"))
