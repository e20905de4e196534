r"""The shape queries and placement probes (``puzzles.probes``): the compiled overlap count and
solid listing (``puzzles._native._shape_query``) answer as pymunk's ``Space.shape_query`` does."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import puzzles.probes as probes
from puzzles import Action
from puzzles._native import prefer_native
from puzzles.families.vt.library import load_puzzle
from puzzles.probes import DiscProbe, ToolProbe


@settings(max_examples=20, deadline=None)
@given(level=st.sampled_from(["Basic", "Bridge", "Chaining", "Falling_A", "Unbox", "Table_B"]),
       seed=st.integers(0, 2**32 - 1), sensors_block=st.booleans())
def test_compiled_and_pymunk_shape_queries_agree(level, seed, sensors_block):
    puzzle = load_puzzle(level)
    sim = puzzle.new_simulation()
    rule = sim.physics.placement.model_copy(update={"sensors_block": sensors_block})
    sim.physics = sim.physics.model_copy(update={"placement": rule})
    rng = np.random.default_rng(seed)
    answers = {True: [], False: []}
    for action in puzzle.action_space.sample(60, rng):
        parts, x, y, _ = puzzle.action_space.placement(puzzle.action_space.check(action))
        radius = float(rng.uniform(1, 60))
        for compiled in (True, False):
            answers[compiled].append((ToolProbe(sim, parts, compiled).overlaps(x, y),
                                      DiscProbe(sim, compiled).overlaps(x, y, radius)))
    assert answers[True] == answers[False]


def test_compiled_shape_query_finds_overlaps_and_free_points():
    puzzle = load_puzzle("Basic")
    sim = puzzle.new_simulation()
    found = set()
    for action in puzzle.action_space.sample(100, np.random.default_rng(0)):
        parts, x, y, _ = puzzle.action_space.placement(puzzle.action_space.check(action))
        found.add(ToolProbe(sim, parts, compiled=True).overlaps(x, y))
    assert found == {True, False}


@settings(max_examples=25, deadline=None)
@given(level=st.sampled_from(["Towers_A", "Towers_B", "Chaining", "Unsupport", "SeeSaw"]),
       dx=st.floats(-8, 8), dy=st.floats(-8, 8), pick=st.integers(0, 50))
def test_touching_lists_the_same_objects_in_c_as_through_pymunk(level, dx, dy, pick):
    if probes._compiled_query is None:
        pytest.skip("puzzles._native._shape_query was not built")
    puzzle = load_puzzle(level)
    sim = puzzle.new_simulation()
    names = [n for n in sim.entities if n in puzzle.dynamic_objects()]
    moved = names[pick % len(names)]
    body = sim.entities[moved].body
    body.position = (body.position.x + dx, body.position.y + dy)
    sim.space.reindex_shapes_for_body(body)
    fast = {n: sim.touching(n) for n in sim.entities}
    with prefer_native(False, "shape_query"):
        slow = {n: sim.touching(n) for n in sim.entities}
    assert fast == slow
    assert any(fast.values())  # objects resting on others touch them


def test_touching_finds_a_tool_placed_after_an_earlier_query():
    if probes._compiled_query is None:
        pytest.skip("puzzles._native._shape_query was not built")
    puzzle = load_puzzle("Basic")
    sim = puzzle.new_simulation()
    assert "Ball" in sim.entities and sim.touching("Ball") is not None  # maps the shapes
    ball = sim.entities["Ball"].body.position
    tool = puzzle.action_space.categories[0]
    for dy in range(20, 120, 2):  # the first legal point above the ball: it rests on it
        if sim.place(puzzle.action_space.placement(Action(tool, ball.x, ball.y + dy))):
            break
    placed = puzzle.physics.placement.name
    for _ in range(200):  # it falls onto the ball
        sim.space.step(0.01)
        if sim.touching(placed):
            break
    with prefer_native(False, "shape_query"):
        slow = sim.touching(placed)
    assert sim.touching(placed) == slow and "Ball" in slow
