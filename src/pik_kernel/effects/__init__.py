r"""Effect models: actions to their predicted per-object causal effects.

One idea per module:

* :mod:`~pik_kernel.effects.protocol`: the :class:`EffectModel` and :class:`RolloutEffects`
  protocols (``batch_shape x n x d`` actions to ``batch_shape x n x D x s`` effects), shape
  checks, freezing, and the small :class:`FunctionEffects` and :class:`LookupEffects`;
* :mod:`~pik_kernel.effects.cache`: :class:`CachedEffects`, the one cache (memoises any model
  per action row; :meth:`~CachedEffects.override` records an executed action's real effects);
* :mod:`~pik_kernel.effects.definition`: the Causal-PIK effect definition, once
  (:class:`EffectParams`, :func:`effects_from_tracks` on ``B`` tracks in torch,
  :func:`effects_from_rollouts` on rollouts, :func:`event_step`, :func:`family_params`);
* :mod:`~pik_kernel.effects.simulator`: :class:`SimulatorEffects`, the oracle model that
  simulates every action;
* :mod:`~pik_kernel.effects.network`: :class:`NetworkEffects`, the default model: effects
  foreseen by the frozen dynamics network (:mod:`pik_kernel.dynamics`);
* :mod:`~pik_kernel.effects.registry`: models by name (:func:`make_effect_model`:
  ``"learned"``, ``"simulator"``).

An agent builds and uses one as::

    effects = CachedEffects(make_effect_model("learned", puzzle, space, params=params,
                                              seed=seed))
    effects.prefetch(candidates_X)                                  # n x d
    kernel = PhysicsInformedKernel(effects)
    effects.override(x, effects.model.effects_of_rollout(rollout))  # an executed action

Names are imported on first use, so that the kernel's modules (``protocol``, ``cache``) never
import :mod:`puzzles` or the simulator.
"""

from importlib import import_module

_EXPORTS = {
    **dict.fromkeys(("CachedEffects",), "cache"),
    **dict.fromkeys(("EffectModel", "FunctionEffects", "LookupEffects", "RolloutEffects",
                     "check_effects_shape", "freeze_module"), "protocol"),
    **dict.fromkeys(("EFFECT_MODELS", "make_effect_model"), "registry"),
    **dict.fromkeys(("EffectParams", "baseline_centres", "effects_from_rollout",
                     "effects_from_rollouts", "effects_from_tracks", "event_step", "event_steps",
                     "family_params", "placed_index", "rollout_tracks"), "definition"),
    **dict.fromkeys(("NetworkEffects",), "network"),
    **dict.fromkeys(("SimulatorEffects",), "simulator"),
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_EXPORTS])
