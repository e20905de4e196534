"""The posterior maps of Figure 5 (pik_kernel.posterior): shapes, legality, kernels, the plot."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from PIL import Image

from pik_kernel.posterior import (
    PosteriorMap,
    default_observations,
    fit_observations,
    grid_axes,
    make_effects,
    plot_posterior_maps,
    posterior_maps,
)
from puzzles import Action
from puzzles.families.vt.library import load_puzzle

GRID = (20, 8)  # nx, ny: not square, so that a transposed map would fail the shape test


@pytest.fixture(scope="module")
def basic():
    return load_puzzle("Basic")


@pytest.fixture(scope="module")
def observations(basic):
    return default_observations(basic)


@pytest.fixture(scope="module")
def effects(basic):
    return make_effects(basic)


@pytest.fixture(scope="module")
def maps(basic, observations, effects):
    return {k: posterior_maps(basic, observations, k, GRID, effects=effects if k == "pik"
                              else None) for k in ("pik", "rbf")}


def test_default_observations_are_a_near_success_and_a_failure(observations):
    (good, s_good), (bad, s_bad) = observations
    assert isinstance(good, Action) and isinstance(bad, Action)
    assert 0.5 < s_good < 1.0
    assert s_bad == 0.0


def test_grid_axes_are_cell_centres(basic):
    xs, ys = grid_axes(basic, (4, 2))
    np.testing.assert_allclose(xs, [75, 225, 375, 525])
    np.testing.assert_allclose(ys, [150, 450])
    with pytest.raises(ValueError):
        grid_axes(basic, 0)


def test_grid_axes_follow_the_action_space_bounds(basic):
    from types import SimpleNamespace

    xs, ys = grid_axes(basic.action_space, (4, 2))  # the space itself: the same grid
    np.testing.assert_array_equal(xs, grid_axes(basic, (4, 2))[0])
    np.testing.assert_array_equal(ys, grid_axes(basic, (4, 2))[1])
    space = SimpleNamespace(lower=np.array([-1.0, 10.0, 0.0]), upper=np.array([1.0, 20.0, 5.0]))
    xs, ys = grid_axes(space, (2, 5))  # only the first two continuous values
    np.testing.assert_allclose(xs, [-0.5, 0.5])
    np.testing.assert_allclose(ys, [11, 13, 15, 17, 19])
    with pytest.raises(ValueError, match="two continuous values"):
        grid_axes(SimpleNamespace(lower=np.zeros(1), upper=np.ones(1)), 3)


def test_maps_are_keyed_by_the_space_categories(basic, maps):
    for by_category in maps.values():
        assert list(by_category) == basic.action_space.categories


def test_fixed_values_must_fit_the_space(basic, observations):
    with pytest.raises(ValueError, match="fixed must give the 0 continuous value"):
        posterior_maps(basic, observations, "rbf", grid=2, fixed=[1.0])


def test_shapes(basic, maps):
    xs_want, ys_want = grid_axes(basic, GRID)
    for by_tool in maps.values():
        assert list(by_tool) == basic.tool_names
        for m in by_tool.values():
            assert isinstance(m, PosteriorMap)
            xs, ys, mean = m
            np.testing.assert_allclose(xs, xs_want)
            np.testing.assert_allclose(ys, ys_want)
            assert mean.shape == (GRID[1], GRID[0])


def test_nan_exactly_on_illegal_cells(basic, maps):
    xs, ys = grid_axes(basic, GRID)
    for by_tool in maps.values():
        for tool, m in by_tool.items():
            legal = np.array([[basic.is_legal((tool, x, y)) for x in xs] for y in ys])
            assert legal.any() and not legal.all()
            np.testing.assert_array_equal(np.isnan(m.mean), ~legal)
            assert np.isfinite(m.mean[legal]).all()
    # Row 0 is the bottom of the world: the cell at (15, 37.5) is inside the ledge.
    assert np.isnan(maps["pik"]["obj1"].mean[0, 0])


def test_pik_and_rbf_maps_differ(maps):
    for tool in maps["pik"]:
        a, b = maps["pik"][tool].mean, maps["rbf"][tool].mean
        assert np.nanmax(np.abs(a - b)) > 0.05
    # Causal-PIK carries the near success over to the other tools' placements that push the
    # ball the same way; RBF only sees a different tool at the same place.
    for tool in ("obj2", "obj3"):
        assert np.nanmax(maps["pik"][tool].mean) > np.nanmax(maps["rbf"][tool].mean) + 0.1


@pytest.mark.parametrize("kernel", ["pik", "rbf"])
def test_fit_reproduces_the_observations(basic, observations, effects, kernel):
    model, space = fit_observations(basic, observations, kernel,
                                    effects=effects if kernel == "pik" else None)
    X = space.encode([a for a, _ in observations])
    with torch.no_grad():
        mean = model.posterior(X).mean.squeeze(-1).numpy()
    np.testing.assert_allclose(mean, [s for _, s in observations], atol=0.1)


def test_bad_arguments(basic, observations):
    with pytest.raises(ValueError):
        posterior_maps(basic, observations, "matern", grid=2)
    with pytest.raises(ValueError):
        fit_observations(basic, [], "rbf")
    with pytest.raises(KeyError):
        default_observations(load_puzzle("Gap"))


def test_plot_written(basic, observations, maps, tmp_path):
    path = plot_posterior_maps(basic, observations, tmp_path / "sub" / "post.png", maps=maps,
                               dpi=60)
    assert path.exists()
    with Image.open(path) as img:
        w, h = img.size
    assert w > h > 100  # 2 rows x 3 columns and a colour bar


def test_plot_computes_its_own_maps(basic, observations, tmp_path):
    path = plot_posterior_maps(basic, observations, tmp_path / "tiny.png", grid=4, dpi=40)
    assert path.stat().st_size > 1000


def test_fit_model_robust_retry_and_warm_start():
    from botorch.models import SingleTaskGP

    from pik_kernel.gp import fit_model

    gen = torch.Generator().manual_seed(0)
    X = torch.rand(8, 2, generator=gen, dtype=torch.float64)
    Y = (3 * X.sum(-1, keepdim=True)).sin()
    built = []

    def make(train_X, train_Y, likelihood):
        built.append(likelihood)
        return SingleTaskGP(train_X, train_Y, likelihood=likelihood)

    plain = fit_model(make, X, Y, robust=False, jitter=1e-3, min_noise=0.05)
    assert built[-1] is None
    robust = fit_model(make, X, Y, robust=True, jitter=1e-3, min_noise=0.05,
                       warm_state={"likelihood.noise_covar.raw_noise": torch.tensor([9.0])})
    assert built[-1] is robust.likelihood
    assert robust.likelihood.noise.item() >= 0.05  # the noise floor (the warm state ignored)
    warm = {k: v.detach().clone() for k, v in plain.named_parameters()}
    again = fit_model(make, X, Y, robust=False, jitter=1e-3, min_noise=0.05, warm_state=warm)
    for k, v in again.named_parameters():
        torch.testing.assert_close(v, warm[k], atol=1e-3, rtol=1e-3)  # starts at the optimum
