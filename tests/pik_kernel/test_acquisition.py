"""Gradient-based acquisition with the network kernel: PHYRE's ball, the cache's autograd path,
and optimize_continuous's defaults (untimed: benchmarks/acquisition_speed.py times them)."""

import warnings

import pytest
import torch
from botorch.acquisition import UpperConfidenceBound, qUpperConfidenceBound
from botorch.models import SingleTaskGP
from botorch.optim import optimize_acqf
from gpytorch.kernels import ScaleKernel
from hypothesis import given, settings
from hypothesis import strategies as st

from pik_kernel.acquisition import category_features, optimize_continuous, torch_threads
from pik_kernel.action_space import TensorActionSpace
from pik_kernel.effects import CachedEffects, FunctionEffects
from pik_kernel.effects.network import NetworkEffects
from pik_kernel.kernels import PhysicsInformedKernel
from puzzles.families import get_family
from puzzles.families.phyre.actions import BallAction


@pytest.fixture(scope="module")
def phyre():
    task = get_family("phyre").load_puzzle("00007:008")
    return task, TensorActionSpace(task), NetworkEffects(task)  # the task's fold network


@pytest.fixture(scope="module")
def basic():
    puzzle = get_family("vt").load_puzzle("Basic")
    return puzzle, TensorActionSpace(puzzle), NetworkEffects.pretrained("vt", puzzle)


def _gp(effects, X, seed=0):
    Y = torch.rand(len(X), 1, dtype=torch.float64, generator=torch.Generator().manual_seed(seed))
    return SingleTaskGP(X, Y, covar_module=ScaleKernel(PhysicsInformedKernel(effects)))


def _optimiser_warnings(caught):
    return [w for w in caught if "ptimization" in str(w.message)]


def test_the_phyre_ball_is_differentiable_in_x_y_and_r(phyre):
    _, space, net = phyre
    assert net.differentiable
    _, X = space.sobol_candidates(12, seed=0)
    x = X.clone().requires_grad_(True)
    (grad,) = torch.autograd.grad(net(x).sum(), x)
    assert (grad != 0).any(dim=0).all()  # the centre and the radius all move the effects
    # Autograd runs on the unrounded ball: within a pixel of the simulated (rounded) one.
    torch.testing.assert_close(net(x).detach(), net(X), atol=0.05, rtol=0)


@pytest.mark.parametrize("family, name", [("phyre", "00007:008"), ("vt", "Basic")])
def test_network_gradients_match_finite_differences(family, name):
    puzzle = get_family(family).load_puzzle(name)
    float32 = NetworkEffects(puzzle)
    # The same network in float64 (graphs included), so that finite differences resolve.
    net = NetworkEffects(puzzle, network=float32.network.double(), step=float32.step)
    _, X = TensorActionSpace(puzzle).sobol_candidates(2, seed=0)
    for row in X:
        x = row[None].clone().requires_grad_(True)
        assert torch.autograd.gradcheck(net, (x,), eps=1e-6, atol=1e-6, rtol=1e-4)


def test_optimize_acqf_with_the_phyre_network(phyre):
    _, space, net = phyre
    _, X = space.sobol_candidates(10, seed=0)
    gp = _gp(CachedEffects(net), X)
    with torch_threads(1):  # a few rows a call: threads would only wait for each other
        x, value = optimize_acqf(UpperConfidenceBound(gp, beta=2.0), bounds=space.bounds(),
                                 q=1, num_restarts=2, raw_samples=16, options={"maxiter": 5},
                                 retry_on_optimization_warning=False)
    assert x.shape == (1, 3) and torch.isfinite(value)
    assert isinstance(space.decode(x)[0], BallAction)
    assert torch.all((x >= 0) & (x <= 1))


@pytest.mark.parametrize("mixed", [True, False])
@pytest.mark.parametrize("level", ["basic", "phyre"])
def test_the_default_path_runs_without_optimiser_warnings(request, level, mixed):
    _, space, net = request.getfixturevalue(level)
    _, X = space.sobol_candidates(10, seed=1)
    acq = UpperConfidenceBound(_gp(CachedEffects(net), X), beta=2.0)
    threads = torch.get_num_threads()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        x, value = optimize_continuous(acq, space, mixed=mixed, num_restarts=2, raw_samples=16,
                                       options={"maxiter": 5})
    assert not _optimiser_warnings(caught)
    assert x.shape == (1, space.dim) and torch.isfinite(value)
    assert torch.get_num_threads() == threads  # restored
    if mixed and space.cat_dims:
        assert float(x[0, space.cat_dims[0]]) in {0.0, 1.0, 2.0}


