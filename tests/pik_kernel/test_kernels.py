"""Tests of the Causal-PIK kernel (``pik_kernel.kernels``) and the effect-model protocol."""

from __future__ import annotations

import io
import math
import pickle
import unittest
import warnings

import pytest
import torch
from botorch.fit import fit_gpytorch_mll
from botorch.models import SingleTaskGP
from botorch.optim.utils import get_parameters
from gpytorch.kernels import ScaleKernel
from gpytorch.mlls import ExactMarginalLogLikelihood
from gpytorch.priors import GammaPrior
from gpytorch.test.base_kernel_test_case import BaseKernelTestCase
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from linear_operator.utils.errors import NotPSDError
from torch import nn

from pik_kernel import (
    CachedEffects,
    EffectModel,
    FunctionEffects,
    LookupEffects,
    PhysicsInformedKernel,
    nearest_psd,
)

# ---------------------------------------------------------------------------- helpers


def toy_effects(x: torch.Tensor) -> torch.Tensor:
    """``... x n x d -> ... x n x 2 x 2`` for any ``d``; object 2 is at rest when ``x_0 <= 0``."""
    o1 = torch.stack([x[..., 0], x[..., -1]], dim=-1)
    gate = (x[..., :1] > 0).to(x.dtype)
    o2 = torch.stack([torch.sin(x.sum(-1)), torch.cos(2 * x[..., 0])], dim=-1) * gate
    return torch.stack([o1, o2], dim=-2)


TOY = FunctionEffects(toy_effects, num_objects=2, effect_dim=2)


class ToyModule(nn.Module):
    """An ``nn.Module`` effect model (with a parameter) accepting actions of any dimension."""

    def __init__(self) -> None:
        super().__init__()
        self.num_objects = 2
        self.effect_dim = 2
        self.weight = nn.Parameter(torch.tensor([[1.0, 0.5], [0.3, 2.0]]))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return toy_effects(x) @ self.weight


class LinearEffects(nn.Module):
    """A fixed random linear map from 2-D actions to D=2 x s=2 effects, with dropout.

    Dropout makes train mode observable: in train mode the effects would be random.
    """

    def __init__(self, seed: int = 0) -> None:
        super().__init__()
        self.num_objects = 2
        self.effect_dim = 2
        gen = torch.Generator().manual_seed(seed)
        self.linear = nn.Linear(2, 4)
        with torch.no_grad():
            self.linear.weight.copy_(torch.randn(4, 2, generator=gen))
            self.linear.bias.copy_(torch.randn(4, generator=gen))
        self.dropout = nn.Dropout(0.5)
        self.modes_seen: list[bool] = []

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        self.modes_seen.append(self.training)
        return self.dropout(self.linear(x)).reshape(*x.shape[:-1], 2, 2)


def directions(n: int, radius: float = 1.0, offset: float = 0.0) -> torch.Tensor:
    """``n x 2`` effects of equal magnitude ``radius``, evenly spread ``360 / n`` degrees apart."""
    th = offset + torch.arange(n, dtype=torch.float64) * 2 * math.pi / n
    return radius * torch.stack([th.cos(), th.sin()], dim=-1)


def lookup_kernel(table: torch.Tensor, **kwargs) -> tuple[PhysicsInformedKernel, torch.Tensor]:
    """A float64 kernel on a ``N x D x s`` effect table and the actions ``0..N-1`` indexing it."""
    scale = kwargs.pop("magnitude_scale", 1.0)
    kernel = PhysicsInformedKernel(LookupEffects(table), **kwargs).to(torch.float64)
    kernel.magnitude_scale = scale  # set in float64, not float32-then-cast
    x = torch.arange(table.shape[0], dtype=torch.float64).unsqueeze(-1)
    return kernel, x


def gram(table: torch.Tensor, **kwargs) -> torch.Tensor:
    kernel, x = lookup_kernel(table, **kwargs)
    with torch.no_grad():
        return kernel(x).to_dense()


def reference_kernel(ea, eb, variant="psd", scale=1.0, eps=1e-6) -> float:
    """Independent scalar implementation of the kernel on two ``D x s`` effect tensors."""
    sims = []
    for a, b in zip(ea.tolist(), eb.tolist(), strict=True):
        ra = math.sqrt(sum(v * v for v in a))
        rb = math.sqrt(sum(v * v for v in b))
        za, zb = ra <= eps, rb <= eps
        if za and zb:
            cos = 1.0
        elif za or zb:
            cos = 0.0
        else:
            cos = sum(p * q for p, q in zip(a, b, strict=True)) / (ra * rb)
        dr = abs(ra - rb)
        if variant == "psd":
            sims.append((1 + cos) / 2 * math.exp(-dr / scale))
        else:
            sims.append(max(0.0, cos) / (1 + dr / scale))
    m = sum(sims) / len(sims)
    return m * math.exp(m - 1)


