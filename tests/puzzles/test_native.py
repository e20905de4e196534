r"""The native fast paths (``puzzles._native``): the compiled modules load where they were built
and are the ones the engine uses, and the one switch turns each path, or all, off."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import puzzles._native as native
import puzzles.noise.collisions as collisions
import puzzles.probes as probes
import puzzles.stepping as stepping
from puzzles.families.vt.library import load_puzzle

NATIVE_DIR = Path(native.__file__).parent


def _built(name: str) -> bool:
    return any(NATIVE_DIR.glob(f"{name}.*.so")) or any(NATIVE_DIR.glob(f"{name}.*.pyd"))


@pytest.mark.parametrize("name", native.MODULES)
def test_a_built_module_loads_from_the_native_package(name):
    if not _built(name):
        pytest.skip(f"puzzles._native.{name} was not built (no C compiler at install)")
    module = native.load(name)
    assert module is not None and module.__name__ == f"puzzles._native.{name}"
    assert Path(module.__file__).parent == NATIVE_DIR


def test_the_engine_uses_the_built_modules():
    used = {"_body_states": stepping._compiled, "_collision_noise": collisions._compiled,
            "_shape_query": probes._compiled_query}
    for name, module in used.items():
        assert (module is not None) == _built(name), name
        if module is not None:
            assert module is native.load(name)


def test_every_path_is_preferred_by_default_and_the_switch_restores_it():
    assert all(native.enabled(p) for p in native.PATHS)
    with native.prefer_native(False):
        assert not any(native.enabled(p) for p in native.PATHS)
        with native.prefer_native(True, "shape_query"):
            assert native.enabled("shape_query") and not native.enabled("body_reads")
        assert not native.enabled("shape_query")
    assert all(native.enabled(p) for p in native.PATHS)


@given(name=st.text(max_size=12).filter(lambda s: s not in native.PATHS))
def test_an_unknown_path_is_refused_by_name(name):
    with pytest.raises(ValueError, match="unknown native path"):
        native.enabled(name)
    with pytest.raises(ValueError, match="unknown native path"), native.prefer_native(False, name):
        pass  # pragma: no cover


def test_an_unknown_module_is_refused_by_name():
    with pytest.raises(ValueError, match="unknown native module 'nope'"):
        native.load("nope")


def test_with_everything_off_rollouts_and_queries_run_in_python_with_the_same_results():
    puzzle = load_puzzle("Basic")
    actions = [None, *puzzle.action_space.sample(3, np.random.default_rng(0))]
    fast = [puzzle.run(a) for a in actions]
    sim = puzzle.new_simulation()
    touching = {n: sim.touching(n) for n in sim.entities}
    with native.prefer_native(False):
        assert not stepping._Bodies([]).compiled
        slow = [puzzle.run(a) for a in actions]
        assert {n: sim.touching(n) for n in sim.entities} == touching
    for a, b in zip(fast, slow, strict=True):
        assert a.status == b.status and np.array_equal(a.positions, b.positions)


@pytest.mark.parametrize("value, ok", [("0", True), ("1", True), ("yes", False)])
def test_the_environment_variable_sets_every_path(value, ok):
    code = "import puzzles._native as n; print(all(map(n.enabled, n.PATHS)))"
    env = {**os.environ, native.ENVIRONMENT: value}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    if ok:
        assert out.stdout.strip() == str(value == "1")
    else:
        assert out.returncode != 0 and f"{native.ENVIRONMENT} must be 0 or 1, got 'yes'" in \
            out.stderr
