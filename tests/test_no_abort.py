r"""No input aborts the interpreter: extreme levels and actions give a one-line error or a status.

Chipmunk aborts the whole process (exit 134) on a body whose mass or moment is not positive and
finite, so every case runs in a worker subprocess: a case that kills it fails the test (and
hypothesis shrinks it to the smallest such case) instead of killing pytest. One worker serves
many cases, line by line as JSON, and is restarted after a death.

Run as a script, this file is that worker.
"""

from __future__ import annotations

import copy
import json
import math
import os
import select
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

SRC = Path(__file__).resolve().parents[1] / "src"
ALLOWED_ERRORS = {"PuzzleFormatError", "ValueError", "ActionError"}
CASE_SECONDS = 60  # a case that runs longer is a hang, which is a failure too


# ---- the worker (in the subprocess) -------------------------------------------------------------
def _basic():
    from puzzles.families.vt.library import load_puzzle_spec

    return load_puzzle_spec("Basic")


def _short_runs(spec) -> list[str]:
    r"""Statuses of a short run without and with a tool (the first tool, mid-air)."""
    from puzzles import Puzzle

    puzzle = Puzzle(spec, max_time=0.5)
    tool = puzzle.tool_names[0]
    actions = [None, (tool, puzzle.width / 2, puzzle.height * 0.8)]
    return [str(puzzle.run(a).status) for a in actions]


def _spec_case(case: dict) -> list[str]:
    from puzzles import parse_spec

    return _short_runs(parse_spec(case["data"], source="case.json"))


def _vt_case(case: dict) -> list[str]:
    from puzzles import from_vt_dict

    return _short_runs(from_vt_dict(case["data"], "case", source="case.json"))


def _action_case(case: dict) -> list[str]:
    from puzzles import Puzzle

    spec = _basic()
    placement = spec.physics.placement.model_copy(update={"inside_world": case["inside_world"]})
    physics = spec.physics.model_copy(update={"placement": placement, "max_time": 0.5})
    puzzle = Puzzle(spec, physics=physics)
    action = case["action"]
    legal = [puzzle.is_legal(action), bool(puzzle.legal_mask([action])[0])]
    return [*map(str, legal), str(puzzle.run(action).status)]


def _arguments_case(case: dict) -> list[str]:
    from puzzles import Puzzle

    puzzle = Puzzle(_basic(), max_time=case["max_time"], clock_step=case["clock_step"])
    puzzle.new_simulation().step()
    return [str(puzzle.max_time), str(puzzle.clock_step)]


def _unvalidated_case(case: dict) -> list[str]:
    r"""A ball changed without validation (as noisy and varied specs are, by ``model_copy``):
    only the world's own mass and moment check stands between it and Chipmunk."""
    from puzzles.world import Simulation

    spec = _basic()
    objects = [o.model_copy(update=case["ball"]) if o.name == "Ball" else o
               for o in spec.objects]
    Simulation(spec.model_copy(update={"objects": objects})).step()
    return ["built"]


CASES = {"spec": _spec_case, "vt": _vt_case, "action": _action_case,
         "arguments": _arguments_case, "unvalidated": _unvalidated_case}


def _answer(case: dict) -> dict:
    try:
        return {"ran": CASES[case["kind"]](case)}
    except Exception as err:  # the parent judges the error
        return {"error": type(err).__name__, "message": str(err)}


def serve() -> None:
    r"""Answer JSON cases from stdin, one line each, until stdin closes."""
    for line in sys.stdin:
        print(json.dumps(_answer(json.loads(line))), flush=True)


if __name__ == "__main__":
    sys.path.insert(0, str(SRC))
    serve()
    sys.exit(0)


# ---- the tests (in pytest) ----------------------------------------------------------------------
import pytest  # noqa: E402 (the worker above needs neither)
from hypothesis import HealthCheck, event, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


