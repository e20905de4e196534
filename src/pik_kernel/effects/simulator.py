r"""The simulator as an effect model: :class:`SimulatorEffects` simulates each action (an oracle).

Its "prediction" is the simulator itself (exact, or the noisy mental simulator): an upper bound
of what a learned effect network could predict. It simulates every row it is given (no cache:
wrap it in :class:`~pik_kernel.effects.cache.CachedEffects`) and reduces each rollout to effects
by the one definition (:func:`~pik_kernel.effects.definition.effects_from_rollout`), and
:meth:`SimulatorEffects.effects_of_rollout` reads the effects off a real rollout, for an
executed action (:meth:`~pik_kernel.effects.cache.CachedEffects.override`). Counterfactual
effects are measured against the same world's no-action rollout: the exact one for the exact
simulator and a real rollout, the same noisy scene's for the noisy one.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import torch
from torch import Tensor

from pik_kernel.action_space import TensorActionSpace
from pik_kernel.effects.definition import EffectParams, effects_from_rollouts, model_inputs
from puzzles import Action, Puzzle, Rollout

__all__ = ["SimulatorEffects"]


def _simulate_chunk(model: SimulatorEffects, actions: list[Action]) -> np.ndarray:
    """Scaled effects of legal actions, in a worker process."""
    return model._effects([model.simulate(a) for a in actions])


class SimulatorEffects:
    r"""An effect model that simulates each action (an oracle effect predictor).

    Implements :class:`~pik_kernel.effects.protocol.RolloutEffects`: it maps
    ``batch_shape x n x d`` encoded actions to ``batch_shape x n x D x s`` effects, ``D`` the
    puzzle's dynamic objects and ``s = params.effect_dim``. Each action row is decoded,
    simulated for ``max_time`` seconds (exactly, or in the noisy mental simulator when
    ``noise`` is given, always on the same noise sample so that effects are a deterministic
    function of the action) and reduced to effects by the one definition. Illegal actions have
    zero effects.

    Caveat: it caches nothing, so every call simulates every row it is given (a repeated row
    too); wrap it in :class:`~pik_kernel.effects.cache.CachedEffects` before handing it to a
    kernel, which evaluates the same actions over and over.

    Args:
        puzzle: The puzzle.
        space: Its action space (default :class:`~pik_kernel.action_space.TensorActionSpace`).
        params: The effect definition.
        noise: ``None`` (exact simulator) or :class:`puzzles.noise.NoiseParams` for the noisy
            mental simulator.
        seed: Seed of the mental simulator; every action runs on its noise sample 0 (one
            fixed noisy scene). Unused without noise.
        max_time: Simulated seconds per action. Default ``params.horizon + params.window``
            (6 s with the defaults): long enough to find any event within the horizon and the
            window after it; the full time limit if ``params.horizon`` is None.
        n_jobs: Processes (joblib) that simulate a batch of at least ``parallel_min`` legal
            actions; 1 (default) simulates in process.
        parallel_min: Smallest batch worth sending to worker processes.

    Attributes:
        simulations: Number of actions simulated so far.
    """

    def __init__(self, puzzle: Puzzle, space: TensorActionSpace | None = None,
                 params: EffectParams | None = None, noise: Any = None, seed: int = 0,
                 max_time: float | None = None, n_jobs: int = 1,
                 parallel_min: int = 64) -> None:
        self.puzzle = puzzle
        self.n_jobs = int(n_jobs)
        self.parallel_min = int(parallel_min)
        self.space, self.params, self.objects = model_inputs(puzzle, space, params)
        self.num_objects = len(self.objects)
        if max_time is None:
            max_time = self.params.sim_time if self.params.sim_time is not None else \
                puzzle.max_time
        self.max_time = float(max_time)
        self.short = puzzle.with_time_limit(self.max_time)
        self.noise = noise
        self.seed = int(seed)
        self._mental = None
        if noise is not None:
            from puzzles.noise import MentalSimulator

            self._mental = MentalSimulator(self.short, noise, seed=self.seed)
        self.simulations = 0

    @property
    def effect_dim(self) -> int:
        r"""``s``, from the effect definition (:attr:`EffectParams.effect_dim`)."""
        return self.params.effect_dim

    def __repr__(self) -> str:
        kind = "exact" if self.noise is None else "noisy"
        return (f"SimulatorEffects({self.puzzle.name!r}, {kind}, D={self.num_objects}, "
                f"s={self.effect_dim}, max_time={self.max_time:g})")

    def _effects(self, rollouts: Sequence[Rollout], real: bool = False) -> np.ndarray:
        r"""``m x D x s`` scaled effects of rollouts in one world, as one batch."""
        return effects_from_rollouts(rollouts, self.objects, self.params,
                                     self._baseline(real)).numpy()

    def _baseline(self, real: bool) -> Rollout | None:
        r"""The no-action rollout effects are measured against (counterfactual effects only):
        the real puzzle's for a real rollout, else the simulated world's."""
        if not self.params.counterfactual:
            return None
        if real:
            return self.puzzle.baseline
        return self._mental.baseline(0) if self._mental is not None else self.short.baseline

    def simulate(self, action: Action) -> Rollout:
        r"""The short (``max_time``) rollout the model computes effects from."""
        self.simulations += 1
        if self._mental is not None:
            return self._mental.run(action, seed=0)
        return self.short.run(action)

    def effects_of(self, actions: Sequence[Any]) -> np.ndarray:
        r"""Effects of decoded actions.

        Args:
            actions: ``m`` actions.

        Returns:
            An ``m x D x s`` array of scaled effects.
        """
        out = np.zeros((len(actions), self.num_objects, self.effect_dim))
        legal = np.flatnonzero(self.space.legal_mask(actions))
        todo = [actions[i] for i in legal]
        if self.n_jobs != 1 and len(todo) >= self.parallel_min:
            from joblib import Parallel, delayed, effective_n_jobs

            jobs = effective_n_jobs(self.n_jobs)
            chunks = [todo[k::jobs] for k in range(jobs)]
            parts = Parallel(n_jobs=jobs)(delayed(_simulate_chunk)(self, ch) for ch in chunks)
            self.simulations += len(todo)
            res = np.zeros((len(todo), self.num_objects, self.effect_dim))
            for k, part in enumerate(parts):
                res[k::jobs] = part
            out[legal] = res
            return out
        if todo:
            out[legal] = self._effects([self.simulate(a) for a in todo])
        return out

    def effects_of_rollout(self, rollout: Rollout) -> Tensor:
        r"""The ``D x s`` scaled effects of a rollout (float64), e.g. an executed action's.

        Args:
            rollout: A rollout in the real puzzle (any length; the event is searched within
                ``params.horizon`` as for simulated actions).
        """
        return torch.from_numpy(self._effects([rollout], real=True)[0])

    def __call__(self, X: Tensor) -> Tensor:
        r"""Effects of encoded actions (every row simulated; see the class caveat).

        Args:
            X: A ``batch_shape x n x d`` tensor of encoded actions.

        Returns:
            A ``batch_shape x n x D x s`` tensor of scaled effects (dtype and device of ``X``).
        """
        shape = X.shape[:-1] + torch.Size([self.num_objects, self.effect_dim])
        flat = X.detach().reshape(-1, X.shape[-1]).cpu().double().numpy()
        if not len(flat):
            return X.new_zeros(shape)
        out = self.effects_of(self.space.decode(torch.from_numpy(flat)))
        return torch.from_numpy(out).to(dtype=X.dtype, device=X.device).reshape(shape)
