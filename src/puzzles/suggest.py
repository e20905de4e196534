r"""Did-you-mean hints for misspelled names (levels, agents, families, config fields).

:func:`did_you_mean` compares case-insensitively with :func:`difflib.get_close_matches`, so
``basic`` finds ``Basic``, and numbers by their value, so ``00007:8`` finds ``00007:008``.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable, Sequence

__all__ = ["close_names", "did_you_mean", "suggestion"]


def close_names(name: str, choices: Iterable[str], n: int = 3, cutoff: float = 0.6) -> list[str]:
    r"""Up to ``n`` of ``choices`` closest to ``name`` (ignoring case, numbers compared by
    value), best first.

    Args:
        name: the name given.
        choices: the names that exist.
        n: the most names returned.
        cutoff: the least similarity (:class:`difflib.SequenceMatcher` ratio, 0 to 1).

    Returns:
        The close names as spelled in ``choices``; empty if none is close.
    """
    by_folded: dict[str, str] = {}
    for choice in choices:
        by_folded.setdefault(_folded(choice), choice)
    found = difflib.get_close_matches(_folded(name), list(by_folded), n=n, cutoff=cutoff)
    return [by_folded[f] for f in found]


def _folded(name: str) -> str:
    r"""``name`` as compared: case folded, and numbers zero-padded so that they compare by value
    (``00007:8`` is ``00007:008``)."""
    return re.sub(r"\d+", lambda m: m.group().zfill(8), name.casefold())


def did_you_mean(name: str, choices: Iterable[str]) -> str:
    r"""``" (did you mean 'Basic'?)"`` (or ``" (did you mean 'a' or 'b'?)"``) for the names of
    ``choices`` close to ``name``, to follow the name in an error message; ``""`` if none is
    close."""
    return suggestion(close_names(name, choices))


def suggestion(found: Sequence[str]) -> str:
    r"""``" (did you mean 'a' or 'b'?)"`` for the names ``found``; ``""`` for none."""
    if not found:
        return ""
    quoted = [repr(f) for f in found]
    listed = quoted[0] if len(quoted) == 1 else f"{', '.join(quoted[:-1])} or {quoted[-1]}"
    return f" (did you mean {listed}?)"
