"""Posterior maps and their figure for a user's own fitted BoTorch model and action space."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest
import torch
from botorch.fit import fit_gpytorch_mll
from botorch.models import SingleTaskGP
from gpytorch.mlls import ExactMarginalLogLikelihood
from PIL import Image

from pik_kernel.action_space import TensorActionSpace
from pik_kernel.posterior import model_posterior_maps, plot_model_posterior
from puzzles import Action, load_puzzle

GRID = (12, 5)
# The encoding's tool column is an index, not in [0, 1]; the float model is the point of its test.
pytestmark = pytest.mark.filterwarnings("ignore::botorch.exceptions.warnings.InputDataWarning")


@pytest.fixture(scope="module")
def fitted():
    r"""A plain BoTorch GP (its own RBF kernel) on four made-up scores of Basic's placements."""
    space = TensorActionSpace(load_puzzle("Basic"))
    actions = [Action("obj1", 80.0, 300.0), Action("obj1", 140.0, 350.0),
               Action("obj2", 400.0, 450.0), Action("obj3", 500.0, 300.0)]
    scores = [0.8, 0.0, 0.3, 0.1]
    torch.manual_seed(0)
    gp = SingleTaskGP(space.encode(actions), torch.tensor(scores, dtype=space.dtype)[:, None])
    fit_gpytorch_mll(ExactMarginalLogLikelihood(gp.likelihood, gp))
    gp.eval()
    return gp, space, list(zip(actions, scores))


def test_maps_are_the_models_mean_on_legal_cells(fitted):
    gp, space, _ = fitted
    maps = model_posterior_maps(gp, space, grid=GRID)
    assert list(maps) == list(space.categories)
    xs, ys, mean = maps["obj1"]
    assert mean.shape == (5, 12)
    legal = space.legal_mask([Action("obj1", x, y) for y in ys for x in xs]).reshape(5, 12)
    assert np.array_equal(np.isfinite(mean), legal) and legal.any()
    i, j = np.argwhere(legal)[0]
    with torch.no_grad():
        expected = gp.posterior(space.encode([Action("obj1", xs[j], ys[i])])).mean.item()
    assert mean[i, j] == pytest.approx(expected)
    same = model_posterior_maps(gp, space.puzzle, grid=GRID)["obj1"].mean  # a puzzle will do
    assert np.array_equal(same, mean, equal_nan=True)


def test_the_figure_is_a_png(fitted, tmp_path):
    matplotlib.use("Agg")
    gp, space, observations = fitted
    path = plot_model_posterior(gp, space, tmp_path / "figs" / "mine.png", observations,
                                grid=GRID, label="my GP", dpi=50)
    with Image.open(path) as image:
        assert image.format == "PNG" and image.width > image.height > 50
        pixels = np.asarray(image.convert("RGB"))
    assert pixels.std() > 10  # not a blank canvas
    bare = plot_model_posterior(gp, space, tmp_path / "bare.png", grid=GRID, dpi=50)
    assert bare.stat().st_size > 0


def test_a_float_model_and_a_third_continuous_value():
    puzzle = load_puzzle("phyre:00007:008")
    space = TensorActionSpace(puzzle)
    X = torch.rand(6, space.dim, generator=torch.Generator().manual_seed(0)).float()
    X[:, space.cat_dims] = 0.0
    gp = SingleTaskGP(X, torch.rand(6, 1, generator=torch.Generator().manual_seed(1)).float())
    gp.eval()
    maps = model_posterior_maps(gp, space, grid=4, fixed=[0.05])
    (mean,) = [m.mean for m in maps.values()]
    assert mean.shape == (4, 4) and np.isfinite(mean).any()
    with pytest.raises(ValueError, match="fixed must give the 1 continuous value"):
        model_posterior_maps(gp, space, grid=4, fixed=[0.1, 0.2])
