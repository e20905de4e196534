r"""Continuous acquisition over a puzzle's encoded actions with BoTorch's optimisers.

:func:`optimize_continuous` is ``botorch.optim.optimize_acqf`` (or ``optimize_acqf_mixed``,
one run per category of the action space: the tool on Virtual Tools) with the bounds, fixed
features and settings that suit a :class:`~pik_kernel.kernels.PhysicsInformedKernel` over a
differentiable effect model (:class:`~pik_kernel.effects.network.NetworkEffects`):

* ``num_restarts`` :data:`NUM_RESTARTS`, ``raw_samples`` :data:`RAW_SAMPLES`, ``options``
  :data:`OPTIONS`. BoTorch's L-BFGS-B evaluates all unconverged restarts in one batch, so a
  restart costs a few more rows in calls that are dominated by their fixed cost, and the raw
  samples are one batched forward pass without autograd.
* No retry on an ``OptimizationWarning``: the effects are piecewise smooth (they jump where an
  action crosses the event threshold or ``min_change``), so L-BFGS-B's line search may stop at
  a jump (``ABNORMAL``); the iterate is still the best point found from that start, and
  retrying from new starts doubles the time without removing the jumps.
* One torch thread while it runs (restored afterwards): the network is called on a few rows
  at a time, where threads add only synchronisation, and on a CPU shared with other work that
  synchronisation costs ten times the computation.

``benchmarks/acquisition_speed.py`` measures these choices against BoTorch's own functions.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import torch
from botorch.acquisition import AcquisitionFunction
from botorch.optim import optimize_acqf, optimize_acqf_mixed
from torch import Tensor

from pik_kernel.action_space import TensorActionSpace

__all__ = ["NUM_RESTARTS", "OPTIONS", "RAW_SAMPLES", "category_features",
           "optimize_continuous", "torch_threads"]

NUM_RESTARTS = 8
"""Default ``num_restarts`` of :func:`optimize_continuous` (per category with ``mixed``)."""

RAW_SAMPLES = 256
"""Default ``raw_samples`` of :func:`optimize_continuous` (per category with ``mixed``)."""

OPTIONS: dict[str, Any] = {"maxiter": 50}
"""Default ``options`` of :func:`optimize_continuous`: at most 50 L-BFGS-B iterations a
restart (a cap on a decision's time; restarts converge or stop at a jump well before it in
most decisions)."""


@contextmanager
def torch_threads(n: int | None) -> Iterator[None]:
    r"""Run the block with ``n`` torch (intra-op) threads (``None``: as set), restoring the
    number afterwards.

    Caveat: the setting is the process's, so other threads' torch work in the block runs on
    ``n`` threads too.
    """
    if n is None:
        yield
        return
    if n < 1:
        raise ValueError(f"torch_threads: n must be at least 1 or None, got {n}")
    before = torch.get_num_threads()
    torch.set_num_threads(int(n))
    try:
        yield
    finally:
        torch.set_num_threads(before)


def category_features(space: TensorActionSpace) -> list[dict[int, float]]:
    r"""``optimize_acqf_mixed``'s ``fixed_features_list`` for ``space``: each category of its
    categorical column (the tool) once, ``[{}]`` for a space without one."""
    if not space.cat_dims:
        return [{}]
    if len(space.cat_dims) > 1:
        raise ValueError(f"category_features: one categorical column expected, "
                         f"got cat_dims={list(space.cat_dims)}")
    column = space.cat_dims[0]
    return [{column: float(k)} for k in range(len(space.categories))]


def optimize_continuous(
    acq_function: AcquisitionFunction,
    space: TensorActionSpace,
    q: int = 1,
    *,
    mixed: bool = True,
    num_restarts: int = NUM_RESTARTS,
    raw_samples: int = RAW_SAMPLES,
    options: dict[str, Any] | None = None,
    threads: int | None = 1,
    **kwargs: Any,
) -> tuple[Tensor, Tensor]:
    r"""Maximise ``acq_function`` over the encoded actions of ``space`` by gradient.

    With ``mixed`` and a categorical column, it is ``optimize_acqf_mixed`` over the categories
    (:func:`category_features`; ``q > 1`` is sequential greedy, as there); otherwise
    ``optimize_acqf`` on ``space.bounds()``, where a categorical column is treated as
    continuous, rounded when decoded and without gradient. Either way without retries on an
    ``OptimizationWarning`` (see the module docstring) and, with ``threads``, on that many
    torch threads (``None``: as set).

    Args:
        acq_function: the acquisition function (its model's inputs: ``space``'s encoding).
        space: the puzzle's action space.
        q: the number of candidates.
        mixed: optimise each category separately (default) rather than all at once.
        num_restarts: restarts (per category with ``mixed``).
        raw_samples: raw samples for the initial conditions (per category with ``mixed``).
        options: BoTorch's candidate-generation options (default :data:`OPTIONS`).
        threads: torch threads while optimising (default 1), ``None`` to leave them.
        **kwargs: passed to the BoTorch function (e.g. ``timeout_sec``,
            ``batch_initial_conditions``).

    Returns:
        ``(candidates, value)``: ``q x d`` encoded actions (``space.decode`` them) and their
        acquisition value, as BoTorch returns them.

    Example:
        >>> x, value = optimize_continuous(UpperConfidenceBound(gp, beta=2.0), space)
        >>> action = space.decode(x)[0]
    """
    if q < 1:
        raise ValueError(f"optimize_continuous: q must be at least 1, got {q}")
    reference = next(iter(acq_function.model.parameters()), None)
    bounds = space.bounds() if reference is None else space.bounds().to(reference)
    settings = dict(q=q, num_restarts=num_restarts, raw_samples=raw_samples,
                    options=dict(OPTIONS if options is None else options),
                    retry_on_optimization_warning=False, **kwargs)
    with torch_threads(threads):
        if mixed and space.cat_dims:
            return optimize_acqf_mixed(acq_function, bounds,
                                       fixed_features_list=category_features(space), **settings)
        return optimize_acqf(acq_function, bounds, **settings)

