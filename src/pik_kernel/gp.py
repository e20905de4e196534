r"""Fitting a GP the way the Causal-PIK agents do, with the robust retry, in one place.

A fit is ``fit_gpytorch_mll`` on the exact marginal likelihood of a model built by the caller,
through :func:`~pik_kernel.dense_mll.dense_mll_closure` when the model qualifies (the same
values and gradients, without gpytorch's dispatch).
Numerical trouble (:data:`NUMERICAL_ERRORS`) is handled by the caller retrying once with
``robust=True``: then the Cholesky factorisations get the jitter ``jitter``
(``gpytorch.settings.cholesky_jitter``, in :func:`robust_retry`) and the likelihood's noise
variance is bounded below by ``min_noise``. Used by
:class:`~pik_kernel.agents.causal_pik.BOAgent` and :mod:`pik_kernel.posterior`::

    for robust in (False, True):
        try:
            with robust_retry(robust, jitter):
                model = fit_model(make_model, train_X, train_Y, robust=robust, jitter=jitter,
                                  min_noise=min_noise)
                ...  # use the posterior under the same settings
            break
        except NUMERICAL_ERRORS:
            ...

Caveat: the jitter only acts inside :func:`robust_retry`; :func:`fit_model` enters it for the
fit itself, but a posterior evaluated afterwards needs the caller's own ``robust_retry``.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterator, Mapping
from contextlib import ExitStack, contextmanager

import gpytorch
import linear_operator
import numpy as np
from botorch.exceptions.errors import ModelFittingError
from botorch.exceptions.warnings import InputDataWarning, OptimizationWarning
from botorch.fit import fit_gpytorch_mll
from botorch.models.model import Model
from gpytorch.constraints import GreaterThan
from gpytorch.likelihoods import GaussianLikelihood
from gpytorch.mlls import ExactMarginalLogLikelihood
from linear_operator.utils.warnings import NumericalWarning
from torch import Tensor

from pik_kernel.analytic_mll import analytic_mll_closure
from pik_kernel.dense_mll import dense_mll_closure

__all__ = ["NUMERICAL_ERRORS", "fit_model", "quiet", "robust_retry"]

NUMERICAL_ERRORS = (RuntimeError, ValueError, ArithmeticError, ModelFittingError,
                    np.linalg.LinAlgError)
"""Errors from fitting or the posterior that trigger the retry / fallback path.

``torch.linalg.LinAlgError``, ``NotPSDError`` and ``NanError`` are ``RuntimeError``s."""

MakeModel = Callable[[Tensor, Tensor, GaussianLikelihood | None], Model]
"""``make_model(train_X, train_Y, likelihood)``: a GP; ``likelihood`` is ``None`` (the model's
default) except in the robust retry."""


@contextmanager
def quiet() -> Iterator[None]:
    r"""Silence botorch's and linear_operator's routine warnings (tiny data, jitter)."""
    with warnings.catch_warnings():
        for w in (InputDataWarning, OptimizationWarning, NumericalWarning):
            warnings.simplefilter("ignore", w)
        yield


@contextmanager
def robust_retry(robust: bool, jitter: float) -> Iterator[None]:
    r"""The numerical settings of a fit and its posterior: :func:`quiet`, gpytorch's and
    linear_operator's input checks off, plus ``cholesky_jitter(jitter)`` (float and double)
    when ``robust``.

    The checks (e.g. that an exact GP in training mode is called on its own training inputs,
    with a ``torch.equal`` per call) hold by construction here, since the models are fitted by
    ``fit_gpytorch_mll``; skipping them changes no value, only the time of every
    marginal-likelihood evaluation.
    """
    with ExitStack() as stack:
        stack.enter_context(quiet())
        stack.enter_context(gpytorch.settings.debug(False))
        stack.enter_context(linear_operator.settings.debug(False))
        if robust:
            stack.enter_context(gpytorch.settings.cholesky_jitter(
                float_value=jitter, double_value=jitter))
        yield


def fit_model(make_model: MakeModel, train_X: Tensor, train_Y: Tensor, *, robust: bool,
              jitter: float, min_noise: float,
              warm_state: Mapping[str, Tensor] | None = None, fit: bool = True,
              closed_form: bool = False) -> Model:
    r"""Build a GP with ``make_model`` and fit its hyperparameters (``fit_gpytorch_mll``).

    Args:
        make_model: ``make_model(train_X, train_Y, likelihood) -> Model``.
        train_X: ``n x d`` training inputs.
        train_Y: ``n x 1`` training targets.
        robust: The retry: a ``GaussianLikelihood`` whose noise variance is at least
            ``min_noise``, the Cholesky jitter ``jitter``, and no warm start.
        jitter: Cholesky jitter of the robust retry.
        min_noise: Lower bound of the (standardised) noise variance in the robust retry.
        warm_state: Hyperparameters to start from (``load_state_dict(strict=False)``), e.g.
            the previous fit's ``named_parameters``; ignored when ``robust``.
        fit: ``False`` keeps ``warm_state``'s hyperparameters as they are: the model is only
            conditioned on the data (put in eval mode). Needs ``warm_state``; ignored when
            ``robust``, which always fits.
        closed_form: Take the loss and its gradient from
            :func:`~pik_kernel.analytic_mll.analytic_mll_closure` where the model qualifies
            (the same values to rounding), else from autograd.

    Returns:
        The fitted model (in the mode ``fit_gpytorch_mll`` leaves it: eval).

    Raises:
        Any of :data:`NUMERICAL_ERRORS` on numerical trouble (the caller retries).
    """
    likelihood = None
    if robust:
        likelihood = GaussianLikelihood(noise_constraint=GreaterThan(min_noise))
    with robust_retry(robust, jitter):
        model = make_model(train_X, train_Y, likelihood)
        if warm_state and not robust:
            model.load_state_dict(warm_state, strict=False)
        if fit or robust or not warm_state:
            mll = ExactMarginalLogLikelihood(model.likelihood, model).train()
            closure = analytic_mll_closure(mll) if closed_form else None
            fit_gpytorch_mll(mll, closure=closure or dense_mll_closure(mll))
        else:
            model.eval()
    return model