def min_eig(matrix: torch.Tensor) -> float:
    return torch.linalg.eigvalsh(matrix).min().item()


# ---------------------------------------------------------------------------- GPyTorch's suite


class TestPsdKernelGPyTorchSuite(BaseKernelTestCase, unittest.TestCase):
    """GPyTorch's generic kernel tests (batching, active_dims, getitem, pickling, dtype)."""

    seed = 0
    variant = "psd"

    def create_kernel_no_ard(self, **kwargs):
        return PhysicsInformedKernel(TOY, variant=self.variant, magnitude_scale=0.7, **kwargs)

    # No ARD: the kernel has no per-dimension lengthscales; the base class skips the ARD tests.


class TestPaperKernelGPyTorchSuite(TestPsdKernelGPyTorchSuite):
    variant = "paper"


class TestCachedModuleKernelGPyTorchSuite(TestPsdKernelGPyTorchSuite):
    """Same suite with an ``nn.Module`` effect model behind a cache."""

    def create_kernel_no_ard(self, **kwargs):
        return PhysicsInformedKernel(CachedEffects(ToyModule()), variant=self.variant, **kwargs)


# ---------------------------------------------------------------------------- hand-computed values

# Effects of four actions on two objects.
A = [[1.0, 0.0], [0.0, 1.0]]
B = [[0.0, 1.0], [0.0, 2.0]]
C = [[0.0, 0.0], [0.0, 0.0]]  # nothing moves
OPP = [[-1.0, 0.0], [0.0, 1.0]]  # object 1 opposite to A, object 2 as in A
TABLE = torch.tensor([A, B, C, OPP], dtype=torch.float64)


def f(m: float) -> float:
    return m * math.exp(m - 1)


E1, E2 = math.exp(-1), math.exp(-2)
HAND = {
    # (variant, scale): {(i, j): k}
    ("psd", 1.0): {
        (0, 1): f((0.5 + E1) / 2),  # obj1 orthogonal: 1/2; obj2 parallel, |1-2| = 1: e^-1
        (0, 2): f(0.5 * E1),  # zero vs non-zero: direction 1/2, magnitude gap 1
        (2, 2): 1.0,  # zero vs zero
        (0, 3): f(0.5),  # obj1 opposite: 0; obj2 identical: 1
        (1, 2): f((0.5 * E1 + 0.5 * E2) / 2),
        (0, 0): 1.0,
    },
    ("psd", 2.0): {(0, 1): f((0.5 + math.exp(-0.5)) / 2)},
    ("paper", 1.0): {
        (0, 1): f(0.25),  # obj1 max(0, cos) = 0; obj2 1 / (1 + 1) = 1/2
        (0, 2): 0.0,  # exactly one zero effect per object -> 0
        (2, 2): 1.0,  # both zero -> 1
        (0, 3): f(0.5),
        (1, 2): 0.0,
        (0, 0): 1.0,
    },
    ("paper", 2.0): {(0, 1): f(1 / 3)},  # obj2 1 / (1 + 1/2) = 2/3
}


@pytest.mark.parametrize(("variant", "scale"), list(HAND))
def test_hand_computed_values(variant, scale):
    K = gram(TABLE, variant=variant, magnitude_scale=scale)
    for (i, j), expected in HAND[(variant, scale)].items():
        assert K[i, j].item() == pytest.approx(expected, abs=1e-12), (i, j)
        assert K[j, i].item() == pytest.approx(expected, abs=1e-12), (j, i)


def test_values_at_45_degrees_and_scaled_magnitudes():
    table = torch.tensor(
        [[[1.0, 0.0]], [[math.sqrt(0.5), math.sqrt(0.5)]], [[3.0, 4.0]], [[6.0, 8.0]]],
        dtype=torch.float64,
    )
    c = math.sqrt(0.5)
    psd, paper = gram(table, magnitude_scale=2.0), gram(table, variant="paper", magnitude_scale=2.0)
    assert psd[0, 1].item() == pytest.approx(f((1 + c) / 2), abs=1e-12)
    assert paper[0, 1].item() == pytest.approx(f(c), abs=1e-12)
    # parallel, magnitudes 5 and 10, scale 2
    assert psd[2, 3].item() == pytest.approx(f(math.exp(-2.5)), abs=1e-12)
    assert paper[2, 3].item() == pytest.approx(f(1 / 3.5), abs=1e-12)


def test_eps_threshold_defines_zero_effects():
    table = torch.tensor([[[0.0, 0.0]], [[1e-9, -1e-9]], [[1.0, 0.0]]], dtype=torch.float64)
    for variant in ("psd", "paper"):
        K = gram(table, variant=variant, eps=1e-6)
        assert K[0, 1].item() == pytest.approx(1.0)  # tiny effect counts as zero
        K = gram(table, variant=variant, eps=0.0)
        assert K[0, 0].item() == pytest.approx(1.0)
        assert K[0, 1].item() < 1.0  # with eps=0 only exact zeros are zero
    assert gram(table, variant="paper", eps=0.0)[0, 1].item() == 0.0