class Worker:
    r"""The subprocess that runs cases; restarted after it dies."""

    def __init__(self) -> None:
        self.proc: subprocess.Popen | None = None
        self.stderr = tempfile.TemporaryFile(mode="w+")

    def _start(self) -> subprocess.Popen:
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(
            p for p in (str(SRC), os.environ.get("PYTHONPATH")) if p)}
        self.stderr.seek(0)
        self.stderr.truncate()
        return subprocess.Popen([sys.executable, __file__], stdin=subprocess.PIPE,
                                stdout=subprocess.PIPE, stderr=self.stderr, text=True, env=env)

    def ask(self, case: dict) -> dict:
        r"""The worker's answer to ``case``; fails the test if the case kills or hangs it."""
        if self.proc is None or self.proc.poll() is not None:
            self.proc = self._start()
        self.proc.stdin.write(json.dumps(case) + "\n")
        self.proc.stdin.flush()
        ready, _, _ = select.select([self.proc.stdout], [], [], CASE_SECONDS)
        line = self.proc.stdout.readline() if ready else ""
        if line:
            return json.loads(line)
        self.proc.kill()
        code = self.proc.wait()
        self.proc = None
        self.stderr.seek(0)
        pytest.fail(f"case killed or hung the interpreter (exit {code}): {case!r}\n"
                    f"{self.stderr.read()[-600:]}")

    def close(self) -> None:
        if self.proc is not None:
            self.proc.stdin.close()
            self.proc.wait(timeout=CASE_SECONDS)
        self.stderr.close()


@pytest.fixture(scope="module")
def worker():
    w = Worker()
    yield w
    w.close()


def check_answer(answer: dict) -> None:
    r"""A clear error (an expected type, one non-empty line) or a completed run."""
    event("ran" if "ran" in answer else answer["error"])  # --hypothesis-show-statistics
    if "ran" in answer:
        return
    assert answer["error"] in ALLOWED_ERRORS, answer
    assert answer["message"] and "\n" not in answer["message"], answer


# ---- adversarial inputs -------------------------------------------------------------------------
EXTREMES = [0.0, -0.0, 5e-324, 1e-320, 1e-300, 1e-150, 1e-12, 1e-6, 1.0, 999_999.0, 1e6,
            1_000_001.0, 1e12, 1e200, 1e300, sys.float_info.max, math.inf, -math.inf, math.nan,
            -1.0, -1e6, -1e300]
numbers = (st.sampled_from(EXTREMES) | st.floats(allow_nan=True, allow_infinity=True)
           | st.floats(-2e6, 2e6))


def _basic_dicts() -> tuple[dict, dict]:
    from puzzles import to_vt_dict

    spec = _basic()
    return spec.model_dump(mode="json", exclude_none=True), to_vt_dict(spec)


def _is_point(v: Any) -> bool:
    return isinstance(v, list) and len(v) == 2 and all(_is_number(c) for c in v)


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _paths(value: Any, path: tuple = ()) -> tuple[list[tuple], list[tuple]]:
    r"""Paths to the numbers and to the point lists (polygons, polylines) inside ``value``."""
    if _is_number(value):
        return [path], []
    items = value.items() if isinstance(value, dict) else \
        enumerate(value) if isinstance(value, list) else ()
    numbers_, polygons = [], []
    if isinstance(value, list) and len(value) >= 2 and all(_is_point(v) for v in value):
        polygons.append(path)
    for key, item in items:
        n, p = _paths(item, (*path, key))
        numbers_ += n
        polygons += p
    return numbers_, polygons


def _set(data: dict, path: tuple, value: Any) -> None:
    for key in path[:-1]:
        data = data[key]
    data[path[-1]] = value


SPEC_DICT, VT_DICT = _basic_dicts()
TARGETS = {"spec": (SPEC_DICT, *_paths(SPEC_DICT)), "vt": (VT_DICT, *_paths(VT_DICT))}

points = st.lists(st.tuples(numbers, numbers).map(list), max_size=5)


