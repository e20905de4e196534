r"""The posterior picture of the Causal-PIK paper's Figure 5: what the GP believes after two tries.

For one level and a few observed actions (typically two: a near success and a failure), fit the
GP each agent would fit to just those observations and map its posterior mean score over the
puzzle's action space: one map per category of the space (:attr:`~puzzles.actions.ActionSpace
.categories`), over its first two continuous values in world units (between
:attr:`~puzzles.actions.ActionSpace.lower` and :attr:`~puzzles.actions.ActionSpace.upper`;
any further continuous values held fixed). For Virtual Tools that is one map per tool over the
placement point ``(x, y)``:

* the **Physics-Informed kernel** (:class:`~pik_kernel.agents.causal_pik.CausalPIKAgent`)
  compares actions by their causal effects, so the belief spreads to every placement, of *any*
  tool, that pushes the objects the same way as an observed action: a success with one tool
  raises the mean of the other tools' placements that have the same effect, and the regions
  that have no effect stay near the prior;
* the **RBF kernel** (:class:`~pik_kernel.agents.causal_pik.RBFBOAgent`) only knows how far apart
  two actions are (and whether the category is the same), so the belief is a blob around each
  observation.

The models are built by the agents' own :meth:`~pik_kernel.agents.causal_pik.BOAgent.make_model`
and fitted the way the agents fit them (:func:`pik_kernel.gp.fit_model`, with the agents' robust
retry on numerical trouble). The Physics-Informed kernel's effect model is
:func:`~pik_kernel.effects.make_effect_model` configured as in the agent (the config's
:class:`~pik_kernel.agents.bo_config.EffectsConfig`, seeded by ``seed``) in a
:class:`~pik_kernel.effects.CachedEffects`, and
the observed actions' effects come from their real rollouts
(:meth:`~pik_kernel.effects.CachedEffects.override`), as in an episode.

Cells whose centre is an illegal action (for tool placements: overlapping an object or outside
the world; checked with :meth:`puzzles.actions.ActionSpace.legal_mask`) are ``NaN``.

Example:
    >>> from puzzles.families.vt.library import load_puzzle
    >>> puzzle = load_puzzle("Basic")
    >>> obs = default_observations(puzzle)           # [(Action, score), (Action, score)]
    >>> maps = posterior_maps(puzzle, obs, kernel="pik", grid=20)
    >>> xs, ys, mean = maps["obj1"]                   # per category; mean: len(ys) x len(xs)
    >>> plot_posterior_maps(puzzle, obs, "posterior_basic.png", grid=40)  # doctest: +SKIP
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Literal, NamedTuple

import numpy as np
import torch
from botorch.models.model import Model
from linear_operator.utils.warnings import NumericalWarning
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import Colormap
from matplotlib.figure import Figure

from pik_kernel.action_space import TensorActionSpace
from pik_kernel.agents.causal_pik import BOAgent, CausalPIKAgent, CausalPIKConfig, RBFBOAgent
from pik_kernel.effects import CachedEffects, make_effect_model
from pik_kernel.gp import NUMERICAL_ERRORS, fit_model
from puzzles import Action, Puzzle
from puzzles.actions import ActionSpace
from puzzles.render import draw_scene
from puzzles.score import score

__all__ = [
    "DEFAULT_OBSERVATIONS",
    "KERNEL_LABELS",
    "PosteriorMap",
    "default_observations",
    "fit_observations",
    "grid_axes",
    "make_effects",
    "model_posterior_maps",
    "plot_model_posterior",
    "plot_posterior_maps",
    "posterior_maps",
    "score_actions",
]

Kernel = Literal["pik", "rbf"]
Observation = tuple[Any, float]

KERNEL_LABELS: dict[str, str] = {"pik": "Physics-Informed kernel", "rbf": "RBF kernel"}
"""Row labels of :func:`plot_posterior_maps`."""

DEFAULT_OBSERVATIONS: dict[str, tuple[Action, Action]] = {
    # The ball rests on a ledge at (100, 215). Dropping obj1 just left of it pushes the ball
    # right, over the edge towards the goal (a near miss, score 0.77); just right of it pushes
    # the ball left, away from the goal (score 0).
    "Basic": (Action("obj1", 80.0, 300.0), Action("obj1", 140.0, 350.0)),
    # The ball rests on the left end of the catapult's arm, at (200, 112). obj1 dropped just
    # left of it shoves the ball right along the arm, off its end and short of the goal
    # (score 0.71); further left, obj1 lands on the stop at the arm's end and barely moves the
    # ball (score 0).
    "Catapult": (Action("obj1", 180.0, 400.0), Action("obj1", 120.0, 400.0)),
}
"""Two informative placements per level: a near success first, then a failure."""


class PosteriorMap(NamedTuple):
    r"""The posterior mean of one category over its first two continuous values.

    Attributes:
        xs: ``nx`` cell centres along the first continuous value (world units; ``x`` in px for
            Virtual Tools).
        ys: ``ny`` cell centres along the second (``y`` in px, up, for Virtual Tools).
        mean: ``ny x nx`` posterior mean score, row ``i`` at ``ys[i]`` (``imshow`` with
            ``origin="lower"``); ``NaN`` where the action is illegal.
    """

    xs: np.ndarray
    ys: np.ndarray
    mean: np.ndarray


def _space(puzzle: Puzzle | ActionSpace | TensorActionSpace) -> ActionSpace:
    """The puzzle's action space (numpy), with at least two continuous values."""
    space = puzzle.space if isinstance(puzzle, TensorActionSpace) else (
        puzzle.action_space if isinstance(puzzle, Puzzle) else puzzle)
    if len(space.lower) < 2:
        raise ValueError(f"posterior maps need two continuous values; {space!r} has "
                         f"{len(space.lower)}")
    return space


