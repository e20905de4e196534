"""The exported PHYRE data: 2,500 BALL tasks in the puzzle format and PHYRE's folds."""

import gzip
import json
import re
from functools import cache, lru_cache
from pathlib import Path

import pytest

import puzzles
from puzzles.spec import parse_spec

DATA = Path(puzzles.__file__).parent / "families" / "phyre" / "data"
TEMPLATES = [f"{t:05d}" for t in range(25)]
COLOURS = ("white", "red", "green", "blue", "purple", "gray", "black")


@cache
def _read(path: Path) -> dict:
    with gzip.open(path, "rt", encoding="utf-8") as f:
        return json.load(f)


def _tasks(template: str) -> dict:
    return _read(DATA / "tasks" / f"{template}.json.gz")


@lru_cache(maxsize=1)
def _all_ids() -> frozenset:
    return frozenset(t for tpl in TEMPLATES for t in _tasks(tpl)["tasks"])


def test_files_are_deterministic_gzip():
    files = [DATA / "tasks" / f"{t}.json.gz" for t in TEMPLATES] + [DATA / "folds.json.gz"]
    total = 0
    for path in files:
        head = path.read_bytes()[:10]
        assert head[:2] == b"\x1f\x8b" and head[4:8] == b"\0\0\0\0", f"{path}: mtime set"
        assert not head[3] & 0x08, f"{path}: file name in the gzip header"
        total += path.stat().st_size
    assert total < 2_000_000
    assert (DATA / "README.md").is_file() and (DATA / "NOTICE").is_file()


@pytest.mark.parametrize("template", TEMPLATES)
def test_every_task_parses(template):
    data = _tasks(template)
    assert data["format"] == "pik-phyre-tasks/1"
    assert data["phyre"] == "0.2.2" and data["template"] == template
    assert len(data["tasks"]) == 100
    assert list(data["tasks"]) == sorted(data["tasks"])
    for task_id, raw in data["tasks"].items():
        assert re.fullmatch(rf"{template}:\d{{3}}", task_id)
        spec = parse_spec(raw, source=task_id)
        assert spec.name == f"phyre:{task_id}"
        assert spec.world.width == spec.world.height == 256
        assert spec.world.gravity == 58.8 and spec.world.substep == 1 / 60
        assert spec.tools == {}
        for i, obj in enumerate(spec.objects):
            assert obj.name == f"{obj.color}{i}" and obj.color in COLOURS
            assert obj.density is None and obj.friction is None and obj.elasticity is None
        assert [o.name for o in spec.objects[:4]] == ["black0", "black1", "black2", "black3"]
        assert not any(o.dynamic for o in spec.objects[:4])
        assert spec.goal.kind == "touch" and spec.goal.duration == 3.0
        a, b = spec.goal.objects
        assert spec.object(a).color == "green" and spec.object(a).dynamic
        assert spec.object(b).color in ("blue", "purple")
        for obj in spec.objects:  # vertices counter-clockwise
            for poly in ([obj.vertices] if obj.kind == "poly" else
                         obj.polygons if obj.kind == "compound" else []):
                area = sum(x0 * y1 - x1 * y0
                           for (x0, y0), (x1, y1) in zip(poly, poly[1:] + poly[:1]))
                assert area > 0, (task_id, obj.name)


@lru_cache(maxsize=1)
def _folds() -> dict:
    data = _read(DATA / "folds.json.gz")
    assert data["format"] == "pik-phyre-folds/1" and data["phyre"] == "0.2.2"
    return data["folds"]


@pytest.mark.parametrize("setup", ["ball_cross_template", "ball_within_template"])
def test_folds(setup):
    folds = _folds()[setup]
    assert sorted(folds, key=int) == [str(s) for s in range(10)]
    every = _all_ids()
    for seed, fold in folds.items():
        parts = {k: set(fold[k]) for k in ("train", "dev", "test")}
        assert all(len(parts[k]) == len(fold[k]) > 0 for k in parts), (seed, "repeated ids")
        assert not parts["train"] & parts["dev"]
        assert not parts["train"] & parts["test"]
        assert not parts["dev"] & parts["test"]
        assert parts["train"] | parts["dev"] | parts["test"] == every
        if setup == "ball_cross_template":
            templates = {k: {t.split(":")[0] for t in v} for k, v in parts.items()}
            assert not templates["test"] & (templates["train"] | templates["dev"]), seed


def test_fold_setups():
    assert set(_folds()) == {"ball_cross_template", "ball_within_template"}
