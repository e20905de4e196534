r"""The Causal-PIK physics-informed kernel (Parés-Morlans et al., ICML 2025).

The kernel compares two actions by the causal effects a frozen effect model predicts for them
(see :mod:`pik_kernel.effects.protocol`). Effects are ``batch_shape x n x D x s`` tensors: one
``s``-dimensional velocity-like change per dynamic object. Per object ``O`` a similarity
``sim_O(a, b) in [0, 1]`` combines the direction and the magnitude of the two effects; the
similarities are averaged over the ``D`` objects to ``m(a, b)`` and the kernel is

    k(a, b) = m(a, b) * exp(m(a, b) - 1).

Two variants of ``sim_O`` are provided; ``e_a = e^O(a)``, ``r_a = |e_a|`` and ``ell`` is the
(learnable, positive) ``magnitude_scale``:

* ``variant="psd"`` (default), positive semi-definite by construction::

      sim_O = (1 + <u_a, u_b>) / 2 * exp(-|r_a - r_b| / ell),

  with the augmented unit vector ``u = [e / |e|, 0]`` for a non-zero effect and
  ``u = [0, ..., 0, 1]`` for a zero effect (``|e| <= eps``). Hence ``<u_a, u_b> = cos(e_a, e_b)``
  for two non-zero effects, 1 for two zero effects and 0 for exactly one zero effect (a zero
  effect has "no direction": its direction similarity to anything non-zero is 1/2, the average
  of ``(1 + cos) / 2`` over all directions).

* ``variant="paper"``, the paper's equations::

      sim_O = max(0, cos(e_a, e_b)) / (1 + |r_a - r_b| / ell),

  with ``sim_O = 1`` if both effects are zero and ``sim_O = 0`` if exactly one is. This kernel
  is symmetric and non-negative but *not* positive semi-definite in general (contrary to the
  paper's claim): for one object and 8 equal-magnitude effects 45 degrees apart its Gram matrix
  has the eigenvalue ``1 - sqrt(2) * exp(sqrt(2) / 2 - 1) = -0.055147``. The Gram matrix is
  returned as is; see :func:`nearest_psd` and ``docs/kernel.md``.

Why the ``psd`` variant is PSD: ``(1 + <u_a, u_b>) / 2`` is a constant plus a linear kernel on the
feature map ``a -> u(e(a))``; ``exp(-|r_a - r_b| / ell)`` is the Laplace (Matérn-1/2) kernel on
the feature ``a -> r(a)``; their product is PSD (Schur product theorem); the mean over objects is
a convex combination of PSD kernels; and ``m * exp(m - 1) = e^{-1} sum_k m^{k+1} / k!`` is a power
series with non-negative coefficients, hence an entrywise limit of sums of Schur powers of a PSD
matrix, hence PSD.

This module depends only on torch, gpytorch and the effect-model protocol.
"""

from __future__ import annotations

from typing import Any, Literal, NamedTuple

import torch
from gpytorch.constraints import Interval, Positive
from gpytorch.kernels import Kernel
from gpytorch.priors import Prior
from linear_operator.operators import LinearOperator
from torch import Tensor, nn

from pik_kernel.effects.protocol import (
    EffectModel,
    check_effects_shape,
    freeze_module,
    is_differentiable,
)

__all__ = ["VARIANTS", "PhysicsInformedKernel", "nearest_psd"]

VARIANTS = ("psd", "paper")


class _GramParts(NamedTuple):
    r"""The kept Gram parts of one pair of inputs (see ``PhysicsInformedKernel._gram_parts``)."""

    x1: Tensor
    x2: Tensor
    versions: tuple[int, int]
    effect_model: EffectModel
    revision: int | None
    cos: Tensor
    abs_dr: Tensor


def _magnitude_scale_param(module: PhysicsInformedKernel) -> Tensor:
    # Module-level (not a lambda) so that kernels with a prior stay picklable.
    return module.magnitude_scale


def _magnitude_scale_closure(module: PhysicsInformedKernel, value: Tensor) -> None:
    module._set_magnitude_scale(value)


