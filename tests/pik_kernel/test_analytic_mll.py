"""The closed-form loss and gradient of a Causal-PIK GP against autograd's."""

from __future__ import annotations

import math

import pytest
import torch
from botorch.fit import fit_gpytorch_mll
from botorch.models import SingleTaskGP
from botorch.optim.utils import get_parameters
from gpytorch.constraints import GreaterThan
from gpytorch.kernels import RBFKernel, ScaleKernel
from gpytorch.likelihoods import GaussianLikelihood
from gpytorch.mlls import ExactMarginalLogLikelihood
from gpytorch.priors import GammaPrior
from hypothesis import given, settings
from hypothesis import strategies as st
from test_dense_mll import EFFECTS, _data  # the same effects and data as the dense closure's

from pik_kernel import PhysicsInformedKernel
from pik_kernel.agents.bo_config import GPConfig
from pik_kernel.analytic_mll import analytic_mll_closure
from pik_kernel.dense_mll import dense_mll_closure
from pik_kernel.gp import robust_retry


def _model(X, Y, variant="psd", likelihood=None):
    kernel = ScaleKernel(PhysicsInformedKernel(EFFECTS, variant=variant))
    return SingleTaskGP(X, Y, covar_module=kernel, likelihood=likelihood, input_transform=None)


def _mll(model):
    return ExactMarginalLogLikelihood(model.likelihood, model).train()


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(2, 40),
       variant=st.sampled_from(["psd", "paper"]), prior=st.booleans(),
       raw=st.tuples(st.floats(0.05, 3.0), st.floats(-2, 2), st.floats(-25, 25),
                     st.floats(-25, 25)))
def test_closed_form_loss_and_gradients_equal_autograd(seed, n, variant, prior, raw):
    X, Y = _data(seed, n)
    likelihood = None if prior else GaussianLikelihood(noise_constraint=GreaterThan(1e-3))
    mll = _mll(_model(X, Y, variant, likelihood))
    with torch.no_grad():  # somewhere other than the initial values (raw noise > 0)
        for p, r in zip(get_parameters(mll, requires_grad=True).values(), raw, strict=True):
            p.fill_(r)
    closed = analytic_mll_closure(mll)
    assert closed is not None
    with robust_retry(False, 1e-6):
        try:
            v1, g1 = dense_mll_closure(mll)()
        except RuntimeError as err:  # e.g. the paper variant's non-PSD Gram matrix
            with pytest.raises(type(err)):
                closed()
            return
        v2, g2 = closed()
    assert math.isclose(v1.item(), v2.item(), rel_tol=1e-9, abs_tol=1e-12)
    for a, b in zip(g1, g2, strict=True):
        assert a.shape == b.shape
        assert torch.allclose(a, b, rtol=1e-7, atol=1e-10)


def test_a_closed_form_fit_ends_where_autograd_does():
    X, Y = _data(3, 30)
    fitted = []
    for closure in (dense_mll_closure, analytic_mll_closure):
        mll = _mll(_model(X, Y))
        with robust_retry(False, 1e-6):
            fit_gpytorch_mll(mll, closure=closure(mll))
        fitted.append(torch.cat([p.detach().flatten() for p in mll.parameters()]))
    assert torch.allclose(fitted[0], fitted[1], rtol=1e-5, atol=1e-7)
    start = torch.cat([p.detach().flatten() for p in _mll(_model(X, Y)).parameters()])
    assert not torch.allclose(fitted[0], start)  # it did fit


def test_models_the_closed_form_does_not_cover_get_no_closure():
    X, Y = _data(0, 12)
    other_prior = _model(X, Y)
    other_prior.covar_module.register_prior("outputscale_prior", GammaPrior(2.0, 0.15),
                                            "outputscale")
    models = [
        SingleTaskGP(X, Y),  # BoTorch's RBF GP
        SingleTaskGP(X, Y, covar_module=ScaleKernel(RBFKernel())),
        other_prior,
    ]
    for model in models:
        assert analytic_mll_closure(_mll(model)) is None


def test_the_config_names_the_choice():
    assert GPConfig().gradients == "autograd"
    with pytest.raises(ValueError, match="GPConfig.gradients"):
        GPConfig(gradients="numeric")
