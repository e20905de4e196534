"""World building from per-spec recipes (``puzzles.building._recipes``): the same worlds as a first
build, the same errors every time, and no recipes kept past their spec."""

from __future__ import annotations

import gc

import numpy as np
import pytest

import puzzles.building as building
from puzzles.families.phyre import FAMILY
from puzzles.families.vt.library import load_puzzle
from puzzles.spec import PuzzleFormatError


def _same(a, b) -> bool:
    return (a.status == b.status and a.time == b.time and a.goal_held == b.goal_held
            and all(np.array_equal(getattr(a, f), getattr(b, f))
                    for f in ("times", "positions", "angles", "velocities")))


@pytest.mark.parametrize("puzzle", [load_puzzle("Catapult"), load_puzzle("Unbox"),
                                    FAMILY.load_puzzle(FAMILY.puzzle_names("all")[300])],
                         ids=["vt-catapult", "vt-unbox", "phyre"])
def test_a_world_from_cached_recipes_runs_as_a_first_build(puzzle):
    rng = np.random.default_rng(5)
    actions = [None, *(puzzle.action_space.sample_legal(rng) for _ in range(3))]
    for action in actions:
        spec = puzzle.spec.model_copy()  # a new spec object: its first build computes recipes
        assert id(spec) not in building._RECIPES
        first = puzzle.run(action, spec=spec)
        assert building._RECIPES[id(spec)][0]() is spec
        assert _same(first, puzzle.run(action, spec=spec))


def test_a_spec_whose_mass_chipmunk_would_abort_on_raises_at_every_build():
    puzzle = load_puzzle("Basic")
    objects = list(puzzle.spec.objects)
    k = next(i for i, o in enumerate(objects) if o.kind == "ball" and o.dynamic)
    objects[k] = objects[k].model_copy(update={"radius": 0.0})  # mass 0 at a positive density
    spec = puzzle.spec.model_copy(update={"objects": objects})
    for _ in range(2):
        with pytest.raises(PuzzleFormatError, match=objects[k].name):
            puzzle.new_simulation(spec)
    assert id(spec) not in building._RECIPES


def test_recipes_go_with_their_spec():
    spec = load_puzzle("Basic").spec.model_copy()
    load_puzzle("Basic").new_simulation(spec)
    key = id(spec)
    assert key in building._RECIPES
    del spec
    gc.collect()
    assert key not in building._RECIPES
