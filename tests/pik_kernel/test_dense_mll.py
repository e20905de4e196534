"""The dense marginal-likelihood closure (``pik_kernel.dense_mll``) and the kernel's kept Gram
parts: both must change no value, only the time a fit takes."""

from __future__ import annotations

import copy

import torch
from botorch.fit import fit_gpytorch_mll
from botorch.models import MixedSingleTaskGP, SingleTaskGP
from botorch.models.transforms.input import Normalize
from botorch.optim.closures import get_loss_closure_with_grads
from botorch.optim.utils import get_parameters
from gpytorch.kernels import ScaleKernel
from gpytorch.likelihoods import FixedNoiseGaussianLikelihood
from gpytorch.mlls import ExactMarginalLogLikelihood
from hypothesis import given, settings
from hypothesis import strategies as st

from pik_kernel import FunctionEffects, PhysicsInformedKernel
from pik_kernel.dense_mll import dense_mll_closure
from pik_kernel.gp import robust_retry


def _effects(x: torch.Tensor) -> torch.Tensor:
    """``n x 3 -> n x 2 x 2``; object 2 is at rest when ``x_0 <= 0.5``."""
    o1 = torch.stack([x[..., 0] - x[..., 1], x[..., 2]], dim=-1)
    gate = (x[..., :1] > 0.5).to(x.dtype)
    o2 = torch.stack([torch.sin(3 * x.sum(-1)), x[..., 1]], dim=-1) * gate
    return torch.stack([o1, o2], dim=-2)


EFFECTS = FunctionEffects(_effects, num_objects=2, effect_dim=2)


def _data(seed: int, n: int) -> tuple[torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    X = torch.rand(n, 3, generator=g, dtype=torch.float64)
    Y = torch.sin(6 * X[:, :1]) + 0.1 * torch.randn(n, 1, generator=g, dtype=torch.float64)
    return X, Y


def _pik_model(X, Y, variant="psd"):
    return SingleTaskGP(X, Y, covar_module=ScaleKernel(PhysicsInformedKernel(EFFECTS,
                                                                             variant=variant)),
                        input_transform=None)


def _both(mll):
    """Loss and gradients from BoTorch's closure and from the dense one (or the error)."""
    params = get_parameters(mll, requires_grad=True)
    out = []
    for closure in (get_loss_closure_with_grads(mll, parameters=params), dense_mll_closure(mll)):
        try:
            value, grads = closure()
            out.append((value.detach().clone(), [g.clone() for g in grads]))
        except RuntimeError as err:  # e.g. the paper variant's non-PSD Gram matrix
            out.append(type(err))
    return out


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(2, 40),
       kind=st.sampled_from(["pik", "pik-paper", "rbf"]),
       raw=st.lists(st.floats(0.05, 3.0), min_size=4, max_size=4))  # noise raw > 0
def test_dense_closure_equals_botorch_bitwise(seed, n, kind, raw):
    X, Y = _data(seed, n)
    model = SingleTaskGP(X, Y) if kind == "rbf" else _pik_model(
        X, Y, "paper" if kind == "pik-paper" else "psd")
    mll = ExactMarginalLogLikelihood(model.likelihood, model).train()
    with torch.no_grad():  # somewhere other than the initial values
        for p, r in zip(get_parameters(mll, requires_grad=True).values(), raw, strict=False):
            p.fill_(r)
    with robust_retry(False, 1e-6):
        ref, dense = _both(mll)
    if isinstance(ref, type) or isinstance(dense, type):
        assert ref == dense  # both fail alike
        return
    (v1, g1), (v2, g2) = ref, dense
    assert torch.equal(v1, v2)
    assert len(g1) == len(g2) and all(torch.equal(a, b) for a, b in zip(g1, g2, strict=True))


def test_fit_with_the_dense_closure_ends_at_the_same_hyperparameters():
    X, Y = _data(3, 30)
    fitted = []
    for dense in (False, True):
        model = _pik_model(X, Y)
        mll = ExactMarginalLogLikelihood(model.likelihood, model).train()
        with robust_retry(False, 1e-6):
            fit_gpytorch_mll(mll, closure=dense_mll_closure(mll) if dense else None)
        fitted.append({k: v.detach().clone() for k, v in model.named_parameters()})
    assert fitted[0].keys() == fitted[1].keys()
    assert all(torch.equal(fitted[0][k], fitted[1][k]) for k in fitted[0])
    assert not torch.equal(fitted[0]["likelihood.noise_covar.raw_noise"],
                           _pik_model(X, Y).likelihood.noise_covar.raw_noise)  # it did fit


def test_models_that_do_not_qualify_get_no_closure():
    X, Y = _data(0, 12)
    X[:, 2] = (X[:, 2] > 0.5).double()
    models = [
        MixedSingleTaskGP(X, Y, cat_dims=[2]),  # a kernel of lazy tensors
        SingleTaskGP(X, Y, input_transform=Normalize(d=3)),
        SingleTaskGP(X, Y, likelihood=FixedNoiseGaussianLikelihood(torch.full((12,), 0.01))),
        SingleTaskGP(X, torch.cat([Y, Y], dim=-1)),  # two outputs: a batch of GPs
    ]
    for model in models:
        assert dense_mll_closure(ExactMarginalLogLikelihood(model.likelihood, model)) is None


def test_kernel_keeps_the_gram_parts_of_unchanged_inputs_only():
    X, _ = _data(1, 10)
    kernel = PhysicsInformedKernel(EFFECTS)
    first = kernel.forward(X, X)
    assert kernel._gram_cache is not None and kernel._gram_cache.x1 is X
    assert torch.equal(kernel.forward(X, X), first)
    kernel.magnitude_scale = 0.3  # the scale is applied after the kept parts
    assert torch.equal(kernel.forward(X, X), PhysicsInformedKernel(
        EFFECTS, magnitude_scale=0.3).forward(X.clone(), X.clone()))
    X.mul_(0.5)  # modified in place: recomputed
    assert torch.equal(kernel.forward(X, X), PhysicsInformedKernel(
        EFFECTS, magnitude_scale=0.3).forward(X.clone(), X.clone()))
    kernel.double()
    assert kernel._gram_cache is None
    copy.deepcopy(kernel)  # the kept parts do not stop a copy


def test_kernel_keeps_no_parts_that_carry_a_graph():
    X, _ = _data(2, 6)
    X.requires_grad_(True)
    kernel = PhysicsInformedKernel(EFFECTS, detach_effects=False)
    kernel.forward(X, X).sum().backward()
    assert kernel._gram_cache is None and X.grad is not None


def test_kernel_notices_an_override_of_the_cached_effects():
    from pik_kernel import CachedEffects

    X, _ = _data(4, 8)
    effects = CachedEffects(EFFECTS)
    kernel = PhysicsInformedKernel(effects)
    before = kernel.forward(X, X)
    effects.override(X[0], torch.tensor([[1.0, 0.0], [0.0, 2.0]], dtype=torch.float64))
    after = kernel.forward(X, X)
    assert not torch.equal(before, after)
    assert torch.equal(after, PhysicsInformedKernel(effects).forward(X, X.clone()))
