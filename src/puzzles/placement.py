"""Deprecated alias of :mod:`puzzles.families.vt.placement` (kept for one release)."""

from puzzles._deprecated import alias_module

alias_module(__name__, "puzzles.families.vt.placement")
