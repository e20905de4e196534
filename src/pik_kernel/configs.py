r"""Nested, frozen agent configs, and the flat field names they had before.

An agent's config is a frozen dataclass of sections (themselves frozen dataclasses). Every field
of a section can also be set by its own name (:func:`replace_flat`, ``Config.of(**fields)``),
which is how configs were written before the sections existed; a config class may map older
names that differ (``RENAMED = {"effect_noise": "effects.noise"}``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, TypeVar

__all__ = ["field_path", "flat_fields", "replace_flat"]

C = TypeVar("C")


def flat_fields(config_type: type) -> dict[str, str]:
    r"""``{field: section}`` for every field of every section of ``config_type``."""
    out: dict[str, str] = {}
    for section in dataclasses.fields(config_type):
        sub = section.default_factory() if section.default_factory is not dataclasses.MISSING \
            else section.default
        if dataclasses.is_dataclass(sub):
            for f in dataclasses.fields(sub):
                out.setdefault(f.name, section.name)
    return out


def field_path(config_type: type, name: str) -> tuple[str, str] | None:
    r"""``(section, field)`` that a field given by its own (or older, ``RENAMED``) name sets,
    or ``None`` if no section has it."""
    renamed = getattr(config_type, "RENAMED", {})
    if name in renamed:
        section, field = renamed[name].split(".")
        return section, field
    section = flat_fields(config_type).get(name)
    return None if section is None else (section, name)


def replace_flat(config: C, values: Mapping[str, Any]) -> C:
    r"""``config`` with fields set by name: section names take a section (or a dict of its
    fields), other names go to the section that holds them (:func:`flat_fields`).

    Raises:
        ValueError: a name that no section has (the message lists the sections).
    """
    sections: dict[str, dict[str, Any]] = {}
    top: dict[str, Any] = {}
    names = {f.name for f in dataclasses.fields(config)}
    for key, value in values.items():
        path = field_path(type(config), key)
        if key in names and path is None:
            top[key] = value
        elif path is not None:
            sections.setdefault(path[0], {})[path[1]] = value
        else:
            raise ValueError(f"{type(config).__name__} has no field {key!r}; sections are "
                             f"{sorted(names)}")
    for name, value in list(top.items()):
        if isinstance(value, Mapping):  # a section given as a dict of its fields
            top[name] = dataclasses.replace(getattr(config, name), **value)
    for name, fields in sections.items():
        base = top.get(name, getattr(config, name))
        top[name] = dataclasses.replace(base, **fields)
    return dataclasses.replace(config, **top)
