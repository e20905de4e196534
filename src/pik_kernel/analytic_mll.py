r"""The marginal likelihood of a Causal-PIK GP and its gradient in closed form.

A fit of ``SingleTaskGP(X, Y, covar_module=ScaleKernel(PhysicsInformedKernel(E)))`` optimises
four numbers: the noise, the constant mean, the output scale and the kernel's magnitude scale.
Autograd spends most of a fit's time on the bookkeeping of a hundred tiny tensor operations per
evaluation; with the Gram parts the kernel keeps (per-object cosines and magnitude gaps), the
loss and its four derivatives are a Cholesky factorisation, two triangular solves and a few
matrix products.

With ``n`` training points, ``r = y - c``, ``K = s K_b(ell) + sigma^2 I`` and
``alpha = K^{-1} r``, the loss BoTorch minimises is
``-(1/n) [-(n log 2 pi + r' alpha) / 2 - log det(K) / 2 + log p(sigma^2)]``, and for any
hyperparameter ``t`` of ``K``, ``d(-log N(y; c, K))/dt = -tr((alpha alpha' - K^{-1}) dK/dt) / 2``;
``dK/dsigma^2 = I``, ``dK/ds = K_b``, ``dK/d ell = s dK_b/d ell``; ``d/dc = -1' alpha``. The
raw parameters map to these through their constraints' softplus.

Caveat: the values agree with BoTorch's closure to rounding, not bitwise, so a fit may take
slightly other L-BFGS-B steps than :func:`~pik_kernel.dense_mll.dense_mll_closure` and end at
hyperparameters that differ in the last digits; an agent's choices can then differ where two
candidates' acquisition values nearly tie. Only the model above qualifies
(:func:`analytic_mll_closure` returns ``None`` otherwise): a ``ConstantMean``, a
``GaussianLikelihood`` with no prior or a ``LogNormalPrior`` on the noise, softplus
constraints with a lower bound only, no other priors, no input transform, one output.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import torch
from botorch.optim.utils import get_parameters
from gpytorch.constraints import Interval
from gpytorch.kernels import ScaleKernel
from gpytorch.means import ConstantMean
from gpytorch.mlls import ExactMarginalLogLikelihood
from gpytorch.priors import LogNormalPrior
from linear_operator.utils.cholesky import psd_safe_cholesky
from torch import Tensor
from torch.nn.functional import softplus

from pik_kernel.dense_mll import _qualifies as dense_qualifies
from pik_kernel.kernels import PhysicsInformedKernel

__all__ = ["AnalyticMLLClosure", "analytic_mll_closure"]

_LOG_2PI = math.log(2 * math.pi)
_SOFTPLUS_THRESHOLD = 20.0  # torch's softplus is the identity above it


ValueAndSlope = Callable[[Tensor], tuple[Tensor, Tensor]]


def _constraint_map(constraint: Interval | None) -> ValueAndSlope | None:
    r"""``raw -> (value, d value / d raw)`` of a constraint, or ``None`` if not supported.

    Supported: no constraint or one that is not enforced (the value is the raw parameter; the
    optimiser's bounds hold it, as BoTorch's noise constraint does), and a softplus with a
    lower bound only (gpytorch's ``Positive`` and ``GreaterThan``)."""
    if constraint is None or not constraint.enforced:
        return lambda raw: (raw, torch.ones_like(raw))
    transform = constraint._transform
    softplus_like = transform is softplus or (
        isinstance(transform, torch.nn.Softplus) and transform.beta == 1
        and transform.threshold == _SOFTPLUS_THRESHOLD)
    if not softplus_like or math.isfinite(float(constraint.upper_bound)):
        return None
    bound = float(constraint.lower_bound)

    def value_and_slope(raw: Tensor) -> tuple[Tensor, Tensor]:
        slope = torch.where(raw > _SOFTPLUS_THRESHOLD, torch.ones_like(raw), torch.sigmoid(raw))
        return softplus(raw) + bound, slope

    return value_and_slope


class AnalyticMLLClosure:
    r"""``fit_gpytorch_mll``'s loss closure for a Causal-PIK GP: ``closure()`` returns the loss
    and the gradients of the raw noise, constant, output scale and magnitude scale (the
    order of ``get_parameters(mll, requires_grad=True)``).

    Args:
        mll: The exact marginal log likelihood of a qualifying model (see the module
            docstring), in training mode.
    """

    def __init__(self, mll: ExactMarginalLogLikelihood) -> None:
        model = mll.model
        self.model = model
        self.likelihood = model.likelihood
        self.scale_kernel = model.covar_module
        self.kernel = model.covar_module.base_kernel
        self.X, self.y = model.train_inputs[0], model.train_targets
        noise_covar = self.likelihood.noise_covar
        self.noise_map = _constraint_map(noise_covar.raw_noise_constraint)
        self.scale_map = _constraint_map(self.scale_kernel.raw_outputscale_constraint)
        self.magnitude_map = _constraint_map(self.kernel.raw_magnitude_scale_constraint)
        self.noise_prior = getattr(noise_covar, "noise_prior", None)
        self.parameters = {
            "likelihood.noise_covar.raw_noise": noise_covar.raw_noise,
            "mean_module.raw_constant": model.mean_module.raw_constant,
            "covar_module.raw_outputscale": self.scale_kernel.raw_outputscale,
            "covar_module.base_kernel.raw_magnitude_scale": self.kernel.raw_magnitude_scale,
        }

    def _similarity_and_slope(self, ell: Tensor) -> tuple[Tensor, Tensor]:
        r"""The base Gram matrix ``K_b`` (``n x n``) and ``dK_b / d ell``."""
        with torch.no_grad():
            cos, gap = self.kernel._gram_parts(self.X, self.X)  # D x n x n
        sim = self.kernel._similarity(cos, gap, ell)
        dsim = sim * gap / (ell * ell)  # psd: d exp(-gap / ell) / d ell = exp(.) gap / ell^2
        if self.kernel.variant != "psd":  # paper: d (1 + gap / ell)^-1 / d ell
            dsim = dsim / (1.0 + gap / ell)
        m, dm = sim.mean(dim=-3), dsim.mean(dim=-3)
        grow = torch.exp(m - 1.0)
        return m * grow, grow * (1.0 + m) * dm

    def __call__(self, **kwargs) -> tuple[Tensor, tuple[Tensor, ...]]:
        p = self.parameters
        with torch.no_grad():
            noise, d_noise = self.noise_map(p["likelihood.noise_covar.raw_noise"])
            scale, d_scale = self.scale_map(p["covar_module.raw_outputscale"])
            ell, d_ell = self.magnitude_map(p["covar_module.base_kernel.raw_magnitude_scale"])
            ell = ell.reshape(())
            base, d_base = self._similarity_and_slope(ell)
            n = self.y.shape[-1]
            K = scale * base + noise * torch.eye(n, dtype=base.dtype, device=base.device)
            L = psd_safe_cholesky(K)
            r = (self.y - p["mean_module.raw_constant"]).unsqueeze(-1)
            alpha = torch.cholesky_solve(r, L)
            K_inv = torch.cholesky_inverse(L)
            W = alpha @ alpha.T - K_inv  # d(log N)/dK = W / 2
            log_lik = -0.5 * (n * _LOG_2PI + (r * alpha).sum()) - L.diagonal().log().sum()
            g_noise = 0.5 * W.diagonal().sum()
            if self.noise_prior is not None:  # log N(log sigma^2; loc, scale^2) - log sigma^2
                loc, sd = self.noise_prior.loc, self.noise_prior.scale
                z = (noise.log() - loc) / sd
                log_lik = log_lik + (-noise.log() - sd.log() - 0.5 * _LOG_2PI - 0.5 * z * z).sum()
                g_noise = g_noise - (1.0 + z / sd) / noise
            g_scale = 0.5 * (W * base).sum()
            g_ell = 0.5 * scale * (W * d_base).sum()
            g_const = alpha.sum()
            loss = -log_lik / n
            grads = (-(g_noise * d_noise).reshape(p["likelihood.noise_covar.raw_noise"].shape) / n,
                     -g_const.reshape(p["mean_module.raw_constant"].shape) / n,
                     -(g_scale * d_scale).reshape(p["covar_module.raw_outputscale"].shape) / n,
                     -(g_ell * d_ell).reshape(
                         p["covar_module.base_kernel.raw_magnitude_scale"].shape) / n)
        return loss, grads


def _qualifies(mll: ExactMarginalLogLikelihood) -> bool:
    if not dense_qualifies(mll):  # an exact single-output GP of the simple kind
        return False
    model = mll.model
    covar = model.covar_module
    if type(model.mean_module) is not ConstantMean or type(covar) is not ScaleKernel \
            or type(covar.base_kernel) is not PhysicsInformedKernel \
            or getattr(model.mean_module, "raw_constant_constraint", None) is not None:
        return False
    if covar.batch_shape or covar.base_kernel.batch_shape or covar.base_kernel.active_dims \
            is not None or model.train_inputs[0].dim() != 2:
        return False
    noise_covar = model.likelihood.noise_covar
    constraints = (noise_covar.raw_noise_constraint, covar.raw_outputscale_constraint,
                   covar.base_kernel.raw_magnitude_scale_constraint)
    if any(_constraint_map(c) is None for c in constraints):
        return False
    priors = [name for name, *_ in model.named_priors()]
    if priors not in ([], ["likelihood.noise_covar.noise_prior"]):
        return False
    prior = getattr(noise_covar, "noise_prior", None)
    if prior is not None and type(prior) is not LogNormalPrior:
        return False
    trainable = list(get_parameters(mll, requires_grad=True).values())
    ours = [noise_covar.raw_noise, model.mean_module.raw_constant, covar.raw_outputscale,
            covar.base_kernel.raw_magnitude_scale]
    return len(trainable) == len(ours) and all(a is b for a, b in zip(trainable, ours))


def analytic_mll_closure(mll: ExactMarginalLogLikelihood) -> AnalyticMLLClosure | None:
    r"""The closed-form loss closure of ``mll`` for ``fit_gpytorch_mll(mll, closure=...)``, or
    ``None`` if the model does not qualify (see the module docstring).

    Args:
        mll: The exact marginal log likelihood of a Causal-PIK GP on ``n x d`` training
            inputs, in training mode.
    """
    return AnalyticMLLClosure(mll) if _qualifies(mll) else None
