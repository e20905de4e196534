r"""Effect models by name, so an agent or a benchmark can pick one from its config.

A factory in :data:`EFFECT_MODELS` is called as

    factory(puzzle, space, params=params, seed=seed, **options)

with the puzzle, its :class:`~pik_kernel.action_space.TensorActionSpace` (to decode ``n x d``
rows into actions), the effect definition :class:`~pik_kernel.effects.definition.EffectParams`
(``D`` comes from the puzzle, ``s`` from ``params.effect_dim``) and a seed, plus the model's own
keyword options; it returns a :class:`~pik_kernel.effects.protocol.RolloutEffects` (an effect
model that can also read an executed action's effects off its real rollout). The model is plain:
wrap it in :class:`~pik_kernel.effects.cache.CachedEffects` for use in a kernel.

Registered:

* ``"learned"`` (:class:`~pik_kernel.effects.network.NetworkEffects`, the default of
  Causal-PIK): the frozen dynamics network; options ``weights`` (a shipped name: a family,
  default ``"vt"``, or a family's fold, ``"phyre-cross-0"``; or a ``weights.pt`` path) and
  ``chunk``;
* ``"simulator"`` (:class:`~pik_kernel.effects.simulator.SimulatorEffects`, the oracle);
  options ``noise``, ``max_time``, ``n_jobs``, ``parallel_min``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from pik_kernel.action_space import TensorActionSpace
from pik_kernel.effects.definition import EffectParams, family_params
from pik_kernel.effects.protocol import RolloutEffects
from pik_kernel.effects.simulator import SimulatorEffects
from puzzles import Puzzle

__all__ = ["EFFECT_MODELS", "make_effect_model"]

EffectFactory = Callable[..., RolloutEffects]

def _network(puzzle: Puzzle, space: TensorActionSpace, **kwargs: Any) -> RolloutEffects:
    from pik_kernel.effects.network import NetworkEffects  # loads torch.nn and the weights

    return NetworkEffects(puzzle, space, **kwargs)


EFFECT_MODELS: dict[str, EffectFactory] = {"learned": _network, "simulator": SimulatorEffects}
"""Effect-model factories by name (see the module docstring for the call)."""


def make_effect_model(name: str, puzzle: Puzzle, space: TensorActionSpace,
                      params: EffectParams | Mapping[str, Any] | None = None, seed: int = 0,
                      **options: Any) -> RolloutEffects:
    r"""Build the effect model registered as ``name`` (uncached).

    Args:
        name: A key of :data:`EFFECT_MODELS`.
        puzzle: The puzzle.
        space: Its action space (decodes ``batch_shape x n x d`` rows into actions).
        params: The effect definition: ``None``, the puzzle's family's; a mapping, fields set
            over that; or a whole ``EffectParams``
            (:func:`~pik_kernel.effects.definition.family_params`).
        seed: The episode seed (e.g. the simulator's fixed noisy scene).
        **options: The model's own options (``"learned"``: ``weights``, ``chunk``;
            ``"simulator"``: ``noise``, ``max_time``, ``n_jobs``, ``parallel_min``).

    Returns:
        The model, mapping ``batch_shape x n x d`` actions to ``batch_shape x n x D x s``
        effects.

    Raises:
        ValueError: ``name`` is not registered.
    """
    factory = EFFECT_MODELS.get(name)
    if factory is None:
        known = ", ".join(sorted(EFFECT_MODELS))
        raise ValueError(f"unknown effect model {name!r}; known: {known}")
    return factory(puzzle, space, params=family_params(puzzle, params),
                   seed=seed, **options)