def grid_axes(puzzle: Puzzle | ActionSpace, grid: int | tuple[int, int] = 40
              ) -> tuple[np.ndarray, np.ndarray]:
    r"""Cell centres of a regular grid over the first two continuous values of the action space.

    Args:
        puzzle: The puzzle (or its action space): the bounds
            :attr:`~puzzles.actions.ActionSpace.lower` and ``upper`` of those values (the
            world's width and height for Virtual Tools).
        grid: Cells per side, or ``(nx, ny)``.

    Returns:
        ``xs`` (``nx``) and ``ys`` (``ny``), in world units.
    """
    nx, ny = (grid, grid) if isinstance(grid, int) else grid
    if nx < 1 or ny < 1:
        raise ValueError(f"grid must be positive, got {grid!r}")
    space = _space(puzzle)
    lo, hi = space.lower[:2], space.upper[:2]
    xs = lo[0] + (np.arange(nx) + 0.5) * (hi[0] - lo[0]) / nx
    ys = lo[1] + (np.arange(ny) + 0.5) * (hi[1] - lo[1]) / ny
    return xs, ys


def score_actions(puzzle: Puzzle, actions: Iterable[Any]) -> list[Observation]:
    r"""Run actions in the real puzzle and score them (:func:`puzzles.score.score`).

    Args:
        puzzle: The puzzle.
        actions: Actions (anything :meth:`~puzzles.puzzle.Puzzle.run` accepts).

    Returns:
        ``(action, score)`` pairs, in order.
    """
    out = []
    for a in actions:
        action = puzzle.check_action(a)
        out.append((action, float(score(puzzle, puzzle.run(action)))))
    return out


def default_observations(puzzle: Puzzle) -> list[Observation]:
    r"""The two placements of :data:`DEFAULT_OBSERVATIONS` for this level, run and scored.

    Raises:
        KeyError: No default observations for this level (pass your own).
    """
    if puzzle.name not in DEFAULT_OBSERVATIONS:
        raise KeyError(f"no default observations for {puzzle.name!r}; levels with defaults: "
                       f"{sorted(DEFAULT_OBSERVATIONS)}")
    return score_actions(puzzle, DEFAULT_OBSERVATIONS[puzzle.name])


def make_effects(puzzle: Puzzle, config: CausalPIKConfig | None = None,
                 seed: int = 0) -> CachedEffects:
    r"""The effect model a Causal-PIK episode with this config and seed would use.

    Args:
        puzzle: The puzzle.
        config: The agent's config (default :class:`CausalPIKConfig`).
        seed: The episode seed (selects the fixed noisy scene of ``EffectsConfig.noise``).

    Returns:
        A fresh effect model of ``EffectsConfig.model`` (``.model``; by default
        :class:`~pik_kernel.effects.SimulatorEffects`, in process) in an empty
        :class:`~pik_kernel.effects.CachedEffects`.
    """
    e = (config if config is not None else CausalPIKConfig()).effects
    return CachedEffects(make_effect_model(e.model, puzzle, TensorActionSpace(puzzle),
                                           params=e.params, seed=seed,
                                           **e.factory_options()))


