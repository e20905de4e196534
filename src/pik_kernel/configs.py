r"""Setting the sections of a nested, frozen agent config.

An agent's config is a frozen dataclass of sections (themselves frozen dataclasses, whose fields
may be frozen dataclasses again: a noise model, a prior). :func:`replace_sections` returns a
config with some of them changed, each given as an instance or as a mapping of its fields (the
JSON form ``pik-bench --config`` takes: ``{"deliberation": {"num_top": 3}}``). A field is only
ever set through its section: one name per knob.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, TypeVar

from puzzles.suggest import close_names, suggestion

__all__ = ["Sectioned", "UnknownFieldError", "replace_sections"]

C = TypeVar("C")


class UnknownFieldError(ValueError):
    r"""A config was given a field it does not have (the message names the field, where it
    was given, a close name if there is one, and the fields there are)."""


def _is_config(value: Any) -> bool:
    return dataclasses.is_dataclass(value) and not isinstance(value, type)


def _hint(config: Any, name: str) -> str:
    r"""Did-you-mean for an unknown field of ``config``: its own fields, and its sections'
    fields by their dotted names (``num_topp``: ``deliberation.num_top``)."""
    fields = [f.name for f in dataclasses.fields(config)]
    dotted = {f: f for f in fields}
    for section in fields:
        value = getattr(config, section)
        if _is_config(value):
            for f in dataclasses.fields(value):
                dotted.setdefault(f.name, f"{section}.{f.name}")
    return suggestion([dotted[f] for f in close_names(name, dotted)])


def replace_sections(config: C, values: Mapping[str, Any], where: str | None = None) -> C:
    r"""``config`` with fields replaced, recursively: a mapping given for a field that holds a
    frozen dataclass sets that dataclass's fields; anything else replaces the field (a JSON
    list becomes a tuple where the field holds a tuple).

    Args:
        config: a frozen dataclass (an agent config, or one of its sections).
        values: ``{field: value}``, e.g. ``{"mental": {"settle": None}}``.
        where: the name errors give ``config`` (default its class name).

    Returns:
        The new config (the dataclasses' own checks run on it).

    Raises:
        UnknownFieldError: a name ``config`` (or the section it is given for) has no field
            for; a field given outside its section is told its dotted name.
    """
    where = where or type(config).__name__
    names = {f.name for f in dataclasses.fields(config)}
    unknown = sorted(set(values) - names)
    if unknown:
        given = ", ".join(f"{u}{_hint(config, u)}" for u in unknown)
        raise UnknownFieldError(f"unknown config field(s) {given} of {where} "
                                f"({type(config).__name__}); fields are: "
                                f"{', '.join(sorted(names))}")
    return dataclasses.replace(config, **{k: _replaced(getattr(config, k), v, f"{where}.{k}")
                                          for k, v in values.items()})


def _replaced(current: Any, value: Any, where: str) -> Any:
    if _is_config(current) and isinstance(value, Mapping):
        return replace_sections(current, value, where)
    if isinstance(current, tuple) and isinstance(value, list):
        return tuple(value)
    return value


class Sectioned:
    r"""Mixin of an agent config made of sections: :meth:`of` builds the default config with
    some sections changed."""

    @classmethod
    def of(cls: type[C], **sections: Any) -> C:
        r"""The default config with sections changed, each given as a section or a mapping of
        its fields (``CausalPIKConfig.of(candidates={"num_candidates": 64})``; see
        :func:`replace_sections`)."""
        return replace_sections(cls(), sections)