@pytest.mark.parametrize("variant", ["psd", "paper"])
def test_matches_reference_implementation(variant):
    gen = torch.Generator().manual_seed(3)
    table = torch.randn(12, 3, 2, generator=gen, dtype=torch.float64)
    table[torch.rand(12, 3, generator=gen) < 0.3] = 0.0
    table[5] = table[2]  # a duplicated action
    kernel, x = lookup_kernel(table, variant=variant, magnitude_scale=0.6)
    x2 = torch.tensor([[1.0], [5.0], [7.0]], dtype=torch.float64)
    with torch.no_grad():
        K = kernel(x).to_dense()
        K12 = kernel(x, x2).to_dense()
        diag_pairs = kernel.forward(x[:3], x2, diag=True)
    for i in range(12):
        for j in range(12):
            ref = reference_kernel(table[i], table[j], variant, 0.6)
            assert K[i, j].item() == pytest.approx(ref, abs=1e-12)
        for j, idx in enumerate([1, 5, 7]):
            ref = reference_kernel(table[i], table[idx], variant, 0.6)
            assert K12[i, j].item() == pytest.approx(ref, abs=1e-12)
    for i, idx in enumerate([1, 5, 7]):
        ref = reference_kernel(table[i], table[idx], variant, 0.6)
        assert diag_pairs[i].item() == pytest.approx(ref, abs=1e-12)


# ---------------------------------------------------------------------------- PSD properties


@st.composite
def effect_block(draw, num_objects: int) -> torch.Tensor:
    kind = draw(st.sampled_from(["spread", "zeros", "random", "sparse", "collinear"]))
    n = draw(st.integers(1, 24))
    seed = draw(st.integers(0, 2**31 - 1))
    gen = torch.Generator().manual_seed(seed)
    radius = draw(st.sampled_from([1e-3, 0.1, 1.0, 10.0, 1e3]))
    if kind == "spread":  # equal magnitudes, evenly spread directions, per-object offsets
        objs = [directions(n, radius, offset=draw(st.floats(0, 2 * math.pi))) for _ in range(2)]
        cols = [objs[o % 2] for o in range(num_objects)]
        if draw(st.booleans()):  # independent shuffles per object
            cols = [c[torch.randperm(n, generator=gen)] for c in cols]
        return torch.stack(cols, dim=1)
    if kind == "zeros":
        return torch.zeros(n, num_objects, 2, dtype=torch.float64)
    if kind == "collinear":  # one direction, varied magnitudes
        mags = torch.rand(n, num_objects, 1, generator=gen, dtype=torch.float64) * radius
        return mags * torch.tensor([0.6, 0.8], dtype=torch.float64)
    table = torch.randn(n, num_objects, 2, generator=gen, dtype=torch.float64) * radius
    if kind == "sparse":  # mostly zero effects
        table[torch.rand(n, num_objects, generator=gen) < 0.7] = 0.0
    return table


@st.composite
def structured_tables(draw) -> torch.Tensor:
    num_objects = draw(st.integers(1, 3))
    blocks = draw(st.lists(effect_block(num_objects), min_size=1, max_size=3))  # mixtures
    table = torch.cat(blocks)
    if draw(st.booleans()):  # duplicated actions
        idx = draw(st.lists(st.integers(0, table.shape[0] - 1), min_size=1, max_size=10))
        table = torch.cat([table, table[idx]])
    return table


SCALES = st.sampled_from([1e-2, 0.3, 1.0, 3.0, 1e2])
HYPOTHESIS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@HYPOTHESIS
@given(table=structured_tables(), scale=SCALES)
def test_psd_variant_is_psd_on_structured_effects(table, scale):
    K = gram(table, magnitude_scale=scale)
    n = K.shape[-1]
    assert min_eig(K) >= -1e-6 * n


@settings(max_examples=60, deadline=None)
@given(table=structured_tables(), scale=SCALES, variant=st.sampled_from(["psd", "paper"]))
def test_both_variants_symmetric_bounded_unit_diagonal(table, scale, variant):
    kernel, x = lookup_kernel(table, variant=variant, magnitude_scale=scale)
    with torch.no_grad():
        K = kernel(x).to_dense()
        diag = kernel(x, diag=True)
    assert torch.allclose(K, K.T, atol=1e-12)
    assert K.min().item() >= 0.0
    assert K.max().item() <= 1.0 + 1e-12
    assert torch.allclose(diag, torch.ones_like(diag), atol=1e-12)
    assert torch.allclose(diag, K.diagonal(), atol=1e-12)


