"""Reading and writing the Virtual Tools level-file format (virtual-tools-backbone JSON).

A level file has top-level ``world``, ``tools``, ``toolNames`` and ``sucText``; ``world`` holds
``dims``, ``bts``, ``gravity``, ``defaults``, ``objects`` (``Poly``, ``Ball``, ``Segment``,
``Container``, ``Goal``, ``Compound``; density 0 means static), ``blocks`` (no-placement zones),
``gcond`` and optionally ``white`` (placement hints). Missing ``dims``, ``gravity`` and ``bts``
take the game's values (:data:`~puzzles.families.vt.physics.VT_WORLD`), and a loaded level runs
under :data:`~puzzles.families.vt.physics.VT_PHYSICS` (the file format has no field for it).

Reading validates as :func:`~puzzles.spec.parse_spec` does (the same bounds, ``docs/format.md``):
every error is a :class:`~puzzles.spec.PuzzleFormatError` naming the file and the field.
:func:`is_vt_level` tells the two formats apart (:func:`puzzles.levels.load_level` reads either).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from puzzles.families.vt.physics import VT_PHYSICS, VT_WORLD
from puzzles.spec import (
    ANY,
    Defaults,
    InGoal,
    PuzzleFormatError,
    PuzzleSpec,
    Touch,
    parse_spec,
    read_json,
)

VT_TOP_KEYS = ("toolNames", "sucText")
"""Top-level keys only a Virtual Tools level file has (the project's format forbids them)."""
VT_WORLD_KEYS = ("objects", "gcond", "blocks", "dims", "bts")
"""Keys of ``world`` only a Virtual Tools level file has (the project's ``world`` forbids them)."""


def is_vt_level(data: Any) -> bool:
    r"""Whether ``data`` (a level file's JSON) is in the Virtual Tools format, not the project's.

    The formats share ``world`` and ``tools``; a key that only Virtual Tools has decides, since
    the project's format refuses unknown keys.
    """
    if not isinstance(data, dict):
        return False
    world = data.get("world")
    in_world = isinstance(world, dict) and any(k in world for k in VT_WORLD_KEYS)
    return in_world or any(k in data for k in VT_TOP_KEYS)


class _Fields:
    """Dictionary access whose errors name the file and the field path."""

    def __init__(self, data: Any, source: str, path: str):
        if not isinstance(data, dict):
            raise PuzzleFormatError(f"{source}: field '{path}' must be an object")
        self.data, self.source, self.path = data, source, path

    def __contains__(self, key: str) -> bool:
        return key in self.data

    def get(self, key: str, default: Any = None) -> Any:
        return self.data.get(key, default)

    def __getitem__(self, key: str) -> Any:
        if key not in self.data:
            raise PuzzleFormatError(f"{self.source}: missing field '{self._at(key)}'")
        return self.data[key]

    def sub(self, key: str) -> _Fields:
        return _Fields(self[key], self.source, self._at(key))

    def number(self, key: str, default: Any = None) -> float:
        value = self.data.get(key, default)
        try:
            return float(value)
        except (TypeError, ValueError):
            raise PuzzleFormatError(
                f"{self.source}: field '{self._at(key)}' must be a number, got {value!r}"
            ) from None

    def numbers(self, key: str, default: list[float]) -> list[float]:
        r"""A list of as many numbers as ``default`` has (which it is when the field is missing)."""
        values = self.data.get(key, default)
        if not isinstance(values, list) or len(values) != len(default):
            raise PuzzleFormatError(f"{self.source}: field '{self._at(key)}' must be a list of "
                                    f"{len(default)} numbers, got {values!r}")
        items = _Fields(dict(enumerate(values)), self.source, self._at(key))
        return [items.number(i) for i in range(len(values))]

    def names(self, key: str, default: Any = None) -> list[str]:
        r"""A list of names (strings)."""
        values = self[key] if default is None else self.data.get(key, default)
        if not (isinstance(values, list) and all(isinstance(v, str) for v in values)):
            raise PuzzleFormatError(f"{self.source}: field '{self._at(key)}' must be a list of "
                                    f"names, got {values!r}")
        return values

    def _at(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key


def _object_entry(name: str, o: _Fields, default_density: float) -> dict:
    density = o.number("density", default_density)
    common: dict[str, Any] = {
        "name": name,
        "dynamic": density != 0,
        "color": o.get("color", "black"),
    }
    if density != 0:
        common["density"] = density
    for key in ("friction", "elasticity"):
        if key in o:
            common[key] = o.number(key)
    kind = o["type"]
    if kind == "Poly":
        return {**common, "kind": "poly", "vertices": o["vertices"]}
    if kind == "Ball":
        return {**common, "kind": "ball", "center": o["position"], "radius": o["radius"]}
    if kind == "Segment":
        return {**common, "kind": "segment", "a": o["p1"], "b": o["p2"], "width": o["width"]}
    if kind == "Compound":
        return {**common, "kind": "compound", "polygons": o["polys"]}
    if kind == "Container":
        common["color"] = o.get("outerColor", "black")
        inner = o.get("innerColor", o.get("color"))
        return {
            **common,
            "kind": "container",
            "points": o["points"],
            "wall_width": o["width"],
            "inner_color": inner,
        }
    if kind == "Goal":
        return {
            "kind": "goal",
            "name": name,
            "vertices": o["vertices"],
            "color": o.get("color", "green"),
        }
    raise PuzzleFormatError(f"{o.source}: field '{o.path}.type': unknown object type {kind!r}")


def _goal_entry(g: _Fields) -> dict:
    kind = g["type"]
    duration = g.number("duration", 0)
    if kind == "SpecificInGoal":
        return {"kind": "in_goal", "goal": g["goal"], "objects": [g["obj"]], "duration": duration}
    if kind == "ManyInGoal":
        return {
            "kind": "in_goal",
            "goal": g["goal"],
            "objects": g.names("objlist"),
            "duration": duration,
        }
    if kind == "AnyInGoal":
        return {
            "kind": "in_goal",
            "goal": g["goal"],
            "any_object": True,
            "exclude": g.names("exclusions", []),
            "duration": duration,
        }
    if kind == "SpecificTouch":
        return {"kind": "touch", "objects": [g["goal"], g["obj"]], "duration": duration}
    if kind == "AnyTouch":
        return {"kind": "touch", "objects": [g["goal"], ANY], "duration": duration}
    raise PuzzleFormatError(f"{g.source}: field '{g.path}.type': unknown goal type {kind!r}")


def from_vt_dict(data: dict, name: str, source: str = "<dict>") -> PuzzleSpec:
    """Convert a Virtual Tools level dictionary into a :class:`PuzzleSpec`."""
    top = _Fields(data, source, "")
    w = top.sub("world")
    d = w.sub("defaults") if "defaults" in w else _Fields({}, source, "world.defaults")
    defaults = {
        "density": d.number("density", 1),
        "friction": d.number("friction", 0.5),
        "elasticity": d.number("elasticity", 0.5),
    }
    width, height = w.numbers("dims", [VT_WORLD["width"], VT_WORLD["height"]])
    world = {  # validated with the rest by parse_spec, so that errors name the file
        "width": width,
        "height": height,
        "gravity": w.number("gravity", VT_WORLD["gravity"]),
        "substep": w.number("bts", VT_WORLD["substep"]),
        "defaults": defaults,
    }
    objs = w.sub("objects")
    objects = [_object_entry(n, objs.sub(n), defaults["density"]) for n in objs.data]
    blocks = w.sub("blocks") if "blocks" in w else _Fields({}, source, "world.blocks")
    zones = [
        {"name": n, "vertices": b["vertices"], "color": b.get("color", "grey")}
        for n, b in ((n, blocks.sub(n)) for n in blocks.data)
    ]
    tools = top.sub("tools")
    order = top.names("toolNames", list(tools.data))
    hints = w.sub("white").get("vertices", []) if "white" in w else []
    spec = {
        "name": name,
        "description": top.get("sucText", ""),
        "world": world,
        "physics": VT_PHYSICS.model_dump(),
        "objects": objects,
        "zones": zones,
        "goal": _goal_entry(w.sub("gcond")),
        "tools": {t: tools[t] for t in order},
        "placement_hints": hints,
    }
    return parse_spec(spec, source=source)


def load_vt_level(path: str | Path, name: str | None = None) -> PuzzleSpec:
    r"""Load a Virtual Tools level file; the puzzle is named after the file unless ``name``.

    Raises:
        PuzzleFormatError: not a valid level file (a file in the project's format says so).
    """
    path = Path(path)
    data = read_json(path)
    if isinstance(data, dict) and "objects" in data and not is_vt_level(data):
        raise PuzzleFormatError(f"{path}: this is a level in the project's format, not a Virtual "
                                "Tools level; use load_spec/load_level")
    return from_vt_dict(data, name or path.stem, source=str(path))


def _vt_object(o, defaults: Defaults) -> dict:
    if o.kind == "goal":
        return {
            "type": "Goal",
            "color": o.color,
            "density": 0,
            "vertices": [list(v) for v in o.vertices],
        }
    out: dict[str, Any] = {"color": o.color}
    out["density"] = (o.density if o.density is not None else defaults.density) if o.dynamic else 0
    for key in ("friction", "elasticity"):
        if getattr(o, key) is not None:
            out[key] = getattr(o, key)
    if o.kind == "poly":
        return {"type": "Poly", **out, "vertices": [list(v) for v in o.vertices]}
    if o.kind == "ball":
        return {"type": "Ball", **out, "position": list(o.center), "radius": o.radius}
    if o.kind == "segment":
        return {"type": "Segment", **out, "p1": list(o.a), "p2": list(o.b), "width": o.width}
    if o.kind == "compound":
        return {"type": "Compound", **out, "polys": [[list(v) for v in p] for p in o.polygons]}
    out.pop("color")
    return {
        "type": "Container",
        "color": o.color,
        **out,
        "points": [list(p) for p in o.points],
        "width": o.wall_width,
        "innerColor": o.inner_color,
        "outerColor": o.color,
    }


def _vt_goal(g) -> dict:
    if isinstance(g, Touch):
        if g.objects[1] == ANY:
            return {"type": "AnyTouch", "goal": g.objects[0], "obj": "-", "duration": g.duration}
        return {
            "type": "SpecificTouch",
            "goal": g.objects[0],
            "obj": g.objects[1],
            "duration": g.duration,
        }
    assert isinstance(g, InGoal)
    if g.any_object:
        return {
            "type": "AnyInGoal",
            "goal": g.goal,
            "obj": "-",
            "exclusions": list(g.exclude),
            "duration": g.duration,
        }
    if len(g.objects) == 1:
        return {
            "type": "SpecificInGoal",
            "goal": g.goal,
            "obj": g.objects[0],
            "duration": g.duration,
        }
    return {
        "type": "ManyInGoal",
        "goal": g.goal,
        "objlist": list(g.objects),
        "duration": g.duration,
    }


def to_vt_dict(spec: PuzzleSpec) -> dict:
    r"""Convert a :class:`PuzzleSpec` into a Virtual Tools level dictionary.

    Raises:
        ValueError: the spec states physics other than Virtual Tools' (the format cannot
            store it).
    """
    if spec.physics is not None and spec.physics != VT_PHYSICS:
        raise ValueError(f"puzzle {spec.name!r}: the Virtual Tools format stores no physics and "
                         "its levels run under VT_PHYSICS; save it with save_spec instead")
    w = spec.world
    world: dict[str, Any] = {
        "dims": [w.width, w.height],
        "bts": w.substep,
        "gravity": w.gravity,
        "defaults": {**w.defaults.model_dump(), "color": "black", "bk_color": "white"},
        "objects": {o.name: _vt_object(o, w.defaults) for o in spec.objects},
        "blocks": {
            z.name: {"color": z.color, "vertices": [list(v) for v in z.vertices]}
            for z in spec.zones
        },
        "constraints": {},
        "gcond": _vt_goal(spec.goal),
    }
    if spec.placement_hints:
        world["white"] = {
            "color": "white",
            "vertices": [[list(v) for v in r] for r in spec.placement_hints],
        }
    return {
        "world": world,
        "tools": {t: [[list(v) for v in p] for p in parts] for t, parts in spec.tools.items()},
        "toolNames": spec.tool_names,
        "sucText": spec.description,
    }


def write_vt_level(spec: PuzzleSpec, path: str | Path) -> None:
    """Write a puzzle as a Virtual Tools level file."""
    import json

    Path(path).write_text(json.dumps(to_vt_dict(spec), indent=1) + "\n")
