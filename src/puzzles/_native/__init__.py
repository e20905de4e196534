r"""The optional native (C, cffi) fast paths of ``puzzles``, and the one switch for all of them.

Three cffi modules live here, each built by ``setup.py`` from the C source beside it:

* ``_collision_noise``: the mental simulator's collision-noise callback
  (:func:`puzzles.noise.collision_noise`);
* ``_shape_query``: the placement probes' overlap count and the solids a shape touches
  (:mod:`puzzles.probes`);
* ``_body_states``: a rollout's per-step body reads and its clock-step loop
  (:mod:`puzzles.stepping`).

They reach Chipmunk through function pointers taken from pymunk's own compiled module at run
time (:func:`chipmunk_function`), so they link against nothing but libm. Without a C compiler
the package installs without them, and the Python paths give the same results, more slowly.

**The switch.** A native path is used where its module was built and the path is preferred
(:func:`enabled`). Every path is preferred unless the environment variable ``PUZZLES_NATIVE``
is ``0`` when ``puzzles`` is first imported; :func:`prefer_native` switches all paths, or the
named ones (:data:`PATHS`), for a block, e.g. to time the native and Python paths side by side.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from importlib import import_module
from types import ModuleType
from typing import Any

from pymunk._chipmunk import ffi as _cp_ffi
from pymunk._chipmunk import lib as _cp

__all__ = ["MODULES", "PATHS", "chipmunk_function", "enabled", "load", "prefer_native",
           "void_pointer"]

MODULES = ("_body_states", "_collision_noise", "_shape_query")
"""The compiled modules of this package, by name."""

PATHS = ("body_reads", "collision_noise", "rollout_loop", "shape_query")
r"""The native paths the switch knows: a rollout's body reads (``_body_states``; without them
the clock-step loop runs in Python too), its clock-step loop (``_body_states``), the collision
noise callback (``_collision_noise``) and the shape queries (``_shape_query``)."""

ENVIRONMENT = "PUZZLES_NATIVE"
"""The environment variable that, set to ``0``, turns every native path off (``1``: on)."""


def _from_environment() -> bool:
    value = os.environ.get(ENVIRONMENT, "1").strip()
    if value not in ("0", "1"):
        raise ValueError(f"environment variable {ENVIRONMENT} must be 0 or 1, got {value!r}")
    return value == "1"


_PREFERRED = dict.fromkeys(PATHS, _from_environment())


def load(name: str) -> ModuleType | None:
    r"""The compiled module ``puzzles._native.<name>`` (one of :data:`MODULES`), or ``None``
    where it was not built.

    Raises:
        ValueError: ``name`` is not one of :data:`MODULES`.
    """
    if name not in MODULES:
        raise ValueError(f"unknown native module {name!r}; modules are {list(MODULES)}")
    try:
        return import_module(f"{__name__}.{name}")
    except ImportError:  # pragma: no cover - a source tree that was never built
        return None


def _checked(paths: tuple[str, ...]) -> tuple[str, ...]:
    unknown = [p for p in paths if p not in _PREFERRED]
    if unknown:
        raise ValueError(f"unknown native path {unknown[0]!r}; paths are {list(PATHS)}")
    return paths or PATHS


def enabled(path: str) -> bool:
    r"""Whether the native ``path`` (one of :data:`PATHS`) is preferred where it was built.

    Raises:
        ValueError: ``path`` is not one of :data:`PATHS`.
    """
    return _PREFERRED[_checked((path,))[0]]


@contextmanager
def prefer_native(enabled: bool, *paths: str) -> Iterator[None]:
    r"""Within the block, the native ``paths`` (default: all of :data:`PATHS`) are used, where
    built, only if ``enabled``. The results are the same either way; only the time differs.

    Raises:
        ValueError: a path that is not one of :data:`PATHS`.
    """
    chosen = _checked(paths)
    previous = {p: _PREFERRED[p] for p in chosen}
    _PREFERRED.update(dict.fromkeys(chosen, bool(enabled)))
    try:
        yield
    finally:
        _PREFERRED.update(previous)


def void_pointer(module: ModuleType, cdata: Any) -> Any:
    r"""A pymunk cdata pointer (a space, shape or body handle) as a ``void *`` of ``module``'s
    own ffi."""
    return module.ffi.cast("void *", int(_cp_ffi.cast("uintptr_t", cdata)))


def chipmunk_function(module: ModuleType, name: str) -> Any:
    r"""Chipmunk's function ``name``, from pymunk's compiled module, as a ``void *`` of
    ``module``'s ffi."""
    return void_pointer(module, _cp_ffi.addressof(_cp, name))
