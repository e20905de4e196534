r"""A noisy "mental simulator": the SSUP noise model on top of the faithful engine.

The model follows the reference engine's ``noisify_world`` (virtual-tools-backbone,
``virtualtools/world/noisyworld.py``) and the defaults of SSUP (Allen et al. 2020, PNAS); the
code is our own. One noisy sample of a scene has two parts:

* **scene noise** (:mod:`puzzles.noise.scene`): a noisy :class:`~puzzles.spec.PuzzleSpec`
  (:func:`noisy_spec`), drawn once per sample: gravity, materials, and the positions of static
  groups and of moving objects;
* **collision noise** (:mod:`puzzles.noise.collisions`): an ``on_build`` hook
  (:func:`collision_noise`) that perturbs every contact's restitution and normal.

:class:`MentalSimulator` (:mod:`puzzles.noise.simulator`) draws the samples and runs them; its
noise levels are :class:`NoiseParams` (:mod:`puzzles.noise.params`). Every public name is
importable from here.
"""

from __future__ import annotations

from puzzles.noise.collisions import collision_noise
from puzzles.noise.params import NoiseParams
from puzzles.noise.scene import (
    MAX_MOVING_DRAWS,
    SceneContacts,
    border_walls,
    noisy_spec,
    scene_contacts,
    static_groups,
)
from puzzles.noise.simulator import MentalSimulator, coarser_physics, merged_substeps

__all__ = [
    "MAX_MOVING_DRAWS",
    "MentalSimulator",
    "NoiseParams",
    "SceneContacts",
    "border_walls",
    "coarser_physics",
    "collision_noise",
    "merged_substeps",
    "noisy_spec",
    "scene_contacts",
    "static_groups",
]
