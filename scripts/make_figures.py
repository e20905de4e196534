"""Regenerate the pictures in docs/img/ that show the puzzles.

python scripts/make_figures.py
"""

from __future__ import annotations

from pathlib import Path

from PIL import Image, ImageDraw

from puzzles.families.vt.library import ORIGINAL_LEVELS, load_puzzle
from puzzles.render import draw_scene, render_puzzle, render_rollout

OUT = Path(__file__).resolve().parents[1] / "docs" / "img"


def contact_sheet(names: list[str], scale: float = 0.25, columns: int = 5) -> Image.Image:
    tiles = [draw_scene(load_puzzle(n).spec, scale=scale) for n in names]
    w, h = tiles[0].size
    rows = -(-len(tiles) // columns)
    sheet = Image.new("RGB", (columns * (w + 4) - 4, rows * (h + 18)), "white")
    draw = ImageDraw.Draw(sheet)
    for i, (name, tile) in enumerate(zip(names, tiles)):
        x, y = (i % columns) * (w + 4), (i // columns) * (h + 18)
        draw.text((x + 2, y), name, fill="black")
        sheet.paste(tile, (x, y + 14))
    return sheet


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    contact_sheet(list(ORIGINAL_LEVELS)).save(OUT / "levels.png")
    basic = load_puzzle("Basic")
    render_puzzle(basic, OUT / "basic.png")
    render_rollout(basic, basic.run(("obj1", 90, 400)), OUT / "basic_run.gif")


if __name__ == "__main__":
    main()
