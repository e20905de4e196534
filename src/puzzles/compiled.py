r"""The optional compiled parts of ``puzzles``: cffi modules built by ``setup.py``.

``_collision_noise`` (the mental simulator's collision noise), ``_shape_query`` (the placement
probes' overlap count) and ``_body_states`` (a rollout's per-step body reads) reach Chipmunk
through function pointers taken from pymunk's own compiled module at run time, so they link
against nothing but libm. Without a C compiler the package installs without them, and the
Python paths give the same results, more slowly.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from importlib import import_module
from types import ModuleType
from typing import Any

from pymunk._chipmunk import ffi as _cp_ffi
from pymunk._chipmunk import lib as _cp

__all__ = ["Preference", "chipmunk_function", "load", "void_pointer"]


def load(name: str) -> ModuleType | None:
    r"""The compiled module ``puzzles.<name>``, or ``None`` where it was not built."""
    try:
        return import_module(f"puzzles.{name}")
    except ImportError:  # pragma: no cover - a source tree that was never built
        return None


def void_pointer(module: ModuleType, cdata: Any) -> Any:
    r"""A pymunk cdata pointer (a space, shape or body handle) as a ``void *`` of ``module``'s
    own ffi."""
    return module.ffi.cast("void *", int(_cp_ffi.cast("uintptr_t", cdata)))


def chipmunk_function(module: ModuleType, name: str) -> Any:
    r"""Chipmunk's function ``name``, from pymunk's compiled module, as a ``void *`` of
    ``module``'s ffi."""
    return void_pointer(module, _cp_ffi.addressof(_cp, name))


class Preference:
    r"""Whether a compiled path is used where it was built (``enabled``, default ``True``);
    :meth:`prefer` switches it for a block, e.g. to time the two paths side by side."""

    def __init__(self) -> None:
        self.enabled = True

    @contextmanager
    def prefer(self, enabled: bool) -> Iterator[None]:
        previous, self.enabled = self.enabled, bool(enabled)
        try:
            yield
        finally:
            self.enabled = previous