@pytest.mark.parametrize("n", [5, 8, 12, 16, 40])
@pytest.mark.parametrize("num_objects", [1, 3])
def test_psd_variant_on_evenly_spread_directions(n, num_objects):
    table = torch.stack([directions(n, offset=0.1 * o) for o in range(num_objects)], dim=1)
    assert min_eig(gram(table)) >= -1e-6 * n


# ---------------------------------------------------------------------------- paper counterexample

PAPER_MIN_EIG = 1 - math.sqrt(2) * math.exp(math.sqrt(2) / 2 - 1)  # = -0.0551473


def test_paper_variant_counterexample_is_not_psd():
    """D=1, 8 equal-magnitude effects 45 degrees apart: the paper's kernel is not PSD.

    The Gram matrix is circulant with first row ``[1, c, 0, 0, 0, 0, 0, c]``,
    ``c = f(cos 45deg)``, ``f(m) = m exp(m - 1)``; its eigenvalue for the alternating
    eigenvector is ``1 - 2c = 1 - sqrt(2) exp(sqrt(2)/2 - 1)``.
    """
    table = directions(8).unsqueeze(1)
    K = gram(table, variant="paper")
    assert PAPER_MIN_EIG == pytest.approx(-0.0551473, abs=1e-7)
    assert min_eig(K) == pytest.approx(PAPER_MIN_EIG, abs=1e-10)
    alternating = torch.tensor([(-1.0) ** i for i in range(8)], dtype=torch.float64)
    assert (alternating @ K @ alternating).item() < 0  # an explicit bad quadratic form
    # The same actions under the default variant are fine; so is the projection.
    assert min_eig(gram(table)) >= 0
    projected = nearest_psd(K)
    assert min_eig(projected) >= -1e-12
    assert torch.allclose(projected, projected.T)
    # Any number of directions >= 8 also breaks the paper kernel (5 directions do not).
    assert min_eig(gram(directions(5).unsqueeze(1), variant="paper")) == pytest.approx(0.7494584)
    assert min_eig(gram(directions(12).unsqueeze(1), variant="paper")) < -0.06


def test_paper_variant_gp_fails_without_enough_noise():
    """Documented behaviour: the paper Gram matrix is returned as is; Cholesky jitter cannot fix
    an eigenvalue of -0.055 * outputscale, so a GP with little noise raises NotPSDError."""
    table = directions(8).unsqueeze(1)
    x = torch.arange(8, dtype=torch.float64).unsqueeze(-1)
    y = torch.linspace(-1, 1, 8, dtype=torch.float64).unsqueeze(-1)
    kernel = PhysicsInformedKernel(LookupEffects(table), variant="paper")
    gp = SingleTaskGP(x, y, train_Yvar=torch.full_like(y, 1e-6), covar_module=ScaleKernel(kernel))
    gp.eval()
    with warnings.catch_warnings(), pytest.raises(NotPSDError):
        warnings.simplefilter("ignore")
        gp.posterior(x).variance  # noqa: B018
    psd_gp = SingleTaskGP(
        x,
        y,
        train_Yvar=torch.full_like(y, 1e-6),
        covar_module=ScaleKernel(PhysicsInformedKernel(LookupEffects(table))),
    )
    psd_gp.eval()
    assert torch.isfinite(psd_gp.posterior(x).variance).all()


# ---------------------------------------------------------------------------- batch, diag, dtype


def test_batched_kernel_has_per_batch_magnitude_scale():
    gen = torch.Generator().manual_seed(0)
    table = torch.randn(10, 2, 2, generator=gen, dtype=torch.float64)
    scales = torch.tensor([0.3, 1.0, 4.0], dtype=torch.float64)
    kernel = PhysicsInformedKernel(
        LookupEffects(table), batch_shape=torch.Size([3]), magnitude_scale=scales.view(3, 1, 1)
    ).to(torch.float64)
    assert kernel.magnitude_scale.shape == torch.Size([3, 1, 1])
    x = torch.randint(0, 10, (3, 6, 1), generator=gen).to(torch.float64)
    with torch.no_grad():
        K = kernel(x).to_dense()
        diag = kernel(x, diag=True)
    assert K.shape == torch.Size([3, 6, 6]) and diag.shape == torch.Size([3, 6])
    for b in range(3):
        single, _ = lookup_kernel(table, magnitude_scale=scales[b].item())
        with torch.no_grad():
            assert torch.allclose(K[b], single(x[b]).to_dense(), atol=1e-12)
    assert torch.allclose(diag, K.diagonal(dim1=-2, dim2=-1), atol=1e-12)


