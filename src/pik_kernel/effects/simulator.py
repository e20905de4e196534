r"""Causal effects of a puzzle's actions, as defined by Causal-PIK (Parés-Morlans et al. 2025).

The *causal event* of an action is the moment the placed tool comes closest to the dynamic
objects. With ``c_X(t)`` the centre of object ``X`` at recorded step ``t`` (the centre of its
axis-aligned box, or its body position), per dynamic object ``O`` let

    t_O = argmin_t |c_tool(t) - c_O(t)|,    d_O = min_t |c_tool(t) - c_O(t)|.

Among the objects with ``d_O < threshold`` the earliest closest approach is the event,
``t_event = min_O t_O``; if no object comes that close, ``t_event = 0``. The effect of the action
on object ``O`` is its average velocity over the ``window`` seconds after the event,

    e_O = (c_O(t_event + window) - c_O(t_event)) / window     (px/s),

with the later index clamped to the rollout's last step (a solved run stops early: its last
state then stands for the rest of the window), and ``e_O = 0`` when the displacement
``|c_O(t_event + window) - c_O(t_event)|`` is below ``min_change`` px. Only steps up to
``horizon`` seconds are searched for the event (so that a short simulation of
``horizon + window`` seconds yields the same effects as the full rollout).

**Counterfactual effects** (:attr:`EffectParams.counterfactual`, the paper's "counterfactual
baseline where no action object is placed"): the displacement is taken relative to the
no-action rollout ``b`` over the same window,

    e_O = ([c_O(t_1) - c_O(t_0)] - [b_O(t_1) - b_O(t_0)]) / window,

so an object that moves the same whether or not the action is taken has no effect, and actions
that change nothing cluster at zero. ``b`` is the same world's no-action rollout: the exact one
for the exact simulator and a real rollout, the same noisy scene's for the noisy one (the
learned model predicts the action's tracks and takes the simulator's exact no-action run).

Which state's change is taken is :attr:`EffectParams.state` (the keys of :data:`STATES`):

* ``"velocity"`` (default, the paper's): ``e_O`` above, ``s = 2``;
* ``"velocity+spin"``: ``e_O`` followed by the object's average angular velocity over the same
  window, ``(theta_O(t_event + window) - theta_O(t_event)) / window`` (rad/s, 0 when the turn
  is below ``min_rotation`` rad), ``s = 3``. It tells a lever tipped about its pivot (which
  barely moves its centre) from one left alone.

:class:`SimulatorEffects` is an :class:`~pik_kernel.effects.protocol.EffectModel` whose
"prediction" is the simulator itself (exact, or the noisy mental simulator): an oracle, i.e. an
upper bound of what a learned effect network could predict. It simulates every row it is given
(no cache: wrap it in :class:`~pik_kernel.effects.cache.CachedEffects`), and
:meth:`SimulatorEffects.effects_of_rollout` reads the effects off a real rollout, for an
executed action (:meth:`~pik_kernel.effects.cache.CachedEffects.override`).

The placed body is found in a rollout by the name its physics gives it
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
from puzzles import Action, Puzzle, Rollout

__all__ = ["STATES", "EffectParams", "SimulatorEffects", "baseline_centres", "baseline_change",
           "effects_from_rollout", "event_step", "family_params", "placed_index",
           "scaled_effects"]


STATES: dict[str, int] = {"velocity": 2, "velocity+spin": 3}
"""The effect definitions by :attr:`EffectParams.state`, and their effect dimension ``s``."""


@dataclass(frozen=True)
class EffectParams:
    r"""Every number of the effect definition (see the module docstring).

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
        state: Which state's change the effect is (a key of :data:`STATES`):
            ``"velocity"`` (``s = 2``, the paper's) or ``"velocity+spin"`` (``s = 3``: the
            angular velocity follows).
        spin_scale: With ``"velocity+spin"``, the angular velocity handed to the kernel is
            divided by this (rad/s): a ball of radius 30 px rolling at ``scale`` (100 px/s)
            turns at about 3 rad/s, so both parts are of order one.
        min_rotation: With ``"velocity+spin"``, turns over the window below this (rad) count
            as no spin (the translational part keeps its own ``min_change``).
        counterfactual: Take each displacement relative to the no-action rollout's over the
            same window (see the module docstring).
    """

    threshold: float = 100.0
    window: float = 2.0
    min_change: float = 10.0
    use_box_centres: bool = True
    horizon: float | None = 4.0
    scale: float = 100.0
    state: str = "velocity"
    spin_scale: float = 3.0
    min_rotation: float = 0.1
    counterfactual: bool = False

    def __post_init__(self) -> None:
        if self.window <= 0 or self.scale <= 0 or self.spin_scale <= 0:
            raise ValueError("window, scale and spin_scale must be positive")
        if self.threshold < 0 or self.min_change < 0 or self.min_rotation < 0:
            raise ValueError("threshold, min_change and min_rotation must be non-negative")
        if self.horizon is not None and self.horizon < 0:
            raise ValueError("horizon must be non-negative or None")
        if self.state not in STATES:
            raise ValueError(f"EffectParams.state must be one of {', '.join(STATES)}, "
                             f"got {self.state!r}")
        if not isinstance(self.counterfactual, bool):
            raise ValueError(f"EffectParams.counterfactual must be True or False, "
                             f"got {self.counterfactual!r}")

    @property
    def effect_dim(self) -> int:
        r"""``s``, the dimension of each object's effect under :attr:`state`."""
        return STATES[self.state]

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


