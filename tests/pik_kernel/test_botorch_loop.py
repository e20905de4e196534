"""The kernel in a plain BoTorch loop: continuous, discrete and mixed acquisition optimisation."""

import pytest
import torch
from botorch.acquisition import UpperConfidenceBound, qUpperConfidenceBound
from botorch.models import SingleTaskGP
from botorch.optim import optimize_acqf, optimize_acqf_discrete, optimize_acqf_mixed
from gpytorch.kernels import ScaleKernel

from pik_kernel.action_space import TensorActionSpace
from pik_kernel.dynamics.network import DynamicsNetwork, NetworkConfig
from pik_kernel.effects import CachedEffects, SimulatorEffects
from pik_kernel.effects.network import NetworkEffects
from pik_kernel.kernels import PhysicsInformedKernel
from puzzles.families import get_family


@pytest.fixture(scope="module")
def setup():
    puzzle = get_family("vt").load_puzzle("Basic")
    space = TensorActionSpace(puzzle)
    _, X = space.sobol_candidates(24, seed=0)
    torch.manual_seed(0)
    net = DynamicsNetwork(NetworkConfig(hidden=16, rounds=1)).double()
    Y = torch.linspace(0, 1, len(X), dtype=torch.float64).unsqueeze(-1)
    return puzzle, space, X, Y, net


def _gp(effects, X, Y):
    return SingleTaskGP(X, Y, covar_module=ScaleKernel(PhysicsInformedKernel(effects)))


def test_effects_have_gradients_in_the_placement_point(setup):
    puzzle, space, X, _, net = setup
    model = NetworkEffects(puzzle, space, network=net, params=None)
    assert model.differentiable
    x = X[:6].clone().requires_grad_(True)
    e = model(x)
    (grad,) = torch.autograd.grad(e.sum(), x)
    assert grad[:, :2].abs().sum() > 0 and torch.all(grad[:, 2] == 0)
    torch.testing.assert_close(e.detach(), model(X[:6]))  # the same values without autograd


@pytest.mark.parametrize("q", [1, 2])
def test_optimize_acqf_with_the_network(setup, q):
    puzzle, space, X, Y, net = setup
    gp = _gp(CachedEffects(NetworkEffects(puzzle, space, network=net)), X, Y)
    acq = UpperConfidenceBound(gp, beta=2.0) if q == 1 else qUpperConfidenceBound(gp, beta=2.0)
    cand, value = optimize_acqf(acq, bounds=space.bounds(), q=q, num_restarts=2,
                                raw_samples=16, options={"maxiter": 5})
    assert cand.shape == (q, 3) and torch.isfinite(value).all()


@pytest.mark.parametrize("q", [1, 2])
def test_optimize_acqf_discrete_with_the_simulator(setup, q):
    puzzle, space, X, Y, _ = setup
    gp = _gp(CachedEffects(SimulatorEffects(puzzle, space)), X[:12], Y[:12])
    acq = UpperConfidenceBound(gp, beta=2.0) if q == 1 else qUpperConfidenceBound(gp, beta=2.0)
    cand, _ = optimize_acqf_discrete(acq, q=q, choices=X[12:])
    assert cand.shape == (q, 3)
    assert all(any(torch.equal(c, x) for x in X[12:]) for c in cand)


def test_optimize_acqf_names_the_remedy_without_gradients(setup):
    puzzle, space, X, Y, _ = setup
    gp = _gp(CachedEffects(SimulatorEffects(puzzle, space)), X[:12], Y[:12])
    with pytest.raises(RuntimeError, match=r"SimulatorEffects \(in CachedEffects\) is not "
                                           r"differentiable.*optimize_acqf_discrete"):
        optimize_acqf(UpperConfidenceBound(gp, beta=2.0), bounds=space.bounds(), q=1,
                      num_restarts=1, raw_samples=4)


def test_optimize_acqf_mixed_over_the_tools(setup):
    puzzle, space, X, Y, net = setup
    gp = _gp(CachedEffects(NetworkEffects(puzzle, space, network=net)), X, Y)
    tools = [{space.cat_dims[0]: float(k)} for k in range(len(space.categories))]
    cand, _ = optimize_acqf_mixed(UpperConfidenceBound(gp, beta=2.0), bounds=space.bounds(),
                                  q=1, num_restarts=2, raw_samples=16,
                                  fixed_features_list=tools, options={"maxiter": 5})
    assert cand.shape == (1, 3) and float(cand[0, 2]) in {0.0, 1.0, 2.0}