def _not_differentiable(model: Any) -> str:
    r"""Why ``model`` gives no gradient, naming the model a cache wraps."""
    inner = getattr(model, "model", None)
    if inner is None or not hasattr(model, "differentiable"):
        return f"{type(model).__name__} is not differentiable"
    name = f"{type(inner).__name__} (in {type(model).__name__})"
    if getattr(inner, "differentiable", None) is False and hasattr(inner, "space"):
        return (f"{name} is not differentiable: its action space "
                f"{type(inner.space.space).__name__} does not place the action affinely "
                "in its encoded columns")
    return f"{name} is not differentiable"


class PhysicsInformedKernel(Kernel):
    r"""Causal-PIK kernel: compares actions by the causal effects a frozen model predicts.

    For actions ``a, b`` with effects ``e^O(a), e^O(b)`` (``O = 1..D``),

        k(a, b) = m * exp(m - 1),   m = (1 / D) sum_O sim_O(a, b),

    where, with ``r = |e|``, ``ell = magnitude_scale`` and a zero effect meaning ``|e| <= eps``:

    * ``variant="psd"`` (default): ``sim_O = (1 + <u_a, u_b>) / 2 * exp(-|r_a - r_b| / ell)``
      with ``u = [e / |e|, 0]`` for non-zero and ``u = [0, ..., 0, 1]`` for zero effects;
      positive semi-definite by construction (see the module docstring).
    * ``variant="paper"``: ``sim_O = max(0, cos(e_a, e_b)) / (1 + |r_a - r_b| / ell)``, 1 if both
      effects are zero, 0 if exactly one is. Not PSD in general; the Gram matrix is returned
      as is (use :func:`nearest_psd` explicitly if wanted).

    ``k`` takes values in ``[0, 1]`` and ``k(a, a) = 1``; wrap it in a
    :class:`~gpytorch.kernels.ScaleKernel` for an output scale. ``magnitude_scale`` is in the
    units of the effects, so scale the effects to order one (divide by a typical non-zero effect
    norm) in the effect model. Do not centre them: directions and "zero effect" would change.

    The effect model is frozen: effects are computed on the (``active_dims``-sliced) inputs and
    detached, so they are constants with respect to the kernel hyperparameters. If the model is
    an ``nn.Module`` it is registered as a submodule (so ``.to()`` moves it and ``state_dict``
    holds it), its parameters get ``requires_grad=False`` and it stays in eval mode even after
    ``kernel.train()``.

    Example:
        >>> effects = FunctionEffects(lambda a: a.unsqueeze(-2), num_objects=1, effect_dim=2)
        >>> covar_module = ScaleKernel(PhysicsInformedKernel(effects))
        >>> x = torch.randn(10, 2)
        >>> covar_module(x).to_dense().shape
        torch.Size([10, 10])
    """

    has_lengthscale = False

    def __init__(
        self,
        effect_model: EffectModel,
        variant: Literal["psd", "paper"] = "psd",
        magnitude_scale: float | Tensor = 1.0,
        eps: float = 1e-6,
        magnitude_scale_prior: Prior | None = None,
        magnitude_scale_constraint: Interval | None = None,
        detach_effects: bool | None = None,
        **kwargs,
    ) -> None:
        r"""
        Args:
            effect_model: A frozen :class:`~pik_kernel.effects.protocol.EffectModel` mapping
                ``batch_shape x n x d`` actions to ``batch_shape x n x D x s`` effects.
            variant: ``"psd"`` (default, PSD by construction) or ``"paper"`` (the paper's
                equations; not PSD in general).
            magnitude_scale: Initial value of the positive magnitude scale ``ell``, in the units
                of the effects (default 1.0). Learnable; shape ``batch_shape x 1 x 1``.
            eps: Effects with norm ``<= eps`` count as zero (default 1e-6).
            magnitude_scale_prior: Optional prior on ``magnitude_scale``.
            magnitude_scale_constraint: Constraint on ``magnitude_scale`` (default
                :class:`~gpytorch.constraints.Positive`).
            detach_effects: Detach the effects, so they are constants. ``None`` (default):
                detach unless the effect model is differentiable
                (:func:`~pik_kernel.effects.protocol.is_differentiable`, e.g.
                :class:`~pik_kernel.effects.network.NetworkEffects`), so gradient-based
                acquisition optimisation (``botorch.optim.optimize_acqf``) works with a
                differentiable model and fails with an error naming the remedy without one.
                ``True`` or ``False`` force it; the model's own parameters stay frozen either
                way.
            **kwargs: Passed to :class:`~gpytorch.kernels.Kernel` (``batch_shape``,
                ``active_dims``). ``ard_num_dims`` is not supported.
        """
        if kwargs.get("ard_num_dims") is not None:
            raise ValueError("PhysicsInformedKernel has no ARD lengthscales (ard_num_dims).")
        super().__init__(**kwargs)
        if variant not in VARIANTS:
            raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}.")
        if not isinstance(effect_model, EffectModel):
            raise TypeError(
                "effect_model must satisfy the EffectModel protocol (callable with integer "
                "attributes num_objects and effect_dim)."
            )
        if eps < 0:
            raise ValueError("eps must be non-negative.")
        if isinstance(effect_model, nn.Module):
            freeze_module(effect_model)
        self.effect_model = effect_model
        self.variant = variant
        self.eps = float(eps)
        self._auto_detach = detach_effects is None
        self.detach_effects = (not is_differentiable(effect_model) if detach_effects is None
                               else bool(detach_effects))

        if magnitude_scale_constraint is None:
            magnitude_scale_constraint = Positive()
        self.register_parameter(
            name="raw_magnitude_scale",
            parameter=nn.Parameter(torch.zeros(*self.batch_shape, 1, 1)),
        )
        if magnitude_scale_prior is not None:
            if not isinstance(magnitude_scale_prior, Prior):
                raise TypeError(
                    "Expected gpytorch.priors.Prior but got " + type(magnitude_scale_prior).__name__
                )
            self.register_prior(
                "magnitude_scale_prior",
                magnitude_scale_prior,
                _magnitude_scale_param,
                _magnitude_scale_closure,
            )
        self.register_constraint("raw_magnitude_scale", magnitude_scale_constraint)
        self._set_magnitude_scale(magnitude_scale)

    # ------------------------------------------------------------------ hyperparameters

    @property
    def magnitude_scale(self) -> Tensor:
        r"""The positive magnitude scale ``ell``, shape ``batch_shape x 1 x 1``."""
        return self.raw_magnitude_scale_constraint.transform(self.raw_magnitude_scale)

    @magnitude_scale.setter
    def magnitude_scale(self, value: float | Tensor) -> None:
        self._set_magnitude_scale(value)

    def _set_magnitude_scale(self, value: float | Tensor) -> None:
        raw = self.raw_magnitude_scale
        if torch.is_tensor(value):
            value = value.to(raw)
        else:  # a Python float goes straight to the parameter's dtype (no float32 rounding)
            value = torch.as_tensor(value, dtype=raw.dtype, device=raw.device)
        self.initialize(
            raw_magnitude_scale=self.raw_magnitude_scale_constraint.inverse_transform(value)
        )

    @property
    def num_objects(self) -> int:
        r"""``D``, the number of dynamic objects of the effect model."""
        return int(self.effect_model.num_objects)

    @property
    def effect_dim(self) -> int:
        r"""``s``, the dimension of each object's effect."""
        return int(self.effect_model.effect_dim)

    def train(self, mode: bool = True) -> PhysicsInformedKernel:
        r"""Set training mode; a wrapped ``nn.Module`` effect model stays frozen in eval mode."""
        super().train(mode)
        if isinstance(self.effect_model, nn.Module):
            freeze_module(self.effect_model)
        return self

    def _apply(self, fn, recurse: bool = True):
        self._gram_cache = None  # kept parts follow the inputs' dtype and device, not .to()
        return super()._apply(fn, recurse)

    # ------------------------------------------------------------------ effects

    def compute_effects(self, x: Tensor) -> Tensor:
        r"""Effects of the actions ``x`` through the frozen effect model.

        ``x`` is used as given (``Kernel.__call__`` has already applied ``active_dims``). The
        input is cast to the dtype/device of an ``nn.Module`` model's parameters, and the output
        back to those of ``x``.

        Args:
            x: A ``batch_shape x n x d`` tensor of actions.

        Returns:
            A ``batch_shape x n x D x s`` tensor of effects (detached unless
            ``detach_effects=False``).
        """
        model = self.effect_model
        if self._auto_detach and self.detach_effects and x.requires_grad \
                and torch.is_grad_enabled():
            raise RuntimeError(
                f"PhysicsInformedKernel got actions that require grad (e.g. from "
                f"botorch.optim.optimize_acqf), but its effect model {_not_differentiable(model)}"
                f", so the kernel would not depend on them; optimise over candidate actions "
                f"with botorch.optim.optimize_acqf_discrete, or use a differentiable effect "
                f"model (NetworkEffects on a space whose placement is affine in the actions; or "
                f"one with differentiable = True)")
        x_in = x.detach() if self.detach_effects else x
        if isinstance(model, nn.Module):
            ref = next(
                (t for t in [*model.parameters(), *model.buffers()] if t.is_floating_point()),
                None,
            )
            if ref is not None:
                x_in = x_in.to(dtype=ref.dtype, device=ref.device)
        effects = check_effects_shape(model(x_in), x_in, model)
        effects = effects.to(dtype=x.dtype, device=x.device)
        return effects.detach() if self.detach_effects else effects

    def _features(self, effects: Tensor) -> tuple[Tensor, Tensor]:
        r"""Augmented unit directions and magnitudes of effects.

        Args:
            effects: A ``batch_shape x n x D x s`` tensor.

        Returns:
            ``u``: ``batch_shape x n x D x (s + 1)`` unit vectors (``[e / |e|, 0]`` or
            ``[0, ..., 0, 1]`` for a zero effect), and ``r``: ``batch_shape x n x D`` norms.
        """
        r = torch.linalg.vector_norm(effects, dim=-1)
        nonzero = r > self.eps
        safe_r = torch.where(nonzero, r, torch.ones_like(r))
        direction = torch.where(nonzero.unsqueeze(-1), effects / safe_r.unsqueeze(-1), 0.0)
        zero_flag = (~nonzero).to(effects.dtype).unsqueeze(-1)
        return torch.cat([direction, zero_flag], dim=-1), r

    def _similarity(self, cos: Tensor, abs_dr: Tensor, scale: Tensor) -> Tensor:
        r"""Per-object similarity from the (augmented) cosine and the magnitude gap."""
        cos = cos.clamp(-1.0, 1.0)
        if self.variant == "psd":
            return (1.0 + cos).div(2.0) * torch.exp(-abs_dr / scale)
        return cos.clamp_min(0.0) / (1.0 + abs_dr / scale)

    # ------------------------------------------------------------------ forward

    def forward(
        self,
        x1: Tensor,
        x2: Tensor,
        diag: bool = False,
        last_dim_is_batch: bool = False,
        **params,
    ) -> Tensor:
        r"""Compute the kernel between the actions ``x1`` and ``x2``.

        Args:
            x1: A ``batch_shape x n x d`` tensor of actions.
            x2: A ``batch_shape x m x d`` tensor of actions.
            diag: If True, return only the diagonal ``k(x1[i], x2[i])`` (requires ``n = m``).
            last_dim_is_batch: Not supported (an effect model needs whole actions).

        Returns:
            A ``batch_shape x n x m`` kernel matrix, or the ``batch_shape x n`` diagonal.
        """
        if last_dim_is_batch:
            raise NotImplementedError(
                "PhysicsInformedKernel does not support last_dim_is_batch: the effect model "
                "needs whole actions."
            )
        scale = self.magnitude_scale  # batch_shape x 1 x 1
        if diag:
            u1, r1, u2, r2 = self._pair_features(x1, x2)
            cos = (u1 * u2).sum(dim=-1)  # batch x n x D
            sim = self._similarity(cos, (r1 - r2).abs(), scale)
            m = sim.mean(dim=-1)  # batch x n
        else:
            cos, abs_dr = self._gram_parts(x1, x2)
            sim = self._similarity(cos, abs_dr, scale.unsqueeze(-3))
            m = sim.mean(dim=-3)  # batch x n x m
        return m * torch.exp(m - 1.0)

    def _pair_features(self, x1: Tensor, x2: Tensor) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        e1 = self.compute_effects(x1)
        same = x1 is x2 or (x1.shape == x2.shape and torch.equal(x1, x2))
        e2 = e1 if same else self.compute_effects(x2)
        return *self._features(e1), *self._features(e2)

    def _gram_parts(self, x1: Tensor, x2: Tensor) -> tuple[Tensor, Tensor]:
        r"""The hyperparameter-free parts of the Gram matrix: per-object cosines and magnitude
        gaps, both ``batch_shape x D x n x m``.

        The parts of the last pair of inputs are kept while they carry no autograd graph: a
        GP fit evaluates the kernel on its unchanged training inputs hundreds of times, and
        only the magnitude scale changes between the calls. The inputs are recognised as the
        same tensor objects, unmodified (``_version``), through the same effect model at the
        same ``revision`` (:class:`~pik_kernel.effects.cache.CachedEffects` counts its
        overrides); an effect model changed in any other way is not noticed.
        """
        cached = getattr(self, "_gram_cache", None)
        if cached is not None and cached.x1 is x1 and cached.x2 is x2 \
                and cached.versions == (x1._version, x2._version) \
                and cached.effect_model is self.effect_model \
                and cached.revision == getattr(self.effect_model, "revision", None):
            return cached.cos, cached.abs_dr
        u1, r1, u2, r2 = self._pair_features(x1, x2)
        cos = u1.transpose(-3, -2) @ u2.transpose(-3, -2).transpose(-1, -2)  # b x D x n x m
        abs_dr = (r1.transpose(-1, -2).unsqueeze(-1) - r2.transpose(-1, -2).unsqueeze(-2)).abs()
        self._gram_cache = None if cos.requires_grad or abs_dr.requires_grad else _GramParts(
            x1, x2, (x1._version, x2._version), self.effect_model,
            getattr(self.effect_model, "revision", None), cos, abs_dr)
        return cos, abs_dr

    def extra_repr(self) -> str:
        text = f"variant={self.variant!r}, eps={self.eps:g}"
        if not isinstance(self.effect_model, nn.Module):  # modules are listed as children
            text += f", effect_model={self.effect_model!r}"
        return text


