r"""The effect-model protocol consumed by :class:`~pik_kernel.kernels.PhysicsInformedKernel`.

An *effect model* maps actions to their predicted causal effects. For ``D`` dynamic objects with
``s``-dimensional states, the effect of an action on object ``O`` is the velocity-like state
change right after the causal event,

    dot s^O = (s^O(t_event + dt) - s^O(t_event)) / dt,

so an effect model maps a ``batch_shape x n x d`` tensor of actions to a
``batch_shape x n x D x s`` tensor of effects (``s = 2`` in the Causal-PIK paper). ``D`` and
``s`` are the model's own attributes (``num_objects``, ``effect_dim``); nothing downstream
assumes ``s = 2``.

The kernel treats an effect model as *frozen*: effects are constants with respect to the GP
hyperparameters. This module defines the protocols and two small concrete models:

* :class:`EffectModel`: actions to effects (what the kernel consumes);
* :class:`RolloutEffects`: an effect model that can also read the effects of an action off a
  real rollout (what an agent needs to record an executed action's true effects);
* :class:`FunctionEffects` wraps a plain function (handy in tests and examples);
* :class:`LookupEffects` looks effects up in a table indexed by the first action coordinate.

Memoisation is a separate wrapper, :class:`~pik_kernel.effects.cache.CachedEffects`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import torch
from torch import Tensor, nn

__all__ = [
    "EffectModel",
    "FunctionEffects",
    "LookupEffects",
    "RolloutEffects",
    "check_effects_shape",
    "freeze_module",
    "is_differentiable",
]


@runtime_checkable
class EffectModel(Protocol):
    r"""Anything that maps actions to predicted per-object effects.

    Attributes:
        num_objects: ``D``, the number of dynamic objects whose effects are predicted.
        effect_dim: ``s``, the dimension of each object's effect (2 in the paper).

    Optionally, ``differentiable = True`` declares that the effects carry gradients with
    respect to the actions (:func:`is_differentiable`).
    """

    num_objects: int
    effect_dim: int

    def __call__(self, actions: Tensor) -> Tensor:
        r"""Predict the effects of ``actions``.

        Args:
            actions: A ``batch_shape x n x d`` tensor of actions.

        Returns:
            A ``batch_shape x n x D x s`` tensor of effects, ``D = num_objects`` and
            ``s = effect_dim``.
        """
        ...


@runtime_checkable
class RolloutEffects(EffectModel, Protocol):
    r"""An effect model that also reads the true effects of an action off its rollout.

    An agent uses it to take an executed action's effects from its real rollout rather than
    from the model's prediction (see :meth:`~pik_kernel.effects.cache.CachedEffects.override`).
    A learned effect network implements it with the same effect definition it was trained on.
    """

    def effects_of_rollout(self, rollout: Any) -> Tensor:
        r"""The ``D x s`` effects of the action whose rollout is ``rollout``.

        Args:
            rollout: A :class:`puzzles.rollout.Rollout` (any length).

        Returns:
            A ``D x s`` tensor of effects, in the units the model predicts.
        """
        ...


def is_differentiable(model: Any) -> bool:
    r"""Whether ``model``'s effects carry gradients with respect to the actions.

    A model says so with a true ``differentiable`` attribute (default: not differentiable);
    :class:`~pik_kernel.kernels.PhysicsInformedKernel` then keeps the effects in the graph, so
    that gradient-based acquisition optimisation works.
    """
    return bool(getattr(model, "differentiable", False))


def check_effects_shape(effects: Tensor, actions: Tensor, model: EffectModel) -> Tensor:
    r"""Check that ``effects`` has the shape the protocol promises for ``actions``.

    Args:
        effects: The output of ``model(actions)``.
        actions: A ``batch_shape x n x d`` tensor of actions.
        model: The effect model that produced ``effects``.

    Returns:
        ``effects`` unchanged.

    Raises:
        TypeError: If ``effects`` is not a tensor.
        ValueError: If ``effects`` is not ``batch_shape x n x D x s``.
    """
    if not torch.is_tensor(effects):
        raise TypeError(f"An effect model must return a Tensor, got {type(effects).__name__}.")
    expected = actions.shape[:-1] + torch.Size([model.num_objects, model.effect_dim])
    if effects.shape != expected:
        raise ValueError(
            f"Effect model {type(model).__name__} returned effects of shape "
            f"{tuple(effects.shape)} for actions of shape {tuple(actions.shape)}; expected "
            f"batch_shape x n x D x s = {tuple(expected)}."
        )
    return effects


def freeze_module(module: nn.Module) -> nn.Module:
    r"""Freeze ``module`` in place: no parameter requires grad and the module is in eval mode.

    Args:
        module: The module to freeze.

    Returns:
        ``module`` itself.
    """
    for p in module.parameters():
        p.requires_grad_(False)
    return module.eval()


class FunctionEffects:
    r"""An effect model defined by a plain function; it has no trainable parameters.

    Example:
        >>> fn = lambda a: torch.stack([a, -a], dim=-2)  # n x 2 actions -> n x 2 x 2
        >>> model = FunctionEffects(fn, num_objects=2, effect_dim=2)
        >>> model(torch.randn(5, 2)).shape
        torch.Size([5, 2, 2])

    To pickle a :class:`FunctionEffects` (e.g. as part of a kernel), ``fn`` must be
    picklable, i.e. a module-level function rather than a lambda.
    """

    def __init__(
        self,
        fn: Callable[[Tensor], Tensor],
        num_objects: int,
        effect_dim: int = 2,
        validate: bool = True,
    ) -> None:
        r"""
        Args:
            fn: Maps ``batch_shape x n x d`` actions to ``batch_shape x n x D x s`` effects.
            num_objects: ``D``.
            effect_dim: ``s`` (default 2).
            validate: Check the shape of every output of ``fn`` (default True).
        """
        if not callable(fn):
            raise TypeError("fn must be callable.")
        if num_objects < 1 or effect_dim < 1:
            raise ValueError("num_objects and effect_dim must be positive.")
        self.fn = fn
        self.num_objects = int(num_objects)
        self.effect_dim = int(effect_dim)
        self.validate = validate

    def __call__(self, actions: Tensor) -> Tensor:
        r"""Apply ``fn``: ``batch_shape x n x d -> batch_shape x n x D x s``."""
        effects = self.fn(actions)
        if self.validate:
            check_effects_shape(effects, actions, self)
        return effects

    def __repr__(self) -> str:
        name = getattr(self.fn, "__name__", type(self.fn).__name__)
        return (
            f"FunctionEffects(fn={name}, num_objects={self.num_objects}, "
            f"effect_dim={self.effect_dim})"
        )


class LookupEffects:
    r"""Effects looked up in a fixed table; the action's first coordinate is the row index.

    Useful for discrete candidate sets whose effects were simulated beforehand, and for tests:
    an action ``[i, ...]`` (``i`` an integer-valued float) has the effects ``table[i]``.
    """

    def __init__(self, table: Tensor) -> None:
        r"""
        Args:
            table: An ``N x D x s`` tensor of effects, one row per action index.
        """
        if table.dim() != 3:
            raise ValueError(f"table must be N x D x s, got shape {tuple(table.shape)}.")
        self.table = table.detach().clone()
        self.num_objects = int(table.shape[-2])
        self.effect_dim = int(table.shape[-1])

    def __call__(self, actions: Tensor) -> Tensor:
        r"""Look up ``table[actions[..., 0]]``: ``batch_shape x n x d -> batch_shape x n x D x s``.

        The first action coordinate is rounded to the nearest integer index.
        """
        index = actions[..., 0].detach().round().long()
        if index.numel() and (index.min() < 0 or index.max() >= self.table.shape[0]):
            raise IndexError(f"action index out of range [0, {self.table.shape[0]}).")
        return self.table.to(index.device)[index]

    def __repr__(self) -> str:
        return f"LookupEffects(N={self.table.shape[0]}, D={self.num_objects}, s={self.effect_dim})"
