r"""Validation of config fields, with errors that name the config and the field."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["check_choice", "check_int", "check_real"]


def _bad(where: str, rule: str, value: Any) -> ValueError:
    return ValueError(f"{where} must be {rule}, got {value!r}")


def check_int(where: str, value: Any, low: int = 1, allow_none: bool = False) -> int | None:
    r"""An integer ``>= low`` (or ``None`` if allowed), as a plain ``int``.

    Raises:
        ValueError: naming ``where`` (e.g. ``"SSUPConfig.n_sims"``).
    """
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        rule = f"an integer >= {low}" + (" or None" if allow_none else "")
        raise _bad(where, rule, value)
    return int(value)


def check_real(where: str, value: Any, low: float = 0.0, high: float = math.inf, *,
               strict: bool = False, finite: bool = True, allow_none: bool = False
               ) -> float | None:
    r"""A real number in ``[low, high]`` (``(low, high]`` if ``strict``), as a plain ``float``.

    Raises:
        ValueError: naming ``where``.
    """
    if value is None and allow_none:
        return None
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    ok = ok and not math.isnan(value) and (math.isfinite(value) or not finite)
    ok = ok and (value > low if strict else value >= low) and value <= high
    if not ok:
        lo = f"> {low}" if strict else f">= {low}"
        rule = ("a finite number " if finite else "a number ") + lo + \
            (f" and <= {high}" if high != math.inf else "") + (" or None" if allow_none else "")
        raise _bad(where, rule, value)
    return float(value)


def check_choice(where: str, value: Any, choices: tuple) -> Any:
    r"""One of ``choices``.

    Raises:
        ValueError: naming ``where`` and the choices.
    """
    if value not in choices:
        raise _bad(where, f"one of {choices}", value)
    return value