@contextmanager
def _torch_threads(n: int | None) -> Iterator[None]:
    """Torch intra-op threads set to ``n`` inside (``None``: unchanged), as in an episode."""
    before = torch.get_num_threads()
    try:
        if n is not None:
            torch.set_num_threads(n)
        yield
    finally:
        torch.set_num_threads(before)


def _agent(kernel: str, config: CausalPIKConfig | None) -> BOAgent:
    if kernel == "pik":
        return CausalPIKAgent(config)
    if kernel == "rbf":
        return RBFBOAgent(config)
    raise ValueError(f"kernel must be 'pik' or 'rbf', got {kernel!r}")


def fit_observations(puzzle: Puzzle, observations: Sequence[Observation], kernel: Kernel = "pik",
                     config: CausalPIKConfig | None = None, seed: int = 0,
                     effects: CachedEffects | None = None) -> tuple[Model, TensorActionSpace]:
    r"""Fit the agent's GP to a few observed ``(action, score)`` pairs.

    The model comes from the agent's :meth:`~pik_kernel.agents.causal_pik.BOAgent.make_model`
    and is fitted as the agents fit it (:func:`~pik_kernel.gp.fit_model`; on a numerical error,
    one retry with ``GPConfig.jitter`` and the noise floor ``GPConfig.robust_min_noise``), with
    torch limited to ``GPConfig.torch_threads`` threads as during an episode. For ``"pik"`` every
    observed action is run in the real puzzle and its effects recorded with
    :meth:`~pik_kernel.effects.CachedEffects.override`.

    Args:
        puzzle: The puzzle.
        observations: ``(action, score)`` pairs (at least one).
        kernel: ``"pik"`` (Causal-PIK's GP) or ``"rbf"`` (the RBF-BO ablation's GP).
        config: The agents' config (default :class:`CausalPIKConfig`).
        seed: Seed of torch during the fit and of the effect model's noisy scene.
        effects: The effect model to use for ``"pik"`` (default :func:`make_effects`); pass one
            to share its cache between calls.

    Returns:
        The fitted model (in eval mode) and the action space its inputs are encoded in.
    """
    agent = _agent(kernel, config)
    c = agent.config
    if not observations:
        raise ValueError("at least one observation is needed")
    space = TensorActionSpace(puzzle)
    actions = [puzzle.check_action(a) for a, _ in observations]
    train_X = space.encode(actions)
    train_Y = torch.tensor([[float(s)] for _, s in observations], dtype=space.dtype)
    if kernel == "pik":
        if effects is None:
            effects = make_effects(puzzle, c, seed)
        for a, x in zip(actions, train_X):
            effects.override(x, effects.model.effects_of_rollout(puzzle.run(a)))
    else:
        effects = None
    error: Exception | None = None
    for robust in (False, True):
        with torch.random.fork_rng(), _torch_threads(c.gp.torch_threads):
            torch.manual_seed(seed)
            try:
                model = fit_model(lambda X, Y, likelihood: agent.make_model(X, Y, effects,
                                                                            likelihood, space),
                                  train_X, train_Y, robust=robust, jitter=c.gp.jitter,
                                  min_noise=c.gp.robust_min_noise,
                                  closed_form=c.gp.gradients == "closed-form")
                model.eval()
                return model, space
            except NUMERICAL_ERRORS as err:
                error = err
    raise RuntimeError(f"could not fit the {kernel} GP: {error}") from error


