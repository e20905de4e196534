"""Deprecated alias of :mod:`puzzles.snap` (kept for one release)."""

from puzzles._deprecated import alias_module

alias_module(__name__, "puzzles.snap")
