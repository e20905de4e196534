r"""The physics of Virtual Tools: the reference engine's world, clock and placement rule.

The values are those of virtual-tools-backbone (pymunk 6.4.0), which the engine reproduces
exactly with them (``docs/engine.md``): a 600 x 600 px world, gravity 200 px/s^2, 0.01 s
substeps, a 0.1 s clock whose steps run the reference's 11 substeps (the remainder rule),
a 20 s time limit, bodies asleep after 5 s idle, and tools legal strictly inside the world and
overlapping nothing, sensors included, after a 1e-6 s step per part; the tool's body is
``"PLACED"``.
"""

from __future__ import annotations

from puzzles.physics import Physics, PlacementRule

__all__ = ["TOOL_NAME", "VT_PHYSICS", "VT_WORLD"]

TOOL_NAME = "PLACED"
"""The placed tool's body name in Virtual Tools rollouts."""

VT_WORLD = {"width": 600.0, "height": 600.0, "gravity": 200.0, "substep": 0.01}
"""The world a level file's missing ``dims``, ``gravity`` and ``bts`` stand for."""

VT_PHYSICS = Physics(
    clock_step=0.1,
    max_time=20.0,
    substep_rule="remainder",
    sleep_threshold=5.0,
    placement=PlacementRule(check_step=1e-6, inside_world=True, sensors_block=True,
                            name=TOOL_NAME),
)
"""The run rules of every Virtual Tools level."""
