"""Deprecated alias of :mod:`pik_kernel.effects` (kept for one release)."""

from puzzles._deprecated import alias_module

alias_module(__name__, "pik_kernel.effects")
