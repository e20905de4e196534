r"""Mental simulation as Causal-PIK and SSUP both configure it: one shared config section.

An agent imagines outcomes in a noisy copy of the puzzle (:class:`puzzles.noise.MentalSimulator`)
and scores them (:func:`puzzles.score.mental_score`). :class:`MentalConfig` holds every knob of
that: the noise, when a rollout may stop early, how many noisy worlds an episode draws from and
how coarse its physics steps are.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from pik_kernel.agents.checks import check_int
from puzzles.noise import MentalSimulator, NoiseParams
from puzzles.puzzle import Puzzle
from puzzles.rollout import SettleRule

__all__ = ["MentalConfig", "mental_noise"]


def mental_noise() -> NoiseParams:
    r"""The agents' default mental noise: SSUP's, with the position noise halved (2.5 px for
    static groups and for moving objects)."""
    return replace(NoiseParams(), position_static=2.5, position_moving=2.5)


@dataclass(frozen=True)
class MentalConfig:
    r"""How an agent imagines: the noisy mental simulator's settings.

    Attributes:
        noise: the simulator's noise (:class:`~puzzles.noise.NoiseParams`); default SSUP's with
            the position noise halved (:func:`mental_noise`).
        settle: stop a rollout's physics once every body has been still for a while
            (:class:`~puzzles.rollout.SettleRule`; ``None``: run to the time limit). Collision
            noise keeps resting contacts from ever sleeping, so without it most imagined
            failures run the full time limit.
        scene_pool: draw the noisy worlds from a pool of this many per episode (each built
            once) instead of fresh ones; ``None``: fresh worlds. How an agent draws from the
            pool is the agent's (Causal-PIK: in turn; SSUP: at random).
        substep_factor: imagine with physics steps this many times as long as the true
            world's, at the same pace of imagined time (1: the true world's steps). Cheaper
            rollouts, a coarser model: contacts resolve less exactly and collision noise is
            drawn at fewer steps.

    Raises:
        ValueError: a field of the wrong kind (names the field).
    """

    noise: NoiseParams = field(default_factory=mental_noise)
    settle: SettleRule | None = field(default_factory=SettleRule)
    scene_pool: int | None = None
    substep_factor: int = 1

    def __post_init__(self) -> None:
        if not isinstance(self.noise, NoiseParams):
            raise ValueError(f"MentalConfig.noise must be a NoiseParams, got {self.noise!r}")
        object.__setattr__(self, "settle", SettleRule.coerce(self.settle, "MentalConfig.settle"))
        object.__setattr__(self, "scene_pool", check_int("MentalConfig.scene_pool",
                                                         self.scene_pool, allow_none=True))
        object.__setattr__(self, "substep_factor", check_int("MentalConfig.substep_factor",
                                                             self.substep_factor))

    def simulator(self, puzzle: Puzzle, seed: int) -> MentalSimulator:
        r"""The episode's mental simulator of ``puzzle``."""
        return MentalSimulator(puzzle, self.noise, seed=seed, settle=self.settle,
                               substep_factor=self.substep_factor)