def test_optimize_continuous_proposes_q_actions(basic):
    _, space, net = basic
    _, X = space.sobol_candidates(8, seed=2)
    acq = qUpperConfidenceBound(_gp(CachedEffects(net), X), beta=2.0)
    x, _ = optimize_continuous(acq, space, q=2, num_restarts=2, raw_samples=16,
                               options={"maxiter": 3})
    assert x.shape == (2, 3) and len(space.decode(x)) == 2


def test_bad_arguments_name_the_value(basic, phyre):
    assert category_features(phyre[1]) == [{}]
    assert category_features(basic[1]) == [{2: 0.0}, {2: 1.0}, {2: 2.0}]
    acq = UpperConfidenceBound(_gp(CachedEffects(basic[2]), basic[1].sobol_candidates(4)[1]), 2.0)
    with pytest.raises(ValueError, match="q must be at least 1, got 0"):
        optimize_continuous(acq, basic[1], q=0)
    with pytest.raises(ValueError, match="n must be at least 1 or None, got 0"):
        with torch_threads(0):
            pass


def test_illegal_actions_have_a_zero_gradient(basic):
    _, space, net = basic
    actions, X = space.sobol_candidates(64, seed=0, legal_only=False)
    illegal = X[~torch.as_tensor(space.legal_mask(actions))][:3]
    assert len(illegal)
    x = illegal.clone().requires_grad_(True)
    out = net(x)
    assert out.requires_grad and torch.all(out == 0)  # connected: autograd.grad works
    (grad,) = torch.autograd.grad(out.sum(), x)
    assert torch.all(grad == 0)


def _smooth(a):
    return torch.stack([torch.sin(3 * a[..., 0]) + a[..., 1], a[..., 0] * a[..., 1] - 0.3,
                        torch.cos(2 * a[..., 1]), a[..., 0] ** 2], -1).reshape(*a.shape[:-1], 2, 2)


def _smooth_effects():
    model = FunctionEffects(_smooth, num_objects=2, effect_dim=2)
    model.differentiable = True
    return model


@settings(max_examples=25, deadline=None)
@given(b=st.integers(1, 4), q=st.integers(1, 2), n=st.integers(2, 6), seed=st.integers(0, 999),
       at_a_training_point=st.booleans())
def test_cached_gradients_equal_the_models_in_a_batched_posterior(b, q, n, seed,
                                                                    at_a_training_point):
    g = torch.Generator().manual_seed(seed)
    X = torch.rand(n, 2, dtype=torch.float64, generator=g)
    test = torch.rand(b, q, 2, dtype=torch.float64, generator=g)
    if at_a_training_point:  # a restart started on an observed action
        test[0, 0] = X[0]
    cached = CachedEffects(_smooth_effects())
    cached.prefetch(X)
    cached.prefetch(test[:1])  # cached and new rows alike
    grads, values = [], []
    for effects in (cached, _smooth_effects()):
        gp = _gp(effects, X, seed)
        gp.covar_module.base_kernel.magnitude_scale = 0.7
        gp.eval()
        x = test.clone().requires_grad_(True)
        posterior = gp.posterior(x)  # b x q: cross-covariances and the variance diagonal
        value = torch.stack([posterior.mean.sum(), posterior.variance.sum()])
        grads.append(torch.autograd.grad(value.sum(), x)[0])
        values.append(value.detach())
    torch.testing.assert_close(values[0], values[1])
    torch.testing.assert_close(grads[0], grads[1])


def test_overrides_keep_their_values_under_autograd():
    cached = CachedEffects(_smooth_effects())
    rows = torch.rand(3, 2, dtype=torch.float64)
    observed = torch.full((2, 2), 5.0, dtype=torch.float64)
    cached.override(rows[1], observed)
    x = rows[None].expand(2, 3, 2).clone().requires_grad_(True)
    out = cached(x)
    torch.testing.assert_close(out[:, 1].detach(), observed.expand(2, 2, 2))
    torch.testing.assert_close(out[:, 0].detach(), _smooth(rows[0]).expand(2, 2, 2))
    (grad,) = torch.autograd.grad(out.sum(), x)
    assert grad[0].abs().sum() > 0  # repeated batch slices: the first copy gets the gradient


def test_a_second_backward_on_the_same_actions_recomputes():
    cached = CachedEffects(_smooth_effects())
    X = torch.rand(4, 2, dtype=torch.float64)
    acq = UpperConfidenceBound(_gp(cached, X), beta=2.0)
    x = torch.rand(3, 1, 2, dtype=torch.float64, requires_grad=True)
    first = torch.autograd.grad(acq(x).sum(), x)[0]
    second = torch.autograd.grad(acq(x).sum(), x)[0]  # the first graph is freed by now
    torch.testing.assert_close(first, second)
    assert len(cached) <= len(X)  # the optimiser's points were not cached
