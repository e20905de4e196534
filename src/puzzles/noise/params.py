r"""The noise levels of the mental simulator (:class:`NoiseParams`, SSUP's defaults)."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

__all__ = ["NoiseParams"]


@dataclass(frozen=True)
class NoiseParams:
    r"""Noise levels of the mental simulator (SSUP defaults).

    Attributes:
        position_static: sd (px) of the offset of each group of static objects.
        position_moving: sd (px) of the offset of each dynamic object.
        collision_direction: sd (rad) of the rotation of contact normals.
        collision_elasticity: sd of the additive noise on a contact's restitution.
        gravity: sd of the multiplicative factor (around 1) on gravity. SSUP fitted 0.1 to 0.2
            depending on the model variant; 0.1 is the default here.
        density: sd of the multiplicative factor on each dynamic object's density.
        friction: sd of the multiplicative factor on each object's friction.
        elasticity: sd of the multiplicative factor on each object's elasticity.

    Raises:
        ValueError: a level that is negative, infinite, NaN or not a number (names the field).
    """

    position_static: float = 5.0
    position_moving: float = 5.0
    collision_direction: float = 0.2
    collision_elasticity: float = 0.2
    gravity: float = 0.1
    density: float = 0.1
    friction: float = 0.1
    elasticity: float = 0.1

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            ok = isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(
                value, bool)
            if not ok or not math.isfinite(value) or value < 0:
                raise ValueError(
                    f"NoiseParams.{f.name} must be a non-negative finite number, got {value!r}")
            object.__setattr__(self, f.name, float(value))

    @classmethod
    def none(cls) -> NoiseParams:
        """No noise at all: the mental simulator is then the true simulator."""
        return cls(**{f.name: 0.0 for f in fields(cls)})

    @property
    def scene_noise(self) -> bool:
        """Whether any noise applies to the scene itself (everything but collisions)."""
        return any((self.position_static, self.position_moving, self.gravity, self.density,
                    self.friction, self.elasticity))

    @property
    def collision_noise(self) -> bool:
        """Whether collisions are noisy."""
        return self.collision_direction > 0 or self.collision_elasticity > 0
