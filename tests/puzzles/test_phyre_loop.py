"""PHYRE's worlds in the compiled clock-step loop (``puzzles._native._body_states``): Box2D's
angular damping and the polled touch goal run in C, with the same rollouts as the Python loop,
bit for bit; and ``Rollout.goal_held``, the longest unbroken goal hold."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymunk._chipmunk import ffi
from test_rollout_loop import _both_loops  # the C loop (its calls counted), then Python's

import puzzles.stepping as stepping_module
from puzzles._native import prefer_native
from puzzles.families.phyre import FAMILY
from puzzles.families.vt.library import load_puzzle as load_vt
from puzzles.goals import PolledTouching
from puzzles.rollout import Rollout
from puzzles.spec import ANY
from puzzles.stepping import simulate

compiled = pytest.mark.skipif(stepping_module._compiled is None,
                              reason="puzzles._native._body_states was not built")

# Several kinds of scene: two goal balls (00000, 00018, 00022, 00023: the gap test), scenes that
# fall asleep without an action (00000, 00012, 00019), bars, jars and bowls.
TEMPLATES = ["00000", "00002", "00004", "00007", "00011", "00012", "00018", "00019", "00022",
             "00023"]
STEPS = 180  # PHYRE's touching steps to win


def _task(template: str, k: int = 0) -> str:
    names = [n for n in FAMILY.puzzle_names("all") if n.startswith(f"{template}:")]
    return names[k % len(names)]


def _puzzle(template: str, k: int = 0):
    return FAMILY.load_puzzle(_task(template, k))


def _identical(a: Rollout, b: Rollout) -> bool:
    return (a.status == b.status and a.time == b.time and a.goal_held == b.goal_held
            and a.names == b.names and a.placed == b.placed
            and all(np.array_equal(getattr(a, f), getattr(b, f))
                    for f in ("times", "positions", "angles", "velocities")))


@compiled
@settings(max_examples=15, deadline=None)
@given(template=st.sampled_from(TEMPLATES), k=st.integers(0, 99), seed=st.integers(0, 2**32 - 1),
       record=st.booleans())
def test_phyre_rollouts_are_the_same_in_either_loop(template, k, seed, record):
    puzzle = _puzzle(template, k)
    rng = np.random.default_rng(seed)
    for action in [puzzle.action_space.sample_legal(rng) for _ in range(3)]:
        fast, slow, calls = _both_loops(lambda a=action: puzzle.run(a, record=record))
        assert calls == 1  # PHYRE runs in C now
        assert _identical(fast, slow)


@compiled
@pytest.mark.parametrize("template", TEMPLATES)
def test_phyre_solving_and_failing_actions_are_the_same_in_either_loop(template):
    r"""Actions of each template, solved ones among them where random draws find any, both
    recorded and not; and the goal balls' gap always left to Python's ``math.hypot``, so that
    the hand-over in the middle of a clock step (``LOOP_POLL``) is exercised as well."""
    puzzle = _puzzle(template)
    rng = np.random.default_rng(int(template))
    actions = [None, *(puzzle.action_space.sample_legal(rng) for _ in range(8))]
    for action in actions:
        for record in (False, True):
            fast, slow, _ = _both_loops(lambda a=action, r=record: puzzle.run(a, record=r))
            assert _identical(fast, slow)
    margin = stepping_module._GAP_MARGIN
    stepping_module._GAP_MARGIN = float("inf")
    try:
        for action in actions[:4]:
            fast, slow, _ = _both_loops(lambda a=action: puzzle.run(a))
            assert _identical(fast, slow)
    finally:
        stepping_module._GAP_MARGIN = margin


def _solved(puzzle, rng, tries: int = 400):
    for _ in range(tries):
        action = puzzle.action_space.sample_legal(rng)
        rollout = puzzle.run(action, record=False)
        if rollout.solved:
            return action, rollout
    pytest.skip(f"no solving action of {puzzle.name} in {tries} random draws")


@pytest.mark.parametrize("template", ["00000", "00007", "00012"])
@pytest.mark.parametrize("compiled_loop", [True, False])
def test_a_solved_rollout_held_its_goal_at_least_3_s(template, compiled_loop):
    puzzle = _puzzle(template)
    action, _ = _solved(puzzle, np.random.default_rng(0))
    with prefer_native(compiled_loop, "rollout_loop"):
        sim = puzzle.new_simulation()
        assert sim.place(puzzle.action_space.placement(action))
        rollout = simulate(sim, puzzle.max_time, action, record=True)
    assert rollout.solved
    assert isinstance(sim.tracker, PolledTouching)
    assert sim.tracker.longest == sim.tracker.streak == STEPS  # the run stops at the win
    assert rollout.goal_held == STEPS * sim.clock_step >= 3.0 - 1e-9
    # The win time is the streak's last step: the hold began 180 steps earlier.
    assert sim.tracker.t_in == pytest.approx(rollout.time - (STEPS - 1) * sim.clock_step)


def test_goal_held_is_the_longest_streak_of_an_unsolved_rollout():
    puzzle = _puzzle("00011", 0)  # its no-action run touches for 100 steps, then stops
    rollout = puzzle.run(None)
    assert not rollout.solved
    sim = puzzle.new_simulation()
    again = simulate(sim, puzzle.max_time, None)
    assert sim.tracker.longest == 100 and sim.tracker.streak < sim.tracker.longest
    assert rollout.goal_held == again.goal_held == 100 * sim.clock_step
    assert 0 < rollout.goal_held < 3.0


def test_goal_held_is_zero_without_a_polled_goal():
    puzzle = load_vt("Basic")
    assert puzzle.run(None).goal_held == 0.0
    assert Rollout(None, "solved").goal_held == 0.0
    assert Rollout(None, "illegal", goal_held=1.5).goal_held == 1.5


def test_goal_held_survives_pickling():
    rollout = _puzzle("00011").run(None)
    again = pickle.loads(pickle.dumps(rollout))
    assert again.goal_held == rollout.goal_held > 0
    old = Rollout(None, "unsolved")  # a rollout pickled before the field existed
    state = dict(old.__getstate__())
    del state["goal_held"]
    restored = Rollout.__new__(Rollout)
    restored.__dict__.update(state)
    assert restored.goal_held == 0.0


@compiled
@pytest.mark.parametrize("template", ["00000", "00012", "00019"])
def test_a_phyre_world_that_falls_asleep_stops_its_physics_in_c(template):
    r"""The all-asleep early stop holds for PHYRE's worlds in the C loop: once every body
    sleeps only the clock (and the goal poll) runs, and the rollout is the one that keeps
    stepping the sleeping world."""
    puzzle = _puzzle(template)
    sim = puzzle.new_simulation()
    stopped = simulate(sim, puzzle.max_time, None, record=True)
    assert sim.all_asleep()
    frozen = np.all(stopped.positions[-1] == stopped.positions[-50:], axis=(1, 2))
    assert frozen.all()
    stepped = simulate(puzzle.new_simulation(), puzzle.max_time, None, record=True,
                       stop_when_asleep=False)
    assert _identical(stopped, stepped)



def _handler_callbacks(sim) -> list[tuple[int, int]]:
    """The Chipmunk begin and separate function addresses of the touch goal's handlers."""
    handlers = [sim.space.add_collision_handler(*pair)._handler for pair in sim._touch[2]]
    return [(int(ffi.cast("uintptr_t", h.beginFunc)), int(ffi.cast("uintptr_t", h.separateFunc)))
            for h in handlers]