def nearest_psd(matrix: Tensor | LinearOperator, min_eigenvalue: float = 0.0) -> Tensor:
    r"""Project a symmetric matrix onto the PSD cone by clipping its eigenvalues.

    Returns ``V diag(max(lambda, min_eigenvalue)) V^T`` for the eigendecomposition of the
    symmetrised ``(K + K^T) / 2``: the nearest PSD matrix in Frobenius norm when
    ``min_eigenvalue = 0``. Never applied automatically; meant for Gram matrices of the
    ``paper`` variant when the user asks for it. Note that it changes the diagonal and couples
    all entries, so it only makes sense on a full joint Gram matrix (train and test points
    together), not on a cross-covariance block.

    Args:
        matrix: A ``batch_shape x n x n`` symmetric matrix (tensor or linear operator).
        min_eigenvalue: Floor for the eigenvalues (default 0).

    Returns:
        A ``batch_shape x n x n`` symmetric PSD tensor.
    """
    if isinstance(matrix, LinearOperator):
        matrix = matrix.to_dense()
    sym = (matrix + matrix.transpose(-1, -2)) / 2
    evals, evecs = torch.linalg.eigh(sym)
    evals = evals.clamp_min(min_eigenvalue)
    projected = (evecs * evals.unsqueeze(-2)) @ evecs.transpose(-1, -2)
    return (projected + projected.transpose(-1, -2)) / 2