def test_effect_model_batch_shapes_and_cross_covariance():
    kernel = PhysicsInformedKernel(TOY).double()
    x1 = torch.randn(4, 2, 7, 3, dtype=torch.float64)
    x2 = torch.randn(2, 5, 3, dtype=torch.float64)  # broadcasts against 4 x 2
    with torch.no_grad():
        K = kernel(x1, x2).to_dense()
    assert K.shape == torch.Size([4, 2, 7, 5])
    with torch.no_grad():
        ref = kernel(x1[1, 0], x2[0]).to_dense()
    assert torch.allclose(K[1, 0], ref)


def test_active_dims_slice_inputs_before_the_effect_model():
    seen: list[torch.Size] = []

    def recording(x):
        seen.append(x.shape)
        return toy_effects(x)

    kernel = PhysicsInformedKernel(FunctionEffects(recording, 2), active_dims=[1, 3])
    x = torch.randn(6, 5)
    with torch.no_grad():
        K = kernel(x).to_dense()
        ref = PhysicsInformedKernel(TOY)(x[:, [1, 3]]).to_dense()
    assert all(s[-1] == 2 for s in seen)
    assert torch.allclose(K, ref)


def test_dtype_moves_and_mixed_dtypes():
    module = ToyModule()
    kernel = PhysicsInformedKernel(module)
    x64 = torch.randn(5, 3, dtype=torch.float64)
    with torch.no_grad():
        K = kernel(x64).to_dense()  # float32 model, float64 inputs: input cast to the model
    assert K.dtype == torch.float64
    kernel = kernel.to(torch.float64)
    assert kernel.dtype == torch.float64
    assert module.weight.dtype == torch.float64  # registered submodule moves with the kernel
    assert kernel.magnitude_scale.dtype == torch.float64
    with torch.no_grad():
        K64 = kernel(x64).to_dense()
    assert K64.dtype == torch.float64
    assert torch.allclose(K, K64, atol=1e-5)


@pytest.mark.parametrize(
    "make_model",
    [lambda: TOY, lambda: CachedEffects(ToyModule()), lambda: LookupEffects(TABLE)],
    ids=["function", "cached-module", "lookup"],
)
def test_pickle_and_torch_save_roundtrip(make_model):
    kernel = PhysicsInformedKernel(
        make_model(), variant="paper", magnitude_scale=0.4, magnitude_scale_prior=GammaPrior(2, 2)
    )
    x = torch.tensor([[0.0, 1.0], [1.0, -0.5], [2.0, 0.3], [3.0, 2.0]])
    with torch.no_grad():
        K = kernel(x).to_dense()
    buffer = io.BytesIO()
    torch.save(kernel, buffer)
    buffer.seek(0)
    for restored in (torch.load(buffer, weights_only=False), pickle.loads(pickle.dumps(kernel))):
        assert restored.variant == "paper"
        assert torch.allclose(restored.magnitude_scale, kernel.magnitude_scale)
        with torch.no_grad():
            assert torch.allclose(restored(x).to_dense(), K)
        assert len(list(restored.named_priors())) == 1


def test_magnitude_scale_parameter_constraint_and_prior():
    kernel = PhysicsInformedKernel(TOY, magnitude_scale_prior=GammaPrior(3.0, 6.0))
    assert kernel.magnitude_scale.item() == pytest.approx(1.0)
    kernel.magnitude_scale = 0.25
    assert kernel.magnitude_scale.item() == pytest.approx(0.25)
    assert [n for n, _ in kernel.named_parameters()] == ["raw_magnitude_scale"]
    assert kernel.raw_magnitude_scale.requires_grad
    (name, _, prior, _, _), *_ = kernel.named_priors()
    assert name == "magnitude_scale_prior" and isinstance(prior, GammaPrior)
    x = torch.randn(6, 2)
    kernel(x).to_dense().sum().backward()
    assert kernel.raw_magnitude_scale.grad is not None
    with pytest.raises(ValueError):
        PhysicsInformedKernel(TOY, variant="nope")
    with pytest.raises(TypeError):
        PhysicsInformedKernel(lambda x: x)
    with pytest.raises(ValueError):
        PhysicsInformedKernel(TOY, ard_num_dims=2)


def test_bad_effect_shapes_are_reported():
    bad = FunctionEffects(lambda x: x.unsqueeze(-1), num_objects=2, effect_dim=2, validate=False)
    with pytest.raises(ValueError, match="batch_shape x n x D x s"):
        PhysicsInformedKernel(bad)(torch.randn(3, 2)).to_dense()