def posterior_maps(puzzle: Puzzle, observations: Sequence[Observation], kernel: Kernel = "pik",
                   grid: int | tuple[int, int] = 40, config: CausalPIKConfig | None = None,
                   seed: int = 0, effects: CachedEffects | None = None,
                   chunk: int = 1024, fixed: Sequence[float] | None = None
                   ) -> dict[Any, PosteriorMap]:
    r"""The GP posterior mean score over the action space, per category, after ``observations``.

    Args:
        puzzle: The puzzle.
        observations: ``(action, score)`` pairs, e.g. :func:`default_observations` or
            :func:`score_actions` of your own placements.
        kernel: ``"pik"`` (Causal-PIK) or ``"rbf"`` (RBF-BO).
        grid: Cells per side (or ``(nx, ny)``) over the first two continuous values
            (:func:`grid_axes`); the map is evaluated at the cell centres.
        config: The agents' config (default :class:`CausalPIKConfig`).
        seed: See :func:`fit_observations`.
        effects: See :func:`fit_observations` (ignored for ``"rbf"``). For ``"pik"`` every
            legal cell of every category is simulated once (for Virtual Tools
            ``3 * grid**2`` placements at most; 10-20 s for ``grid=40``).
        chunk: Cells per posterior evaluation.
        fixed: Values of the continuous values after the first two, if the space has more
            (default: the middle of their bounds).

    Returns:
        ``{category: PosteriorMap(xs, ys, mean)}`` in the order of the space's
        :attr:`~puzzles.actions.ActionSpace.categories` (tool names for Virtual Tools);
        ``mean`` is ``len(ys) x len(xs)`` with ``NaN`` on illegal cells.
    """
    if kernel != "pik":
        effects = None  # the RBF GP never looks at effects: simulate nothing
    elif effects is None:
        effects = make_effects(puzzle, config, seed)
    model, space = fit_observations(puzzle, observations, kernel, config, seed, effects)
    threads = (config if config is not None else CausalPIKConfig()).gp.torch_threads
    return _evaluate_maps(model, space, grid, chunk, fixed, threads, effects)


def _evaluate_maps(model: Model, space: TensorActionSpace, grid: int | tuple[int, int],
                   chunk: int, fixed: Sequence[float] | None, threads: int | None,
                   effects: CachedEffects | None = None, output: int = 0
                   ) -> dict[Any, PosteriorMap]:
    """The posterior mean of ``model`` at the grid's legal cells of every category."""
    plane = _space(space)
    xs, ys = grid_axes(plane, grid)
    rest = _fixed_values(plane, fixed)
    gx, gy = np.meshgrid(xs, ys)  # ny x nx
    cells = [[x, y, *rest] for x, y in zip(gx.ravel().tolist(), gy.ravel().tolist())]
    dtype = next((p.dtype for p in model.parameters()), space.dtype)
    out: dict[Any, PosteriorMap] = {}
    for k, category in enumerate(plane.categories):
        actions = [plane.join(k, v) for v in cells]
        legal = np.flatnonzero(plane.legal_mask(actions))
        mean = np.full(len(actions), np.nan)
        if len(legal):
            X = space.encode([actions[i] for i in legal]).to(dtype)
            if effects is not None:
                effects.prefetch(X)
            with torch.no_grad(), warnings.catch_warnings(), _torch_threads(threads):
                warnings.simplefilter("ignore", NumericalWarning)
                parts = [model.posterior(X[i:i + chunk]).mean[..., output]
                         for i in range(0, len(X), chunk)]
            mean[legal] = torch.cat(parts).double().numpy()
        out[category] = PosteriorMap(xs, ys, mean.reshape(gx.shape))
    return out


def model_posterior_maps(model: Model, space: Puzzle | ActionSpace | TensorActionSpace,
                         grid: int | tuple[int, int] = 40, chunk: int = 1024,
                         fixed: Sequence[float] | None = None, output: int = 0,
                         threads: int | None = None) -> dict[Any, PosteriorMap]:
    r"""The posterior mean of any fitted BoTorch model over an action space, per category.

    The model is evaluated as it is (``model.posterior(X).mean``, without gradients), at the
    centres of the grid cells whose action is legal, with ``X`` the cells' actions encoded by
    :class:`~pik_kernel.action_space.TensorActionSpace` (``n x d``: the unit-scaled continuous
    values and the category's index; the encoding a model fitted to ``space.encode(actions)``
    was fitted in), cast to the dtype of the model's parameters.

    Args:
        model: a fitted model (e.g. ``SingleTaskGP``, with the
            :class:`~pik_kernel.kernels.PhysicsInformedKernel` or any other), in eval mode.
        space: the puzzle, its action space, or the
            :class:`~pik_kernel.action_space.TensorActionSpace` the model's inputs were encoded
            with; it needs at least two continuous values.
        grid: cells per side, or ``(nx, ny)``, over the first two continuous values
            (:func:`grid_axes`).
        chunk: cells per posterior evaluation.
        fixed: values of the continuous values after the first two (default: the middle of
            their bounds; PHYRE's ball radius, say).
        output: the output of a multi-output model to map.
        threads: torch threads during the evaluation (``None``: unchanged).

    Returns:
        ``{category: PosteriorMap(xs, ys, mean)}`` in the order of the space's categories;
        ``mean`` is ``len(ys) x len(xs)`` with ``NaN`` on illegal cells.

    Example:
        >>> space = TensorActionSpace(puzzle)
        >>> gp = SingleTaskGP(space.encode(actions), Y)      # doctest: +SKIP
        >>> maps = model_posterior_maps(gp, space, grid=30)  # doctest: +SKIP
    """
    tensor_space = space if isinstance(space, TensorActionSpace) else TensorActionSpace(space)
    return _evaluate_maps(model, tensor_space, grid, chunk, fixed, threads, output=output)