@compiled
def test_the_touch_callbacks_run_in_c_during_the_loop_and_are_put_back_after_it():
    r"""The C loop counts the goal's contacts with C callbacks and hands the count back; after
    it, the world's Python callbacks count on, as they do after the Python loop."""
    puzzle = _puzzle("00011")  # its goal objects touch from about 6.6 s to 8.2 s
    installed = []
    touch_in_c = stepping_module._touch_in_c

    def spy(sim, s):
        goal = touch_in_c(sim, s)
        installed.append(goal is not None)
        return goal

    fast = puzzle.new_simulation()
    before = _handler_callbacks(fast)
    stepping_module._touch_in_c = spy
    try:
        simulate(fast, 7.0, None, record=False)
    finally:
        stepping_module._touch_in_c = touch_in_c
    assert installed == [True]
    assert _handler_callbacks(fast) == before  # pymunk's, which call the world's callbacks
    slow = puzzle.new_simulation()
    with prefer_native(False, "rollout_loop"):
        simulate(slow, 7.0, None, record=False)
    counts = []
    for _ in range(120):
        counts.append((fast.tracker.contacts, slow.tracker.contacts))
        fast.step()
        slow.step()
    assert all(a == b for a, b in counts)
    assert counts[0][0] > 0 and counts[-1][0] == 0  # counted in C, then ended in Python


@compiled
@pytest.mark.parametrize("template", ["00002", "00011", "00018"])
def test_a_touch_goal_on_any_object_is_the_same_in_either_loop(template):
    r"""PHYRE's goals name two objects; a goal of one object touching any other ("*") takes the
    C callbacks' other match, and the rollouts stay those of the Python callbacks."""
    puzzle = _puzzle(template)
    goal = puzzle.spec.goal.model_copy(update={"objects": (puzzle.spec.goal.objects[0], ANY)})
    spec = puzzle.spec.model_copy(update={"goal": goal})
    rng = np.random.default_rng(int(template))
    for action in [None, *(puzzle.action_space.sample_legal(rng) for _ in range(4))]:
        fast, slow, calls = _both_loops(lambda a=action: puzzle.run(a, spec=spec))
        assert calls == 1
        assert _identical(fast, slow)


@compiled
def test_the_c_loop_with_python_touch_callbacks_gives_the_same_rollouts(monkeypatch):
    r"""A module built before the C touch callbacks runs the C loop with Python's callbacks."""
    puzzle = _puzzle("00023")
    rng = np.random.default_rng(23)
    actions = [None, *(puzzle.action_space.sample_legal(rng) for _ in range(6))]
    with_c = [puzzle.run(a) for a in actions]
    monkeypatch.setattr(stepping_module, "_TOUCH_BUILT", False)
    assert all(_identical(a, puzzle.run(action)) for a, action in zip(with_c, actions, strict=True))