def _centres(rollout: Rollout, use_box_centres: bool) -> np.ndarray:
    r"""``T x n x 2`` object centres of a rollout."""
    if use_box_centres:
        b = rollout.boxes
        return (b[..., 0:2] + b[..., 2:4]) / 2.0
    return rollout.positions


def placed_index(rollout: Rollout) -> int | None:
    r"""Index of the placed body among ``rollout.names``; ``None`` if nothing was placed.

    The one place that asks how the placed body is named (:attr:`Rollout.placed`).
    """
    placed = rollout.placed
    return rollout.index(placed) if placed is not None and placed in rollout.names else None


def _step_seconds(rollout: Rollout) -> float:
    t = rollout.times
    return float(t[1] - t[0]) if len(t) > 1 else 0.1


def event_step(rollout: Rollout, object_names: Sequence[str], threshold: float = 100.0,
               use_box_centres: bool = True, horizon: float | None = None) -> int:
    r"""The recorded step of the causal event (0 if the tool never comes within ``threshold``).

    Args:
        rollout: A legal, recorded rollout with the tool placed.
        object_names: The ``D`` dynamic objects considered.
        threshold: Closest-approach distance (px) under which an object is involved.
        use_box_centres: Box centres (True) or body positions.
        horizon: Search only steps at times ``<= horizon`` seconds (``None``: all).

    Returns:
        ``t_event``, an index into ``rollout.times``.
    """
    tool = placed_index(rollout)
    if not rollout.legal or tool is None or len(rollout.times) == 0:
        return 0
    c = _centres(rollout, use_box_centres)
    if horizon is not None:
        last = int(np.searchsorted(rollout.times, horizon + 1e-9, side="right"))
        c = c[:max(last, 1)]
    idx = [rollout.index(n) for n in object_names]
    if not idx:
        return 0
    dist = np.linalg.norm(c[:, idx] - c[:, [tool]], axis=-1)  # T x D
    steps = dist.argmin(axis=0)  # earliest closest approach per object
    close = dist[steps, np.arange(len(idx))] < threshold
    return int(steps[close].min()) if close.any() else 0


def effects_from_rollout(rollout: Rollout, object_names: Sequence[str], threshold: float = 100.0,
                         window: float = 2.0, min_change: float = 10.0,
                         use_box_centres: bool = True, horizon: float | None = None,
                         state: str = "velocity", min_rotation: float = 0.1,
                         baseline: Rollout | None = None) -> np.ndarray:
    r"""The causal effects of an action on each dynamic object, from its rollout.

    Args:
        rollout: The action's rollout (an illegal or untracked one gives zero effects).
        object_names: The ``D`` dynamic objects, in the order of the output rows.
        threshold: See :func:`event_step` (px).
        window: Seconds after the event over which the effect is taken.
        min_change: Displacements (px) over the window below this give a zero velocity.
        use_box_centres: Box centres (True) or body positions.
        horizon: See :func:`event_step`.
        state: A key of :data:`STATES` (see :class:`EffectParams`).
        min_rotation: With ``"velocity+spin"``, turns (rad) below this give a zero spin.
        baseline: The same world's no-action rollout: displacements are then taken relative
            to its own over the same window (counterfactual effects; ``None``: absolute).

    Returns:
        A ``D x s`` array of effects (``s = STATES[state]``): px/s, then rad/s (unscaled).
    """
    D = len(object_names)
    out = np.zeros((D, STATES[state]))
    if not rollout.legal or placed_index(rollout) is None or len(rollout.times) == 0 or D == 0:
        return out
    t0 = event_step(rollout, object_names, threshold, use_box_centres, horizon)
    span = int(round(window / _step_seconds(rollout)))
    t1 = min(t0 + span, len(rollout.times) - 1)
    idx = [rollout.index(n) for n in object_names]
    c = _centres(rollout, use_box_centres)[:, idx]
    change = c[t1] - c[t0]  # D x 2
    if baseline is not None:
        # The window's nominal end: where a solved run stopped early, the world without the
        # action goes on moving.
        at = rollout.times[t0] + np.array([0.0, span * _step_seconds(rollout)])
        change = change - baseline_change(baseline, object_names, at, use_box_centres)
    moved = np.linalg.norm(change, axis=-1) >= min_change
    out[moved, :2] = change[moved] / window
    if state == "velocity+spin":
        turn = rollout.angles[t1, idx] - rollout.angles[t0, idx]  # D; angles are unwrapped
        spun = np.abs(turn) >= min_rotation
        out[spun, 2] = turn[spun] / window
    return out


