r"""The mental simulator: noisy rollouts of a puzzle, an agent's imperfect model of the world.

A sample is a noisy scene (:mod:`puzzles.noise.scene`) run with noisy collisions
(:mod:`puzzles.noise.collisions`). Random numbers come from one :class:`numpy.random.Generator`
per part. A :class:`MentalSimulator` sample seeded ``s`` derives both generators from
``SeedSequence([seed, s])``: the same seed gives the same rollout, and the same noisy *scene*
for every action (common random numbers; the collision noise then follows each run's contacts).
With :meth:`~puzzles.noise.params.NoiseParams.none` no random number is drawn, the spec is
returned unchanged and no handler is installed: the mental simulator is then exactly the true
simulator.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable
from typing import Any

import numpy as np

from puzzles.noise.collisions import collision_noise
from puzzles.noise.params import NoiseParams
from puzzles.noise.scene import MAX_MOVING_DRAWS, SceneContacts, noisy_spec, scene_contacts
from puzzles.puzzle import Puzzle
from puzzles.rollout import Rollout, SettleRule
from puzzles.spec import PuzzleSpec
from puzzles.world import Simulation

__all__ = ["MentalSimulator", "coarser_physics", "merged_substeps"]

def _noop(sim: Simulation) -> None:
    return None


def merged_substeps(substeps: list[float], factor: int) -> list[float]:
    r"""A clock step's physics ``substeps`` (s) merged ``factor`` at a time: ``ceil(n / factor)``
    equal steps that cover the same physics time as the ``n`` given ones."""
    n = -(-len(substeps) // factor)
    return [sum(substeps) / n] * n


def coarser_physics(factor: int) -> Callable[[Simulation], None]:
    r"""An ``on_build`` hook that runs a simulation's physics in steps ``factor`` times as long.

    Each clock step takes :func:`merged_substeps` of the world's substeps, so imagined time runs
    at the true world's pace while Chipmunk steps about ``1 / factor`` as often. Collision
    noise is drawn once per contact and step, so a coarser imagined world is also drawn
    fewer perturbations per second of its contacts. ``factor=1`` does nothing.
    """
    if factor == 1:
        return _noop

    def coarsen(sim: Simulation) -> None:
        sim.substeps = merged_substeps(sim.substeps, factor)

    return coarsen


def _chained(hooks: list[Callable[[Simulation], None]]) -> Callable[[Simulation], None] | None:
    """One ``on_build`` hook that calls ``hooks`` in order (``None`` for none)."""
    if len(hooks) < 2:
        return hooks[0] if hooks else None

    def build(sim: Simulation) -> None:
        for hook in hooks:
            hook(sim)

    return build


def _check_seed(seed: Any, what: str = "seed", low: int = 0) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < low:
        rule = "a non-negative integer" if low == 0 else f"an integer >= {low}"
        raise ValueError(f"{what} must be {rule}, got {seed!r}")
    return int(seed)


class MentalSimulator:
    r"""Noisy rollouts of a puzzle: an agent's imperfect internal model of the true world.

    Args:
        puzzle: the puzzle (its true spec is the noise-free scene).
        params: noise levels.
        seed: selects the family of noise samples; sample ``s`` of ``run`` uses entropy
            ``(seed, s)``, sample ``i`` of ``run_many(..., seed=s)`` uses ``(seed, s, i)``.
        copy_first_point: see :func:`collision_noise`.
        max_moving_draws: see :func:`noisy_spec`.
        cache_size: number of noisy scenes (and of their no-action rollouts, see
            :meth:`baseline`) kept by sample entropy, so that evaluating several actions on
            the same samples draws each scene once.
        settle: End a rollout's physics once its bodies are still (see
            :class:`~puzzles.rollout.SettleRule`); ``None`` (the default) runs every rollout to
            the win, sleep or the time limit. Collision noise keeps resting contacts
            jittering, so noisy rollouts rarely sleep and most run the full time limit.
        substep_factor: Imagine with physics steps this many times as long as the true
            world's (:func:`coarser_physics`); 1 (the default) steps as the true world does.
            The noisy scenes themselves are drawn with the true physics either way.

    Raises:
        ValueError: ``substep_factor`` is not a positive integer.
    """

    def __init__(self, puzzle: Puzzle, params: NoiseParams | None = None, seed: int = 0, *,
                 copy_first_point: bool = False, max_moving_draws: int = MAX_MOVING_DRAWS,
                 cache_size: int = 256, settle: SettleRule | None = None,
                 substep_factor: int = 1):
        self.puzzle = puzzle
        self.settle = settle
        self.substep_factor = _check_seed(substep_factor, "substep_factor", low=1)
        self._coarsen = coarser_physics(self.substep_factor)
        self.params = NoiseParams() if params is None else params
        self.seed = _check_seed(seed)
        self.copy_first_point = copy_first_point
        self.max_moving_draws = max_moving_draws
        self.cache_size = cache_size
        self._stream = np.random.default_rng(self.seed)
        self._contacts: SceneContacts | None = None
        self._scenes: OrderedDict[tuple[int, ...], PuzzleSpec] = OrderedDict()
        self._baselines: OrderedDict[tuple[int, ...], Rollout] = OrderedDict()

    def __repr__(self) -> str:
        coarse = f", substep_factor={self.substep_factor}" if self.substep_factor != 1 else ""
        return f"MentalSimulator({self.puzzle!r}, {self.params!r}, seed={self.seed}{coarse})"

    @property
    def contacts(self) -> SceneContacts:
        """The true scene's contact structure (computed once)."""
        if self._contacts is None:
            self._contacts = scene_contacts(self.puzzle.spec, self.puzzle.physics)
        return self._contacts

    def _fresh_seed(self) -> int:
        return int(self._stream.integers(2**63))

    def _generators(self, entropy: tuple[int, ...]) -> tuple[np.random.Generator, ...]:
        scene, collisions = np.random.SeedSequence(list(entropy)).spawn(2)
        return np.random.default_rng(scene), np.random.default_rng(collisions)

    def _cached(self, cache: OrderedDict, key: tuple[int, ...], make: Callable[[], Any]) -> Any:
        """``cache[key]``, made and stored (least recently used evicted) if missing."""
        value = cache.get(key)
        if value is None:
            value = make()
            if self.cache_size > 0:
                cache[key] = value
                if len(cache) > self.cache_size:
                    cache.popitem(last=False)
        else:
            cache.move_to_end(key)
        return value

    def _scene(self, entropy: tuple[int, ...], rng: np.random.Generator) -> PuzzleSpec:
        if not self.params.scene_noise:
            return self.puzzle.spec
        contacts = self.contacts if (self.params.position_static
                                     or self.params.position_moving) else None
        return self._cached(self._scenes, entropy, lambda: noisy_spec(
            self.puzzle.spec, self.params, rng, contacts=contacts,
            max_moving_draws=self.max_moving_draws, physics=self.puzzle.physics))

    def _simulate(self, action: Any, entropy: tuple[int, ...], record: bool) -> Rollout:
        scene_rng, collision_rng = self._generators(entropy)
        spec = self._scene(entropy, scene_rng)
        hooks = [self._coarsen] if self.substep_factor > 1 else []
        if self.params.collision_noise:
            hooks.append(collision_noise(self.params, collision_rng,
                                         copy_first_point=self.copy_first_point))
        return self.puzzle.run(action, record=record, spec=spec, on_build=_chained(hooks),
                               settle=self.settle)

    def _no_action(self, entropy: tuple[int, ...]) -> Rollout:
        return self._cached(self._baselines, entropy,
                            lambda: self._simulate(None, entropy, record=True))

    def _run(self, action: Any, entropy: tuple[int, ...], record: bool) -> Rollout:
        return self._simulate(action, entropy, record)

    def scene(self, seed: int) -> PuzzleSpec:
        """The noisy scene of sample ``seed`` (as used by :meth:`run` with that seed)."""
        entropy = (self.seed, _check_seed(seed))
        return self._scene(entropy, self._generators(entropy)[0])

    def baseline(self, seed: int) -> Rollout:
        r"""The no-action rollout of sample ``seed`` (recorded, cached): the counterfactual of
        that imagined world, against which a mental rollout on the same sample is scored
        (:func:`puzzles.score.imagined_score`). Its collision noise is drawn as for any run
        with that seed."""
        return self._no_action((self.seed, _check_seed(seed)))

    def run(self, action: Any, seed: int | None = None, record: bool = True) -> Rollout:
        r"""One noisy rollout.

        Args:
            action: as for :meth:`~puzzles.puzzle.Puzzle.run` (``None``: no tool).
            seed: the sample; the same seed gives the identical rollout. ``None`` draws a new
                sample from the simulator's own stream (reproducible from ``self.seed``).
            record: keep the trajectory.

        Returns:
            The rollout; an action that is illegal in the noisy scene gives an illegal rollout.
        """
        s = self._fresh_seed() if seed is None else _check_seed(seed)
        return self._run(action, (self.seed, s), record)

    def run_many(self, action: Any, n: int, seed: int | None = None,
                 record: bool = True) -> list[Rollout]:
        """``n`` independent noisy rollouts of one action (samples ``(seed, i)``)."""
        n = _check_seed(n, "n")
        s = self._fresh_seed() if seed is None else _check_seed(seed)
        return [self._run(action, (self.seed, s, i), record) for i in range(n)]

    def success_rate(self, action: Any, n: int, seed: int | None = None) -> float:
        """Fraction of ``n`` noisy rollouts that solve the puzzle (illegal ones count as
        failures)."""
        if n < 1:
            raise ValueError(f"n must be a positive integer, got {n!r}")
        rollouts = self.run_many(action, n, seed, record=False)
        return float(np.mean([r.solved for r in rollouts]))