def test_effects_are_detached_unless_differentiable_or_asked():
    x = torch.randn(5, 2, requires_grad=True)
    with pytest.raises(RuntimeError, match="optimize_acqf_discrete"):
        PhysicsInformedKernel(LinearEffects())(x).to_dense()  # not declared differentiable
    K = PhysicsInformedKernel(LinearEffects(), detach_effects=True)(x).to_dense()
    assert torch.autograd.grad(K.sum(), x, allow_unused=True)[0] is None
    with torch.no_grad():
        PhysicsInformedKernel(LinearEffects())(x).to_dense()  # no gradient wanted: fine
    for kernel in (PhysicsInformedKernel(LinearEffects(), detach_effects=False),
                   PhysicsInformedKernel(_declared(LinearEffects()))):
        (grad,) = torch.autograd.grad(kernel(x).to_dense().sum(), x)
        assert torch.isfinite(grad).all() and grad.abs().sum() > 0


def _declared(model):
    model.differentiable = True
    return model


# ---------------------------------------------------------------------------- effect models


def test_protocol_and_wrappers():
    assert isinstance(TOY, EffectModel)
    assert isinstance(LookupEffects(TABLE), EffectModel)
    assert isinstance(ToyModule(), EffectModel)
    assert isinstance(CachedEffects(TOY), EffectModel)
    assert not isinstance(lambda x: x, EffectModel)
    x = torch.tensor([[[1.0], [3.0]], [[0.0], [2.0]]])
    assert torch.equal(LookupEffects(TABLE)(x), TABLE[x[..., 0].long()])
    with pytest.raises(IndexError):
        LookupEffects(TABLE)(torch.tensor([[4.0]]))


def test_cached_effects_reuse_rows():
    calls: list[int] = []

    def counting(x):
        calls.append(x.shape[0])
        return toy_effects(x)

    cached = CachedEffects(FunctionEffects(counting, 2))
    x = torch.randn(6, 3)
    x[4] = x[1]  # duplicate row: computed once
    first = cached(x)
    assert calls == [5] and cached.misses == 5 and cached.hits == 1
    batch = torch.stack([x, x.flip(0)])  # batch_shape 2 x n x d, all rows known
    assert torch.equal(cached(batch), toy_effects(batch))
    assert calls == [5]
    assert torch.equal(first, toy_effects(x))
    cached(x.double())  # different dtype -> different bytes -> new keys
    assert calls == [5, 5]
    kernel = PhysicsInformedKernel(cached)
    for _ in range(3):
        kernel(x).to_dense()
    assert calls == [5, 5]
    assert cached(torch.empty(0, 3)).shape == torch.Size([0, 2, 2])
    cached.clear()
    assert len(cached) == 0


def test_cached_effects_lru_limit():
    cached = CachedEffects(TOY, max_size=3)
    x = torch.randn(5, 2)
    out = cached(x)
    assert len(cached) == 3
    assert torch.equal(out, toy_effects(x))
    assert torch.equal(cached(x[:2]), toy_effects(x[:2]))  # evicted rows are recomputed


def test_cached_effects_hit_override_and_prefetch():
    calls: list[torch.Tensor] = []

    def counting(x):
        calls.append(x.clone())
        return toy_effects(x)

    cached = CachedEffects(FunctionEffects(counting, 2))
    x = torch.randn(5, 3, dtype=torch.float64)
    cached.prefetch(torch.stack([x, x]))  # batch_shape 2 x n x d: each distinct row once
    assert len(calls) == 1 and torch.equal(calls[0], x)
    first = cached(x)
    assert torch.equal(cached(x), first) and len(calls) == 1  # hits: the same values
    assert (cached.misses, cached.hits) == (5, 15)
    observed = torch.full((2, 2), 7.0)
    got = cached.override(x[2], observed)  # the real rollout's effects win over the model
    assert got.dtype == x.dtype and torch.equal(got, observed.double())
    after = cached(x)
    assert torch.equal(after[2], observed.double()) and len(calls) == 1
    assert torch.equal(after[[0, 1, 3, 4]], first[[0, 1, 3, 4]])
    new = torch.randn(3, dtype=torch.float64)
    cached.override(new, torch.zeros(2, 2))  # a row never seen: never sent to the model
    assert torch.equal(cached(new.unsqueeze(0)), torch.zeros(1, 2, 2, dtype=torch.float64))
    assert len(calls) == 1
    with pytest.raises(ValueError, match="D x s"):
        cached.override(x[0], torch.zeros(2, 3))
    cached.clear()  # forgets overrides too
    assert torch.equal(cached(x), first)


def test_cached_effects_reference_a_module_without_owning_it():
    module = ToyModule()
    cached = CachedEffects(module)
    gp_like = ScaleKernel(PhysicsInformedKernel(cached))
    assert not any("weight" in name for name, _ in gp_like.named_parameters())
    assert all(m is not module for m in gp_like.modules())
    assert not any("weight" in key for key in gp_like.state_dict())
    gp_like.double()  # a cast of the GP still reaches the module
    assert module.weight.dtype == torch.float64 and not module.weight.requires_grad
    gp_like.train()
    assert not module.training
    assert "ToyModule" in repr(cached)


