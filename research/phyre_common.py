r"""What the PHYRE probes share: their command line and the actions they probe with."""

from __future__ import annotations

import argparse

import numpy as np

from puzzles.families.phyre import BallAction
from puzzles.puzzle import Puzzle


def parser(doc: str, split: bool = True, **numbers: float) -> argparse.ArgumentParser:
    r"""A parser described by ``doc``'s first line, with ``--split`` (a training fold by
    default; unless ``split`` is false), ``--tasks-per-template``, ``--seed`` and ``--NAME``
    for each number given (its default and type)."""
    ap = argparse.ArgumentParser(description=doc.split("\n")[0])
    if split:
        ap.add_argument("--split", default="cross:0:train")
    ap.add_argument("--tasks-per-template", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    for name, default in numbers.items():
        ap.add_argument(f"--{name.replace('_', '-')}", type=type(default), default=default)
    return ap


def draws(puzzle: Puzzle, n: int, rng: np.random.Generator) -> list[BallAction]:
    r"""``n`` legal actions: half from the ball object prior, half uniform."""
    space = puzzle.action_space
    prior = space.default_prior().sample_many(puzzle, n - n // 2, rng)
    return prior + [space.sample_legal(rng) for _ in range(n // 2)]


def nudged(puzzle: Puzzle, action: BallAction, px: float,
           rng: np.random.Generator) -> BallAction | None:
    r"""``action`` moved by up to ``px`` pixels in centre and radius (uniform per coordinate),
    or ``None`` if that is not legal."""
    d = rng.uniform(-px, px, 3)
    b = BallAction(action.x + d[0] / 255, action.y + d[1] / 255, action.r + d[2] / 30)
    return b if puzzle.action_space.is_legal(b) else None