def baseline_change(baseline: Rollout, object_names: Sequence[str], times: np.ndarray,
                    use_box_centres: bool = True) -> np.ndarray:
    r"""``D x 2`` displacement of the objects in a no-action rollout between two times.

    Args:
        baseline: The no-action rollout (recorded).
        object_names: The ``D`` dynamic objects.
        times: ``[t_0, t_1]`` seconds; each is read at the baseline's nearest recorded step,
            clamped to its last one (a run that stopped early stands still after it).
        use_box_centres: Box centres (True) or body positions.
    """
    c = baseline_centres(baseline, object_names, np.asarray(times, float), use_box_centres)
    return c[1] - c[0]


def baseline_centres(baseline: Rollout, object_names: Sequence[str], times: np.ndarray,
                     use_box_centres: bool = True) -> np.ndarray:
    r"""``len(times) x D x 2`` object centres of a no-action rollout at the given seconds
    (nearest recorded step, clamped to the last)."""
    step = _step_seconds(baseline)
    at = np.clip(np.rint(np.asarray(times, float) / step).astype(int), 0,
                 len(baseline.times) - 1)
    idx = [baseline.index(n) for n in object_names]
    return _centres(baseline, use_box_centres)[at][:, idx]


def scaled_effects(rollout: Rollout, object_names: Sequence[str],
                   params: EffectParams, baseline: Rollout | None = None) -> np.ndarray:
    r"""The effects of :func:`effects_from_rollout` under ``params``, scaled for the kernel.

    Args:
        rollout: The action's rollout.
        object_names: The ``D`` dynamic objects.
        params: The effect definition; velocities are divided by ``params.scale``, a spin by
            ``params.spin_scale``.
        baseline: The no-action rollout of the same world, required (and only used) when
            ``params.counterfactual``.

    Returns:
        A ``D x s`` array, ``s = params.effect_dim``.
    """
    p = params
    if p.counterfactual and baseline is None:
        raise ValueError("counterfactual effects need the no-action rollout (baseline)")
    e = effects_from_rollout(rollout, object_names, p.threshold, p.window, p.min_change,
                             p.use_box_centres, p.horizon, p.state, p.min_rotation,
                             baseline if p.counterfactual else None)
    if p.state == "velocity":
        return e / p.scale
    return e / np.array([p.scale, p.scale] + [p.spin_scale] * (p.effect_dim - 2))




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


def _simulate_chunk(model: SimulatorEffects, actions: list[Action]) -> np.ndarray:
    """Scaled effects of legal actions, in a worker process."""
    if not actions:
        return np.zeros((0, model.num_objects, model.effect_dim))
    return np.stack([model._effects(model.simulate(a)) for a in actions])


