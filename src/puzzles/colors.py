r"""Colours of puzzle objects: the colour words a palette gives, checked when a puzzle loads.

A colour in a puzzle file is a colour word, any other colour name Pillow knows (``"#rrggbb"``
too), an RGB(A) list, or ``"none"`` (not drawn). A *palette* maps colour words to RGB: the
engine's default is :data:`VT_COLORS`, the pygame colours the reference Virtual Tools engine
draws with; a family may draw its words in colours of its own
(:attr:`Family.palette <puzzles.families.base.Family.palette>`).

Pillow is imported only for a name that is no palette word, so that loading a puzzle whose
colours are words does not load the imaging library.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["RGBA", "VT_COLORS", "Palette", "check_color", "to_rgba"]

RGBA = tuple[int, int, int, int]
Palette = Mapping[str, tuple[int, int, int]]

#: The reference engine's colours (pygame's named colours) for the words level files use.
VT_COLORS: dict[str, tuple[int, int, int]] = {
    "black": (0, 0, 0),
    "white": (255, 255, 255),
    "red": (255, 0, 0),
    "green": (0, 255, 0),
    "blue": (0, 0, 255),
    "yellow": (255, 255, 0),
    "purple": (160, 32, 240),
    "orange": (255, 165, 0),
    "grey": (190, 190, 190),
    "gray": (190, 190, 190),
    "lightgrey": (211, 211, 211),
    "lightgray": (211, 211, 211),
    "darkgrey": (169, 169, 169),
    "darkgray": (169, 169, 169),
}


def _pillow_rgb(name: str) -> tuple[int, ...]:
    """The RGB(A) Pillow gives a colour name (ValueError for one it does not know)."""
    from PIL import ImageColor  # only here: see the module docstring

    return ImageColor.getrgb(name)


def to_rgba(color: Any, alpha: float = 1.0, palette: Palette | None = None) -> RGBA | None:
    r"""An RGBA tuple for a colour word or RGB(A) tuple, ``None`` for ``"none"``/``None``.

    Args:
        color: a colour word of ``palette``, a Pillow colour name or an RGB(A) tuple.
        alpha: opacity multiplier in ``[0, 1]``.
        palette: colour words (default :data:`VT_COLORS`).
    """
    if color is None:
        return None
    if isinstance(color, str):
        word = color.strip().lower()
        if word in ("none", "", "transparent"):
            return None
        rgb = (VT_COLORS if palette is None else palette).get(word) or _pillow_rgb(word)
    else:
        rgb = tuple(int(c) for c in color)
    a = rgb[3] if len(rgb) == 4 else 255
    return (rgb[0], rgb[1], rgb[2], int(round(a * alpha)))


def check_color(color: Any) -> Any:
    r"""``color`` itself if :func:`to_rgba` can draw it (the check puzzle files get at load).

    Raises:
        ValueError: a colour drawing does not know (names it).
    """
    try:
        to_rgba(color)
    except (ValueError, TypeError, IndexError):
        raise ValueError(f"unknown colour {color!r}: use a Virtual Tools colour word, a Pillow "
                         "colour name ('#rrggbb' too), 'none' or an RGB(A) list") from None
    return color
