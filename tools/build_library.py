"""Rebuild the puzzle library in src/puzzles/families/vt/levels/ from the reference level files.

    python tools/build_library.py [--reference ../shared/reference]

Writes the 20 original levels (Launch_B with the tools named as in the logged data) and every
variation built from the reference templates, all in the project's own format.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from vt_variations import build_reference_variations  # tools/ is the script's folder

from puzzles import load_vt_level, save_spec
from puzzles.families.vt.library import LIBRARY, ORIGINAL_LEVELS, reference_dir


def build_originals(ref: Path) -> None:
    out = LIBRARY / "original"
    out.mkdir(parents=True, exist_ok=True)
    levels = ref / "virtual-tools-backbone" / "virtualtools" / "trials" / "Original"
    for name in ORIGINAL_LEVELS:
        path = levels / f"{name}.json"
        if name == "Launch_B":
            path = ref / "vt-outcomes" / "Launch_B.corrected.json"
        save_spec(load_vt_level(path, name=name), out / f"{name}.json")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", type=Path, default=None)
    args = ap.parse_args()
    ref = args.reference or reference_dir()
    if ref is None:
        raise SystemExit("reference data not found: pass --reference")
    build_originals(ref)
    build_reference_variations(ref, LIBRARY / "variations")


if __name__ == "__main__":
    main()