def _fixed_values(space: ActionSpace, fixed: Sequence[float] | None) -> list[float]:
    """The continuous values after the first two: ``fixed``, or the middle of their bounds."""
    n = len(space.lower) - 2
    if fixed is None:
        return ((space.lower[2:] + space.upper[2:]) / 2).tolist()
    if len(fixed) != n:
        raise ValueError(f"fixed must give the {n} continuous value(s) after the first two, "
                         f"got {list(fixed)!r}")
    return [float(v) for v in fixed]


def _marker(value: float) -> tuple[str, str]:
    """Marker and colour of an observation by its score."""
    if value >= 1.0:
        return "*", "gold"
    return ("o", "white") if value > 0 else ("X", "red")


def plot_posterior_maps(puzzle: Puzzle, observations: Sequence[Observation], path: str | Path,
                        grid: int | tuple[int, int] = 40, config: CausalPIKConfig | None = None,
                        seed: int = 0, kernels: Sequence[Kernel] = ("pik", "rbf"),
                        effects: CachedEffects | None = None,
                        maps: dict[str, dict[Any, PosteriorMap]] | None = None,
                        cmap: str | Colormap = "viridis", alpha: float = 0.8,
                        scene_alpha: float = 0.6, dpi: int = 130,
                        title: str | None = None) -> Path:
    r"""Figure 5 of the paper: one row per kernel, one column per category (tool), a shared
    colour bar.

    Each panel shows the posterior mean score of that category's actions over the first two
    continuous values (for Virtual Tools: placing that tool at each point), over the scene
    (drawn underneath in world coordinates; illegal cells are left transparent, so the objects
    show through). The observed actions are marked on every panel, filled on the panel of their
    own category and as outlines on the others, with their scores.

    Args:
        puzzle: The puzzle.
        observations: ``(action, score)`` pairs.
        path: PNG to write.
        grid: See :func:`posterior_maps`.
        config: See :func:`posterior_maps`.
        seed: See :func:`posterior_maps`.
        kernels: Rows, in order.
        effects: See :func:`posterior_maps` (shared by the ``"pik"`` row).
        maps: Precomputed ``{kernel: posterior_maps(...)}`` (then nothing is fitted).
        cmap: Colour map of the mean.
        alpha: Opacity of the mean over the scene.
        scene_alpha: Opacity of the scene underneath.
        dpi: Resolution.
        title: The figure's title (default: the puzzle and the observations).

    Returns:
        The path written.
    """
    if maps is None:
        maps = {k: posterior_maps(puzzle, observations, k, grid, config, seed,
                                  effects if k == "pik" else None) for k in kernels}
    space = _space(puzzle)
    categories = space.categories
    values = np.concatenate([m.mean.ravel() for k in kernels for m in maps[k].values()])
    finite = values[np.isfinite(values)]
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    if vmax - vmin < 1e-9:
        vmin, vmax = vmin - 0.5, vmax + 0.5
    W, H = puzzle.width, puzzle.height
    (x0, y0), (x1, y1) = space.lower[:2], space.upper[:2]
    seen = [(*space.split(puzzle.check_action(a)), value) for a, value in observations]
    mid_x = float(np.mean([v[0] for _, v, _ in seen])) if seen else (x0 + x1) / 2
    scene = np.flipud(np.asarray(draw_scene(puzzle, scale=300.0 / max(W, H))))
    fig = Figure(figsize=(3.0 * len(categories) + 1.2, 3.0 * len(kernels) + 0.7),
                 layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(kernels), len(categories), squeeze=False, sharex=True, sharey=True)
    image = None
    for r, k in enumerate(kernels):
        for c, category in enumerate(categories):
            ax = axes[r][c]
            m = maps[k][category]
            ax.imshow(scene, origin="lower", extent=(0, W, 0, H), alpha=scene_alpha,
                      interpolation="bilinear")
            image = ax.imshow(np.ma.masked_invalid(m.mean), origin="lower",
                              extent=(x0, x1, y0, y1), cmap=cmap, vmin=vmin, vmax=vmax,
                              alpha=alpha, interpolation="nearest")
            for cat, v, value in seen:
                marker, colour = _marker(value)
                same = cat == c
                ax.scatter([v[0]], [v[1]], marker=marker, s=110 if same else 70,
                           facecolors=colour if same else "none",
                           edgecolors="black" if same else colour, linewidths=1.4 if same else 1.6,
                           zorder=5)
                if same:
                    right = v[0] >= mid_x  # label on the side away from the other actions
                    ax.annotate(f"{value:.2f}", (v[0], v[1]), xytext=(7, 7) if right else (-7, 7),
                                ha="left" if right else "right", va="bottom",
                                textcoords="offset points", fontsize=8, color="black",
                                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "alpha": 0.8})
            ax.set_xlim(x0, x1)
            ax.set_ylim(y0, y1)
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(str(category), fontsize=10)
            if c == 0:
                ax.set_ylabel(KERNEL_LABELS.get(k, k), fontsize=10)
    if image is not None:
        fig.colorbar(image, ax=axes.ravel().tolist(), shrink=0.85, label="posterior mean score")
    used = ", ".join(f"{categories[cat]} at ({v[0]:.0f}, {v[1]:.0f}): {value:.2f}"
                     for cat, v, value in seen)
    if title is None:
        title = (f"{puzzle.name}: GP posterior mean after {len(observations)} observations "
                 f"({used})")
    fig.suptitle(title, fontsize=10)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path


