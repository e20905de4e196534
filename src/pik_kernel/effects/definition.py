r"""The causal effects of an action, as defined by Causal-PIK (Parés-Morlans et al. 2025): one
definition, on tracks, for the simulator's rollouts and the network's predictions alike.

The *causal event* of an action is the moment the placed tool comes closest to the dynamic
objects. With ``c_X(t)`` the centre of object ``X`` at recorded step ``t`` (the centre of its
axis-aligned box, or its body position), per dynamic object ``O`` let

    t_O = argmin_t |c_tool(t) - c_O(t)|,    d_O = min_t |c_tool(t) - c_O(t)|.

Among the objects with ``d_O < threshold`` the earliest closest approach is the event,
``t_event = min_O t_O``; if no object comes that close, ``t_event = 0``. The effect of the action
on object ``O`` is its average velocity over the ``window`` seconds after the event,

    e_O = (c_O(t_event + window) - c_O(t_event)) / window     (px/s),

with the later index clamped to the track's last step (a solved run stops early: its last
state then stands for the rest of the window), and ``e_O = 0`` when the displacement
``|c_O(t_event + window) - c_O(t_event)|`` is below ``min_change`` px. Only steps up to
``horizon`` seconds are searched for the event (so that a short simulation of
``horizon + window`` seconds yields the same effects as the full rollout). Effects handed to
the kernel are divided by ``scale``.

**Counterfactual effects** (:attr:`EffectParams.counterfactual`, the paper's "counterfactual
baseline where no action object is placed"): the displacement is taken relative to the
no-action rollout ``b`` over the same window,

    e_O = ([c_O(t_1) - c_O(t_0)] - [b_O(t_1) - b_O(t_0)]) / window,

with ``t_1 = t_event + window`` unclamped for ``b`` (where a solved run stopped early, the world
without the action goes on moving), so an object that moves the same whether or not the action
is taken has no effect, and actions that change nothing cluster at zero.

:func:`effects_from_tracks` is the definition, batched over ``B`` tracks in torch (float64; the
effects are differentiable in the tracks). :func:`effects_from_rollouts` reads rollouts' tracks
(:func:`rollout_tracks`) and the no-action rollout's (:func:`baseline_centres`) and applies it
to them as one batch, :func:`effects_from_rollout` to one rollout (``B = 1``). The placed body
is found in a rollout by the name its physics gives it
(:attr:`~puzzles.rollout.Rollout.placed`), in :func:`placed_index` only.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import Tensor

from pik_kernel.action_space import TensorActionSpace
from puzzles import Puzzle, Rollout

__all__ = ["EffectParams", "baseline_centres", "effects_from_rollout", "effects_from_rollouts",
           "effects_from_tracks", "event_step", "event_steps", "family_params", "placed_index",
           "rollout_tracks"]


@dataclass(frozen=True)
class EffectParams:
    r"""Every number of the effect definition (see the module docstring).

    Every field is used by both effect models; one a model cannot honour is refused by it
    (:class:`~pik_kernel.effects.network.NetworkEffects` predicts box centres only).

    Attributes:
        threshold: An object is involved in the event only if the tool's centre comes closer
            than this to its centre (px).
        window: Seconds after the event over which the effect (an average velocity) is taken.
        min_change: Displacements over the window below this (px) count as no effect.
        use_box_centres: Centres of the objects' axis-aligned boxes (True, as the paper's code)
            or body positions (centroids; False).
        horizon: Only the first ``horizon`` seconds are searched for the event (``None``: the
            whole rollout). Short simulations run for ``horizon + window`` seconds.
        scale: Effects handed to the kernel are divided by this (px/s), so that a typical
            non-zero effect is of order one (the kernel's magnitude scale starts at 1).
        counterfactual: Take each displacement relative to the no-action rollout's over the
            same window (see the module docstring).
    """

    threshold: float = 100.0
    window: float = 2.0
    min_change: float = 10.0
    use_box_centres: bool = True
    horizon: float | None = 4.0
    scale: float = 100.0
    counterfactual: bool = False

    def __post_init__(self) -> None:
        if self.window <= 0 or self.scale <= 0:
            raise ValueError(f"EffectParams: window and scale must be positive, got "
                             f"window={self.window!r}, scale={self.scale!r}")
        if self.threshold < 0 or self.min_change < 0:
            raise ValueError(f"EffectParams: threshold and min_change must be non-negative, got "
                             f"threshold={self.threshold!r}, min_change={self.min_change!r}")
        if self.horizon is not None and self.horizon < 0:
            raise ValueError(f"EffectParams.horizon must be non-negative or None, "
                             f"got {self.horizon!r}")
        for name in ("use_box_centres", "counterfactual"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"EffectParams.{name} must be True or False, "
                                 f"got {getattr(self, name)!r}")

    @property
    def effect_dim(self) -> int:
        r"""``s = 2``: each object's effect is an average velocity in the plane."""
        return 2

    @property
    def sim_time(self) -> float | None:
        r"""Seconds a simulation needs to find the event and its effects (``horizon + window``)."""
        return None if self.horizon is None else self.horizon + self.window


def family_params(puzzle: Puzzle, changes: EffectParams | Mapping[str, Any] | None = None
                  ) -> EffectParams:
    r"""The effect definition for ``puzzle``: :class:`EffectParams` with its family's
    :attr:`~puzzles.families.base.Family.effect_defaults` (the class's defaults for a puzzle
    of no family), then ``changes``.

    Args:
        puzzle: the puzzle.
        changes: ``None`` (the family's definition), a mapping of fields to set over it, or a
            whole :class:`EffectParams` (returned as it is).

    Raises:
        ValueError: a name that is not a field (names the family or the field).
    """
    if isinstance(changes, EffectParams):
        return changes
    family = getattr(puzzle, "family", None)
    fields = {**(getattr(family, "effect_defaults", None) or {}), **(changes or {})}
    try:
        return EffectParams(**fields)
    except TypeError as err:
        where = f"family {family.name!r}" if family is not None else "effect params"
        raise ValueError(f"{where}: {fields} are not all EffectParams fields ({err})") from None


def model_inputs(puzzle: Puzzle, space: TensorActionSpace | None,
                 params: EffectParams | None) -> tuple[TensorActionSpace, EffectParams, list[str]]:
    r"""What every effect model of a puzzle starts from: its action space (default the
    puzzle's), the effect definition (default its family's, :func:`family_params`) and the
    ``D`` dynamic objects (at least one, or a ``ValueError`` naming the puzzle)."""
    objects = list(puzzle.dynamic_objects())
    if not objects:
        raise ValueError(f"puzzle {puzzle.name!r} has no dynamic objects")
    return (space if space is not None else TensorActionSpace(puzzle),
            params if params is not None else family_params(puzzle), objects)


# ---- the definition, on tracks -------------------------------------------------------------


def _norms(v: Tensor) -> Tensor:
    r"""Euclidean lengths of the last dimension (size 2) of ``v``, without a gradient.

    They only decide comparisons (the closest approach, ``threshold``, ``min_change``), so they
    must be rounded as the rollout definition always rounded them: ``sqrt(x*x + y*y)`` with a
    correctly rounded square root. Torch's own float64 ``sqrt`` (MKL's on CPU) and ``norm`` can
    differ from it in the last bit, which would move a tie; numpy's is taken instead.
    """
    x = v.detach().cpu().numpy()
    return torch.from_numpy(np.sqrt(x[..., 0] * x[..., 0] + x[..., 1] * x[..., 1])).to(v.device)


def event_steps(objects: Tensor, tool: Tensor, params: EffectParams,
                times: Tensor | None = None, step: float | None = None) -> Tensor:
    r"""The steps of the causal event of ``B`` tracks (0 where the tool never comes within
    ``params.threshold``).

    Args:
        objects: ``B x T x D x 2`` centres of the dynamic objects at steps ``0 .. T-1``.
        tool: ``B x T x 2`` centres of the placed body.
        params: the effect definition (``threshold`` and ``horizon`` are used).
        times: the ``T`` seconds of the steps (default ``arange(T) * step``).
        step: seconds between steps, needed without ``times``.

    Returns:
        ``B`` step indices (long).
    """
    T = objects.shape[1]
    if times is None:
        times = torch.arange(T, dtype=torch.float64) * step
    # The steps at or before the horizon (``times`` is sorted).
    last = T if params.horizon is None else int((times <= params.horizon + 1e-9).sum())
    searched = max(last, 1)
    dist = _norms(objects[:, :searched] - tool[:, :searched, None])  # B x T' x D
    # argmin, not min(dim): the same first minimum (the earliest closest approach), without the
    # thread pool that a small min(dim) reduction starts.
    at = dist.argmin(dim=1)  # B x D
    close = dist.gather(1, at[:, None]).squeeze(1) < params.threshold
    t0 = torch.where(close, at, T).amin(dim=1)
    return torch.where(close.any(dim=1), t0, 0)


def effects_from_tracks(objects: Tensor, tool: Tensor, step: float, params: EffectParams,
                        baseline: Tensor | None = None, times: Tensor | None = None) -> Tensor:
    r"""Scaled effects of ``B`` tracks: the definition of the module docstring, batched.

    Args:
        objects: ``B x T x D x 2`` centres of the dynamic objects at steps ``0 .. T-1``
            (float64; the effects are differentiable in them).
        tool: ``B x T x 2`` centres of the placed body.
        step: seconds between steps (turns ``window`` into ``round(window / step)`` steps).
        params: the effect definition.
        baseline: ``T_b x D x 2`` centres of the no-action rollout at the same steps, needed
            for ``params.counterfactual``; its window end is clamped to ``T_b - 1`` only, so
            give it ``T + round(window / step)`` steps or more to never clamp it.
        times: the ``T`` seconds of the steps, searched for ``params.horizon`` (default
            ``arange(T) * step``).

    Returns:
        ``B x D x 2`` effects, divided by ``params.scale``.

    Raises:
        ValueError: counterfactual effects without ``baseline``.
    """
    p = params
    if p.counterfactual and baseline is None:
        raise ValueError("counterfactual effects need the no-action tracks (baseline)")
    T = objects.shape[1]
    span = int(round(p.window / step))
    t0 = event_steps(objects, tool, p, times, step)  # B
    t1 = (t0 + span).clamp(max=T - 1)
    rows = torch.arange(objects.shape[0])
    change = objects[rows, t1] - objects[rows, t0]  # B x D x 2
    if p.counterfactual:
        end = (t0 + span).clamp(max=baseline.shape[0] - 1)
        change = change - (baseline[end] - baseline[t0])
    moved = _norms(change) >= p.min_change
    return torch.where(moved[..., None], change / p.window, torch.zeros_like(change)) / p.scale


# ---- reading a rollout ---------------------------------------------------------------------


def placed_index(rollout: Rollout) -> int | None:
    r"""Index of the placed body among ``rollout.names``; ``None`` if nothing was placed.

    The one place that asks how the placed body is named (:attr:`Rollout.placed`).
    """
    placed = rollout.placed
    return rollout.index(placed) if placed is not None and placed in rollout.names else None


def _centres(rollout: Rollout, use_box_centres: bool) -> np.ndarray:
    r"""``T x n x 2`` centres of a rollout's bodies."""
    if use_box_centres:
        b = rollout.boxes
        return (b[..., 0:2] + b[..., 2:4]) / 2.0
    return rollout.positions


def _step_seconds(times: np.ndarray) -> float:
    r"""Seconds between recorded steps (0.1 s for a rollout of one step, whose window then
    spans 20 of the no-action rollout's 0.1 s steps)."""
    return float(times[1] - times[0]) if len(times) > 1 else 0.1


def _has_effects(rollout: Rollout) -> bool:
    r"""Whether a rollout can have effects: legal, with a placed body, recorded."""
    return rollout.legal and placed_index(rollout) is not None and len(rollout.times) > 0


def rollout_tracks(rollouts: Sequence[Rollout], object_names: Sequence[str],
                   use_box_centres: bool = True) -> tuple[Tensor, Tensor, Tensor]:
    r"""The tracks of ``m`` rollouts of one world, as :func:`effects_from_tracks` takes them.

    A rollout shorter than the longest (a solved run stops early) is held at its last state,
    which leaves its effects unchanged: its window end was clamped to that state anyway, and a
    closest approach is the first of equal distances.

    Args:
        rollouts: ``m >= 1`` recorded rollouts with a placed body, on one clock (their
            recorded times prefixes of the longest's, as every run of one puzzle).
        object_names: The ``D`` dynamic objects, in the order of the output.
        use_box_centres: Box centres (True) or body positions.

    Returns:
        ``(objects, tool, times)``: ``m x T x D x 2`` and ``m x T x 2`` centres (float64) and
        the ``T`` seconds of the longest rollout's steps.

    Raises:
        ValueError: rollouts on different clocks.
    """
    times = max((r.times for r in rollouts), key=len)
    T = len(times)
    objects = np.empty((len(rollouts), T, len(object_names), 2))
    tool = np.empty((len(rollouts), T, 2))
    for i, r in enumerate(rollouts):
        if not np.array_equal(r.times, times[:len(r.times)]):
            raise ValueError(f"rollout {i}'s recorded times are not a prefix of the longest "
                             "rollout's: effects are reduced in batches of one world's rollouts")
        held = _centres(r, use_box_centres)[np.minimum(np.arange(T), len(r.times) - 1)]
        objects[i] = held[:, [r.index(n) for n in object_names]]
        tool[i] = held[:, placed_index(r)]
    return torch.from_numpy(objects), torch.from_numpy(tool), torch.from_numpy(times)


def baseline_centres(baseline: Rollout, object_names: Sequence[str], times: np.ndarray,
                     use_box_centres: bool = True) -> np.ndarray:
    r"""``len(times) x D x 2`` object centres of a no-action rollout at the given seconds
    (nearest recorded step, clamped to the last: a run that stopped early stands still after
    it)."""
    step = _step_seconds(baseline.times)
    at = np.clip(np.rint(np.asarray(times, float) / step).astype(int), 0,
                 len(baseline.times) - 1)
    idx = [baseline.index(n) for n in object_names]
    return _centres(baseline, use_box_centres)[at][:, idx]


def event_step(rollout: Rollout, object_names: Sequence[str],
               params: EffectParams = EffectParams()) -> int:
    r"""The recorded step of a rollout's causal event (0 for a rollout without effects).

    Args:
        rollout: A recorded rollout.
        object_names: The ``D`` dynamic objects considered.
        params: The effect definition (``threshold``, ``use_box_centres``, ``horizon``).

    Returns:
        ``t_event``, an index into ``rollout.times``.
    """
    if not _has_effects(rollout) or not object_names:
        return 0
    objects, tool, times = rollout_tracks([rollout], object_names, params.use_box_centres)
    return int(event_steps(objects, tool, params, times)[0])


def effects_from_rollouts(rollouts: Sequence[Rollout], object_names: Sequence[str],
                          params: EffectParams, baseline: Rollout | None = None) -> Tensor:
    r"""The scaled effects of ``m`` actions on each dynamic object, from their rollouts in one
    world, reduced as one batch of tracks (:func:`rollout_tracks`).

    Args:
        rollouts: The actions' rollouts (illegal ones, and ones with nothing placed or
            recorded, have zero effects).
        object_names: The ``D`` dynamic objects, in the order of the output's rows.
        params: The effect definition.
        baseline: The world's no-action rollout, required (and only used) when
            ``params.counterfactual``.

    Returns:
        An ``m x D x 2`` tensor (float64) of effects divided by ``params.scale``.

    Raises:
        ValueError: counterfactual effects without ``baseline``; rollouts on different clocks.
    """
    if params.counterfactual and baseline is None:
        raise ValueError("counterfactual effects need the no-action rollout (baseline)")
    out = torch.zeros(len(rollouts), len(object_names), params.effect_dim, dtype=torch.float64)
    rows = [i for i, r in enumerate(rollouts) if _has_effects(r)]
    if not rows or not object_names:
        return out
    objects, tool, times = rollout_tracks([rollouts[i] for i in rows], object_names,
                                          params.use_box_centres)
    step = _step_seconds(times.numpy())
    b = None
    if params.counterfactual:
        # The no-action world at the rollouts' steps, as far as a window from their last one.
        steps = len(times) + int(round(params.window / step))
        b = torch.from_numpy(baseline_centres(baseline, object_names, np.arange(steps) * step,
                                              params.use_box_centres))
    out[rows] = effects_from_tracks(objects, tool, step, params, b, times)
    return out


def effects_from_rollout(rollout: Rollout, object_names: Sequence[str], params: EffectParams,
                         baseline: Rollout | None = None) -> Tensor:
    r"""The scaled effects of an action on each dynamic object, from its rollout: the ``D x 2``
    tensor (float64) of :func:`effects_from_rollouts` for one rollout."""
    return effects_from_rollouts([rollout], object_names, params, baseline)[0]
