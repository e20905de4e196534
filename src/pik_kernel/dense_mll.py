r"""The exact marginal log likelihood of a small GP, evaluated on dense tensors.

Under BoTorch's settings (``fast_computations`` off, so ``log_prob`` factorises the whole
covariance) ``ExactMarginalLogLikelihood`` of a GP on ``n <= 4096`` points is a Cholesky
factorisation of ``K + noise * I`` and a triangular solve. Evaluating it through gpytorch's
lazy tensors, distributions and module walks costs several milliseconds per evaluation at the
sizes of a Causal-PIK fit (tens to about a hundred points), most of it dispatch.
:func:`dense_mll_closure` builds a loss closure for ``botorch.fit.fit_gpytorch_mll`` that does the
same floating-point operations on plain tensors, in the same order:

* the kernel matrix from ``covar_module.forward(X, X)``, the mean from ``mean_module(X)`` and
  the noise from ``likelihood.noise_covar``, added as gpytorch's ``AddedDiagLinearOperator``
  does;
* ``psd_safe_cholesky`` (so ``cholesky_jitter`` and the retries apply as before), made
  contiguous as linear_operator's ``cholesky`` does, then
  ``torch.distributions.MultivariateNormal``'s Mahalanobis term and half log-determinant;
* the log priors of ``model.named_priors()``, collected once instead of on every call, added
  in the same order, then the division by ``n``.

The values and gradients are bitwise those of BoTorch's own closure (tested), so a fit takes
the same L-BFGS-B steps and ends at the same hyperparameters.

Caveat: only models of the simple kind qualify (:func:`dense_mll_closure` returns ``None``
otherwise, and the caller falls back to BoTorch's closure): an exact GP with a plain
``GaussianLikelihood``, a single output (``n`` training targets), no input transform, no added
loss terms, gpytorch's default NaN policy, and a kernel whose ``forward`` returns a tensor.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import gpytorch
import torch
from botorch.optim.closures import ForwardBackwardClosure
from botorch.optim.utils import get_parameters
from gpytorch.likelihoods import GaussianLikelihood
from gpytorch.mlls import ExactMarginalLogLikelihood
from linear_operator.utils.cholesky import psd_safe_cholesky
from torch import Tensor
from torch.distributions.multivariate_normal import _batch_mahalanobis

__all__ = ["dense_mll_closure"]

_LOG_2PI = math.log(2 * math.pi)


def _qualifies(mll: ExactMarginalLogLikelihood) -> bool:
    model = mll.model
    if type(mll) is not ExactMarginalLogLikelihood or type(model.likelihood) is not \
            GaussianLikelihood or mll.likelihood is not model.likelihood:
        return False
    if getattr(model, "input_transform", None) is not None or len(model.train_inputs) != 1:
        return False
    if model.train_targets.dim() != 1 or any(True for _ in model.added_loss_terms()):
        return False
    return gpytorch.settings.observation_nan_policy.value() == "ignore"


def _negative_mll(mll: ExactMarginalLogLikelihood) -> Callable[[], Tensor] | None:
    r"""``-mll(model(X), y)`` as a function of the current hyperparameters, or ``None`` if the
    kernel's ``forward`` does not return a tensor."""
    model = mll.model
    X, y = model.train_inputs[0], model.train_targets
    n = y.shape[-1]
    priors = [(module, prior, closure) for _, module, prior, closure, _ in model.named_priors()]
    with torch.no_grad():
        if not isinstance(model.covar_module.forward(X, X), Tensor):
            return None

    def forward() -> Tensor:
        noise = model.likelihood.noise_covar(shape=y.shape).to_dense()
        covariance = model.covar_module.forward(X, X) + noise
        scale_tril = psd_safe_cholesky(covariance).contiguous()
        diff = y - model.mean_module(X)
        mahalanobis = _batch_mahalanobis(scale_tril, diff)
        half_log_det = scale_tril.diagonal(dim1=-2, dim2=-1).log().sum(-1)
        res = -0.5 * (n * _LOG_2PI + mahalanobis) - half_log_det
        for module, prior, closure in priors:
            term = prior.log_prob(closure(module))
            res.add_(term.view(*term.shape[:res.ndim], -1).sum(dim=-1))
        return -res.div_(n)

    return forward


def dense_mll_closure(mll: ExactMarginalLogLikelihood) -> ForwardBackwardClosure | None:
    r"""A forward-backward loss closure of ``mll`` on dense tensors, for
    ``fit_gpytorch_mll(mll, closure=...)``; ``None`` if the model does not qualify (see the
    module docstring), in which case BoTorch's own closure is the one to use.

    Args:
        mll: The exact marginal log likelihood of a single-output exact GP on ``n x d``
            training inputs, in training mode.

    Returns:
        The closure over the parameters that require grad (in ``named_parameters`` order, as
        ``fit_gpytorch_mll_scipy`` expects), or ``None``.
    """
    if not _qualifies(mll):
        return None
    forward = _negative_mll(mll)
    if forward is None:
        return None
    return ForwardBackwardClosure(forward, get_parameters(mll, requires_grad=True))