def plot_model_posterior(model: Model, space: Puzzle | ActionSpace | TensorActionSpace,
                         path: str | Path, observations: Sequence[Observation] = (),
                         grid: int | tuple[int, int] = 40, label: str = "posterior mean",
                         fixed: Sequence[float] | None = None, output: int = 0,
                         title: str | None = None, cmap: str | Colormap = "viridis",
                         alpha: float = 0.8, scene_alpha: float = 0.6, dpi: int = 130) -> Path:
    r"""The posterior-map figure of :func:`plot_posterior_maps` for your own fitted model.

    One panel per category of the action space (per tool, for Virtual Tools) of the model's
    posterior mean (:func:`model_posterior_maps`) over the scene, with a colour bar; the
    ``observations`` given are marked as in :func:`plot_posterior_maps` (gold star: solved;
    white dot: scored; red cross: zero). Nothing is fitted or simulated.

    Args:
        model: a fitted BoTorch model whose inputs are ``space``'s encoded actions.
        space: the puzzle, its action space or its
            :class:`~pik_kernel.action_space.TensorActionSpace` (the scene is its puzzle's).
        path: PNG to write (its folder is created).
        observations: ``(action, score)`` pairs to mark (e.g. the model's training data).
        grid: cells per side, or ``(nx, ny)``.
        label: the row's label.
        fixed: see :func:`model_posterior_maps`.
        output: see :func:`model_posterior_maps`.
        title: the figure's title (default: the puzzle's name and the observations).
        cmap: colour map of the mean.
        alpha: opacity of the mean over the scene.
        scene_alpha: opacity of the scene underneath.
        dpi: resolution.

    Returns:
        The path written.
    """
    tensor_space = space if isinstance(space, TensorActionSpace) else TensorActionSpace(space)
    maps = model_posterior_maps(model, tensor_space, grid, fixed=fixed, output=output)
    if title is None and not observations:
        title = f"{tensor_space.puzzle.name}: {label} of the model"
    return plot_posterior_maps(tensor_space.puzzle, list(observations), path, kernels=(label,),
                               maps={label: maps}, cmap=cmap, alpha=alpha,
                               scene_alpha=scene_alpha, dpi=dpi, title=title)
