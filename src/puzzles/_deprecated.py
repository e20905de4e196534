"""Old import paths kept for one release: the module becomes its new home, with a warning."""

from __future__ import annotations

import importlib
import sys
import warnings


def alias_module(old: str, new: str) -> None:
    r"""Make module ``old`` the module ``new`` (every attribute, private ones included) and warn
    once that ``old`` is deprecated."""
    warnings.warn(f"{old} is deprecated; import {new} instead", DeprecationWarning, stacklevel=3)
    sys.modules[old] = importlib.import_module(new)
