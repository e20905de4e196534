"""A digest of full-precision trajectories, to compare pymunk releases bit for bit.

Runs 15 seeded random placements on each original level and hashes the recorded positions and
angles of the legal ones. Run it under several pymunk releases (see docs/engine.md):

    python -m benchmarks.trajectory_digest
"""

import hashlib

import numpy as np
import pymunk

from benchmarks.common import levels
from puzzles.families.vt.library import load_puzzle


def main() -> None:
    digest = hashlib.sha256()
    rng = np.random.default_rng(1)
    legal = 0
    for level in levels():
        puzzle = load_puzzle(level)
        for _ in range(15):
            r = puzzle.run((puzzle.tool_names[rng.integers(3)], *rng.uniform(1, 599, 2)))
            if r.legal:
                legal += 1
                digest.update(r.positions.tobytes())
                digest.update(r.angles.tobytes())
    print(f"pymunk {pymunk.version}: {legal} legal rollouts, digest {digest.hexdigest()[:16]}")


if __name__ == "__main__":
    main()