class SimulatorEffects:
    r"""An effect model that simulates each action (an oracle effect predictor).

    Implements :class:`~pik_kernel.effects.protocol.RolloutEffects`: it maps
    ``batch_shape x n x d`` encoded actions to ``batch_shape x n x D x s`` effects, ``D`` the
    puzzle's dynamic objects and ``s = params.effect_dim``, scaled as in
    :func:`scaled_effects`. Each action row is decoded, simulated for ``max_time`` seconds
    (exactly, or in the noisy mental simulator when ``noise`` is given, always on the same noise
    sample so that effects are a deterministic function of the action) and reduced to effects
    by :func:`effects_from_rollout`. Illegal actions have zero effects.

    Caveat: it caches nothing, so every call simulates every row it is given (a repeated row
    too); wrap it in :class:`~pik_kernel.effects.cache.CachedEffects` before handing it to a
    kernel, which evaluates the same actions over and over.

    Args:
        puzzle: The puzzle.
        space: Its action space (default :class:`~pik_kernel.action_space.TensorActionSpace`).
        params: The effect definition.
        noise: ``None`` (exact simulator) or :class:`puzzles.noise.NoiseParams` for the noisy
            mental simulator.
        seed: Seed of the mental simulator; every action runs on its noise sample 0 (one
            fixed noisy scene). Unused without noise.
        max_time: Simulated seconds per action. Default ``params.horizon + params.window``
            (6 s with the defaults): long enough to find any event within the horizon and the
            window after it; the full time limit if ``params.horizon`` is None.
        n_jobs: Processes (joblib) that simulate a batch of at least ``parallel_min`` legal
            actions; 1 (default) simulates in process.
        parallel_min: Smallest batch worth sending to worker processes.

    Attributes:
        simulations: Number of actions simulated so far.
    """

    def __init__(self, puzzle: Puzzle, space: TensorActionSpace | None = None,
                 params: EffectParams | None = None, noise: Any = None, seed: int = 0,
                 max_time: float | None = None, n_jobs: int = 1,
                 parallel_min: int = 64) -> None:
        self.puzzle = puzzle
        self.n_jobs = int(n_jobs)
        self.parallel_min = int(parallel_min)
        self.space, self.params, self.objects = model_inputs(puzzle, space, params)
        self.num_objects = len(self.objects)
        if max_time is None:
            max_time = self.params.sim_time if self.params.sim_time is not None else \
                puzzle.max_time
        self.max_time = float(max_time)
        self.short = puzzle.with_time_limit(self.max_time)
        self.noise = noise
        self.seed = int(seed)
        self._mental = None
        if noise is not None:
            from puzzles.noise import MentalSimulator

            self._mental = MentalSimulator(self.short, noise, seed=self.seed)
        self.simulations = 0

    @property
    def effect_dim(self) -> int:
        r"""``s``, from the effect definition (:attr:`EffectParams.effect_dim`)."""
        return self.params.effect_dim

    def __repr__(self) -> str:
        kind = "exact" if self.noise is None else "noisy"
        return (f"SimulatorEffects({self.puzzle.name!r}, {kind}, D={self.num_objects}, "
                f"s={self.effect_dim}, max_time={self.max_time:g})")

    def _effects(self, rollout: Rollout, real: bool = False) -> np.ndarray:
        return scaled_effects(rollout, self.objects, self.params, self._baseline(real))

    def _baseline(self, real: bool) -> Rollout | None:
        r"""The no-action rollout effects are measured against (counterfactual effects only):
        the real puzzle's for a real rollout, else the simulated world's."""
        if not self.params.counterfactual:
            return None
        if real:
            return self.puzzle.baseline
        return self._mental.baseline(0) if self._mental is not None else self.short.baseline

    def simulate(self, action: Action) -> Rollout:
        r"""The short (``max_time``) rollout the model computes effects from."""
        self.simulations += 1
        if self._mental is not None:
            return self._mental.run(action, seed=0)
        return self.short.run(action)

    def effects_of(self, actions: Sequence[Any]) -> np.ndarray:
        r"""Effects of decoded actions.

        Args:
            actions: ``m`` actions.

        Returns:
            An ``m x D x s`` array of scaled effects.
        """
        out = np.zeros((len(actions), self.num_objects, self.effect_dim))
        legal = np.flatnonzero(self.space.legal_mask(actions))
        todo = [actions[i] for i in legal]
        if self.n_jobs != 1 and len(todo) >= self.parallel_min:
            from joblib import Parallel, delayed, effective_n_jobs

            jobs = effective_n_jobs(self.n_jobs)
            chunks = [todo[k::jobs] for k in range(jobs)]
            parts = Parallel(n_jobs=jobs)(delayed(_simulate_chunk)(self, ch) for ch in chunks)
            self.simulations += len(todo)
            res = np.zeros((len(todo), self.num_objects, self.effect_dim))
            for k, part in enumerate(parts):
                res[k::jobs] = part
            out[legal] = res
            return out
        for i, a in zip(legal, todo, strict=True):
            out[i] = self._effects(self.simulate(a))
        return out

    def effects_of_rollout(self, rollout: Rollout) -> Tensor:
        r"""The ``D x s`` scaled effects of a rollout (float64), e.g. an executed action's.

        Args:
            rollout: A rollout in the real puzzle (any length; the event is searched within
                ``params.horizon`` as for simulated actions).
        """
        return torch.from_numpy(self._effects(rollout, real=True))

    def __call__(self, X: Tensor) -> Tensor:
        r"""Effects of encoded actions (every row simulated; see the class caveat).

        Args:
            X: A ``batch_shape x n x d`` tensor of encoded actions.

        Returns:
            A ``batch_shape x n x D x s`` tensor of scaled effects (dtype and device of ``X``).
        """
        shape = X.shape[:-1] + torch.Size([self.num_objects, self.effect_dim])
        flat = X.detach().reshape(-1, X.shape[-1]).cpu().double().numpy()
        if not len(flat):
            return X.new_zeros(shape)
        out = self.effects_of(self.space.decode(torch.from_numpy(flat)))
        return torch.from_numpy(out).to(dtype=X.dtype, device=X.device).reshape(shape)