def test_cached_effects_answer_a_repeated_query_without_rekeying(monkeypatch):
    import pik_kernel.effects.cache as cache_module

    keyed: list[int] = []
    row_keys = cache_module._row_keys
    monkeypatch.setattr(cache_module, "_row_keys", lambda f: keyed.append(len(f)) or row_keys(f))
    cached = CachedEffects(TOY)
    x = torch.randn(4, 2, dtype=torch.float64)
    first = cached(x)
    for _ in range(3):  # the same tensor, unchanged: answered from the last query
        assert torch.equal(cached(x), first)
    assert keyed == [4] and (cached.misses, cached.hits) == (4, 12)
    cached.override(x[1], torch.full((2, 2), 7.0))  # keys its one row; forgets the last query
    assert torch.equal(cached(x)[1], torch.full((2, 2), 7.0, dtype=torch.float64))
    assert keyed == [4, 1, 4]
    x[0] += 1.0  # an in-place change is a new query
    assert torch.equal(cached(x)[0], TOY(x)[0]) and keyed == [4, 1, 4, 4]
    assert torch.equal(cached(x.clone()), cached(x)) and keyed == [4, 1, 4, 4, 4, 4]
    with torch.inference_mode():
        frozen = x.clone()
        assert torch.equal(cached(frozen), cached(frozen))


@settings(max_examples=40, deadline=None)
@given(rows=st.lists(st.lists(st.floats(-1e3, 1e3, allow_subnormal=False), min_size=3,
                              max_size=3), min_size=1, max_size=12),
       repeat=st.lists(st.integers(0, 11), max_size=8), batch=st.integers(1, 3))
def test_cached_effects_equal_uncached(rows, repeat, batch):
    x = torch.tensor(rows, dtype=torch.float64)
    x = torch.cat([x, x[[i % len(x) for i in repeat]]])  # repeated rows
    actions = x.expand(batch, *x.shape)
    cached = CachedEffects(TOY)
    for _ in range(2):  # a miss, then hits
        assert torch.equal(cached(actions), TOY(actions))
    assert cached.misses == len({r.numpy().tobytes() for r in x})  # -0.0 is not 0.0


@settings(max_examples=40, deadline=None)
@given(rows=st.lists(st.sampled_from([0.0, -0.0, 1.0, 2.5, -3.0]), min_size=2, max_size=2)
       .map(tuple).flatmap(lambda r: st.lists(st.just(r) | st.tuples(
           st.sampled_from([0.0, -0.0, 1.0]), st.floats(-5, 5)), min_size=1, max_size=20)),
       batch=st.integers(1, 4))
def test_cached_effects_send_distinct_rows_in_order_of_first_appearance(rows, batch):
    calls: list[torch.Tensor] = []

    def counting(x):
        calls.append(x.clone())
        return toy_effects(x)

    x = torch.tensor(rows, dtype=torch.float64)
    actions = torch.cat([x, x.flip(0)]).expand(batch, 2 * len(x), 2)
    cached = CachedEffects(FunctionEffects(counting, 2))
    assert torch.equal(cached(actions), toy_effects(actions))
    seen: dict[bytes, torch.Tensor] = {}
    for r in actions.reshape(-1, 2):
        seen.setdefault(r.numpy().tobytes(), r)
    expect = torch.stack(list(seen.values()))
    assert len(calls) == 1 and calls[0].numpy().tobytes() == expect.numpy().tobytes()
    assert (cached.misses, cached.hits) == (len(seen), actions.shape[0] * actions.shape[1]
                                            - len(seen))


@settings(max_examples=60, deadline=None)
@given(rows=st.lists(st.tuples(st.sampled_from([0.0, -0.0, 1.0, 2.5]), st.floats(-5, 5)),
                     min_size=1, max_size=6),
       batch=st.lists(st.integers(1, 4), min_size=1, max_size=2),
       change=st.none() | st.tuples(st.integers(0, 100), st.integers(0, 100),
                                    st.sampled_from([-0.0, 0.0, 7.0])),
       expand=st.booleans())
def test_cached_effects_of_repeated_batches_equal_keying_every_row(rows, batch, change, expand):
    calls: list[torch.Tensor] = []

    def counting(x):
        calls.append(x.clone())
        return toy_effects(x)

    x = torch.tensor(rows, dtype=torch.float64)
    actions = x.expand(*batch, *x.shape)  # b copies of one n x d tensor, as BoTorch's batch
    if not expand or change is not None:
        actions = actions.contiguous()
    if change is not None:  # one copy differs in one value (-0.0 against 0.0 included)
        flat = actions.view(-1, *x.shape)
        flat[change[0] % len(flat), change[1] % len(x), 0] = change[2]
    cached = CachedEffects(FunctionEffects(counting, 2))
    got = cached(actions)
    reference_calls = list(calls)
    reference = CachedEffects(FunctionEffects(counting, 2))
    expect = reference._lookup(actions)  # every row keyed, one by one
    assert got.is_contiguous() and got.numpy().tobytes() == expect.numpy().tobytes()
    assert len(calls) == 2 * len(reference_calls)
    assert calls[1].numpy().tobytes() == calls[0].numpy().tobytes()  # same rows, same order
    assert (cached.misses, cached.hits) == (reference.misses, reference.hits)


