r"""Benchmark families as a registry: a family is a folder here plus one entry in
:data:`FAMILIES`.

    from puzzles.families import get_family

    vt = get_family("vt")
    vt.puzzle_names("test")          # the 20 original Virtual Tools levels
    puzzle = vt.load_puzzle("Basic")

:func:`load_puzzle` takes a name of any family: ``"FAMILY:NAME"`` (``"phyre:00007:008"``,
``"vt:Basic"``) or a bare Virtual Tools name (``"Basic"``); :func:`puzzles.load_puzzle` is it.

An entry is ``"module:attribute"`` (imported on first use) or a :class:`~.base.Family`;
:func:`register_family` adds one at run time (a test's tiny family, a user's own benchmark);
such an entry exists in its own process only, so parallel workers need ``"module:attribute"``
instead (see :func:`pik_kernel.bench.levels.get_family`).
"""

from __future__ import annotations

import importlib

from puzzles.families.base import Family, UnknownPuzzleError
from puzzles.puzzle import Puzzle
from puzzles.suggest import did_you_mean

__all__ = ["DEFAULT_FAMILY", "FAMILIES", "Family", "UnknownPuzzleError", "get_family",
           "load_puzzle", "register_family", "split_name"]

FAMILIES: dict[str, str | Family] = {
    "vt": "puzzles.families.vt:FAMILY",
    "phyre": "puzzles.families.phyre:FAMILY",
    "phyre-real": "puzzles.families.phyre.real:FAMILY",
}

DEFAULT_FAMILY = "vt"
"""The family of a puzzle name without a family prefix (:func:`load_puzzle`)."""


def register_family(family: Family, replace: bool = False) -> Family:
    r"""Add ``family`` to the registry under ``family.name``.

    Raises:
        ValueError: the name is taken (and not ``replace``), or ``family`` is not a Family.
    """
    if not isinstance(family, Family):
        raise ValueError(f"not a Family: {family!r}")
    if family.name in FAMILIES and not replace:
        raise ValueError(f"a family named {family.name!r} is already registered")
    FAMILIES[family.name] = family
    return family


def _import(spec: str) -> Family:
    """The Family object ``"module:attribute"`` names (ValueError if it cannot be had)."""
    module, _, attr = spec.partition(":")
    try:
        found = getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as err:
        raise ValueError(f"cannot import family {spec!r}: {err}") from None
    if not isinstance(found, Family):
        raise ValueError(f"{spec!r} is not a puzzles.families.Family")
    return found


def get_family(name: str | Family) -> Family:
    r"""The family registered as ``name``, or the one ``"module:attribute"`` names (a
    :class:`Family` is returned as it is).

    Raises:
        ValueError: no such family (the message lists the registered ones), or one that cannot
            be imported.
    """
    if isinstance(name, Family):
        return name
    if ":" in name:
        return _import(name)
    entry = FAMILIES.get(name)
    if entry is None:
        raise ValueError(f"unknown family {name!r}{did_you_mean(name, FAMILIES)}; families "
                         f"are: {', '.join(FAMILIES)}")
    if isinstance(entry, str):
        entry = FAMILIES[name] = _import(entry)
    return entry


def split_name(name: str) -> tuple[str, str]:
    r"""``(family, name within it)`` of a puzzle name: ``"phyre:00007:008"`` is
    ``("phyre", "00007:008")``, ``"vt:Basic"`` and ``"Basic"`` are ``("vt", "Basic")``.

    The prefix before the first ``:`` is a family only if one of that name is registered
    (:data:`FAMILIES`); otherwise the whole name is :data:`DEFAULT_FAMILY`'s.
    """
    prefix, sep, rest = name.partition(":")
    if sep and prefix in FAMILIES:
        return prefix, rest
    return DEFAULT_FAMILY, name


def load_puzzle(name: str) -> Puzzle:
    r"""The puzzle of any registered family by a qualified name ``"FAMILY:NAME"``
    (``"phyre:00007:008"``, ``"vt:Basic"``) or a bare Virtual Tools name (``"Basic"``), with its
    family's physics and action space.

    Raises:
        UnknownPuzzleError: no such puzzle, or a prefix that is no registered family (one line
            naming the families; a bare name that another family has is suggested qualified).
        TypeError: ``name`` is not a string.
    """
    if not isinstance(name, str):
        raise TypeError(f"a puzzle name is a string such as 'phyre:00007:008' or 'Basic', got "
                        f"{type(name).__name__}")
    family, rest = split_name(name)
    try:
        return get_family(family).load_puzzle(rest)
    except UnknownPuzzleError as err:
        message = str(err)
    families = ", ".join(FAMILIES)
    prefix, sep, _ = name.partition(":")
    if sep and prefix not in FAMILIES:
        raise UnknownPuzzleError(f"no puzzle named {name!r}: {prefix!r} is no family; a "
                                 f"qualified name is FAMILY:NAME with FAMILY one of {families}"
                                 f"{_elsewhere(name)}") from None
    hint = _elsewhere(rest) if not sep else ""
    raise UnknownPuzzleError(f"{message}; the families are {families} (names FAMILY:NAME)"
                             f"{hint}") from None


def _elsewhere(name: str) -> str:
    """``"; did you mean 'phyre:...'?"`` if another family has ``name``, else ``""``."""
    for other in FAMILIES:
        if other == DEFAULT_FAMILY:
            continue
        try:
            if get_family(other).has_puzzle(name):
                return f"; did you mean {other + ':' + name!r}?"
        except (ValueError, KeyError, OSError):  # a family that cannot answer suggests nothing
            continue
    return ""