@st.composite
def tiny_triangles(draw) -> list[list[float]]:
    r"""A convex triangle of tiny area somewhere near the world (huge density's partner)."""
    x = draw(st.sampled_from([0.0, 300.0, 1e6, -1e6]))
    y = draw(st.sampled_from([0.0, 300.0, 1e6, -1e6]))
    eps = draw(st.sampled_from([1e-2, 1e-4, 1e-5, 1e-8, 1e-150]))
    return [[x, y], [x + eps, y], [x, y + eps]]


@st.composite
def mutated_levels(draw, fmt: str) -> dict:
    r"""The Basic level (project or Virtual Tools format) with a few numbers and point lists
    replaced by extreme ones."""
    base, number_paths, polygon_paths = TARGETS[fmt]
    data = copy.deepcopy(base)
    changes = draw(st.lists(st.tuples(st.sampled_from(number_paths), numbers), max_size=3))
    # point lists last: a number path may lead into a list that a new one replaces
    changes += draw(st.lists(st.tuples(st.sampled_from(polygon_paths),
                                       points | tiny_triangles()), max_size=2))
    for path, value in changes:
        _set(data, path, value)
    return {"kind": fmt, "data": data}


tools = st.sampled_from(["obj1", "obj2", "obj3", "nope", ""])
actions = st.one_of(
    st.tuples(tools, numbers, numbers).map(list),
    st.fixed_dictionaries({"tool": tools, "x": numbers, "y": numbers}),
    st.sampled_from([None, "garbage", [], ["obj1"], ["obj1", "x", 3.0], {"tool": "obj1"},
                     ["obj1", [1.0, 2.0]], [3, 1.0, 2.0]]),
)

SETTINGS = settings(max_examples=80, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@SETTINGS
@given(case=mutated_levels("spec"))
def test_extreme_puzzle_files_never_abort(worker, case):
    check_answer(worker.ask(case))


@SETTINGS
@given(case=mutated_levels("vt"))
def test_extreme_level_files_never_abort(worker, case):
    check_answer(worker.ask(case))


@SETTINGS
@given(action=actions, inside_world=st.booleans())
def test_extreme_actions_never_abort(worker, action, inside_world):
    check_answer(worker.ask({"kind": "action", "action": action, "inside_world": inside_world}))


@settings(max_examples=30, deadline=None, database=None)
@given(max_time=st.none() | numbers, clock_step=st.none() | numbers)
def test_extreme_time_arguments_never_abort(worker, max_time, clock_step):
    check_answer(worker.ask({"kind": "arguments", "max_time": max_time,
                             "clock_step": clock_step}))


@pytest.mark.parametrize("path, value, field", [
    (("world", "objects", "Ball", "radius"), 1e200, "ball.radius"),
    (("world", "objects", "Ball", "density"), 1e308, "ball.density"),
    (("world", "dims"), [1e12, 600], "world.width"),
])
def test_the_reported_aborts_are_one_line_errors(worker, path, value, field):
    data = copy.deepcopy(VT_DICT)
    _set(data, path, value)
    answer = worker.ask({"kind": "vt", "data": data})
    assert answer["error"] == "PuzzleFormatError" and "\n" not in answer["message"], answer
    assert "case.json" in answer["message"] and field in answer["message"]


def test_a_far_placement_outside_the_world_rule_is_illegal_not_an_abort(worker):
    answer = worker.ask({"kind": "action", "action": ["obj1", 1e300, 1e300],
                         "inside_world": False})
    assert answer == {"ran": ["False", "False", "illegal"]}


@pytest.mark.parametrize("ball", [{"density": math.inf}, {"density": math.nan}, {"density": -1.0},
                                  {"density": 1e308}, {"radius": 1e200}, {"radius": 1e-200}])
def test_an_unvalidated_body_is_refused_before_chipmunk(worker, ball):
    answer = worker.ask({"kind": "unvalidated", "ball": ball})
    assert answer["error"] == "PuzzleFormatError", answer
    assert "object 'Ball'" in answer["message"] and "\n" not in answer["message"]