def test_cached_effects_key_the_training_rows_once_in_a_batched_posterior(monkeypatch):
    import pik_kernel.effects.cache as cache_module

    keyed: list[int] = []
    row_keys = cache_module._row_keys
    monkeypatch.setattr(cache_module, "_row_keys", lambda f: keyed.append(len(f)) or row_keys(f))
    train, test = torch.randn(30, 2, dtype=torch.float64), torch.randn(200, 1, 2,
                                                                       dtype=torch.float64)
    # what gpytorch's exact posterior hands the kernel: a slice of cat([train expanded, test])
    joint = torch.cat([train.expand(200, 30, 2), test], dim=-2)[..., :30, :]
    cached = CachedEffects(TOY)
    assert torch.equal(cached(joint), TOY(joint))
    assert keyed == [30] and (cached.misses, cached.hits) == (30, 200 * 30 - 30)


@settings(max_examples=40, deadline=None)
@given(s=st.integers(1, 4), n=st.integers(1, 16), num_objects=st.integers(1, 3),
       seed=st.integers(0, 2**31 - 1), scale=SCALES, sparse=st.booleans())
def test_kernel_with_any_effect_dim(s, n, num_objects, seed, scale, sparse):
    gen = torch.Generator().manual_seed(seed)
    table = torch.randn(n, num_objects, s, generator=gen, dtype=torch.float64)
    if sparse:
        table[torch.rand(n, num_objects, generator=gen) < 0.5] = 0.0
    kernel, x = lookup_kernel(table, magnitude_scale=scale)
    assert kernel.effect_dim == s
    with torch.no_grad():
        K = kernel(x).to_dense()
    assert K.shape == (n, n)
    assert torch.allclose(K.diagonal(), torch.ones(n, dtype=K.dtype), atol=1e-12)
    assert min_eig(K) >= -1e-6 * n


# ---------------------------------------------------------------------------- frozen model in a fit


def test_frozen_effect_model_through_fit_gpytorch_mll():
    effect_model = LinearEffects()
    weight0 = effect_model.linear.weight.detach().clone()
    bias0 = effect_model.linear.bias.detach().clone()
    kernel = PhysicsInformedKernel(effect_model)
    assert not any(p.requires_grad for p in effect_model.parameters())
    assert not effect_model.training

    gen = torch.Generator().manual_seed(1)
    train_X = torch.rand(12, 2, generator=gen, dtype=torch.float64)
    train_Y = (train_X.sum(-1, keepdim=True) * 3).sin()
    gp = SingleTaskGP(train_X, train_Y, covar_module=ScaleKernel(kernel))
    mll = ExactMarginalLogLikelihood(gp.likelihood, gp)
    trainable = get_parameters(mll, requires_grad=True)
    assert "model.covar_module.base_kernel.raw_magnitude_scale" in trainable
    assert not any("effect_model" in name for name in trainable)

    mll.train()
    assert not effect_model.training  # kernel.train() keeps it in eval mode
    effect_model.modes_seen.clear()
    fit_gpytorch_mll(mll)

    assert effect_model.modes_seen and not any(effect_model.modes_seen)  # never ran in train mode
    assert not effect_model.training
    assert not any(p.requires_grad for p in effect_model.parameters())
    assert torch.equal(effect_model.linear.weight, weight0.to(effect_model.linear.weight))
    assert torch.equal(effect_model.linear.bias, bias0.to(effect_model.linear.bias))
    assert abs(kernel.magnitude_scale.item() - 1.0) > 1e-3  # the hyperparameter was learned
    gp.train()
    assert not effect_model.training
    gp.eval()
    posterior = gp.posterior(torch.rand(4, 2, generator=gen, dtype=torch.float64))
    assert torch.isfinite(posterior.mean).all()


@pytest.mark.parametrize("dtype", [torch.float64, torch.float32, torch.bfloat16,
                                   torch.complex128, torch.int64])
def test_repeated_batch_copies_are_told_apart_by_their_bytes(dtype):
    from pik_kernel.effects.cache import _distinct_part

    x = torch.zeros(3, 4, 2, dtype=dtype)
    assert _distinct_part(x).shape == (1, 4, 2)  # three copies of one 4 x 2 tensor
    x[2, 1, 0] = -0.0 if dtype.is_floating_point or dtype.is_complex else 1
    assert _distinct_part(x).shape == (3, 4, 2)  # -0.0 is another key than 0.0
