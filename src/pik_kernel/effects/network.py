r"""Causal effects foreseen by the frozen dynamics network: the package's default effect model.

:class:`NetworkEffects` maps a puzzle's encoded actions to effects without simulating them: the
:class:`~pik_kernel.dynamics.network.DynamicsNetwork` predicts, in one batched forward pass,
the box-centre trajectories of every dynamic object and of the placed body, and
:func:`~pik_kernel.effects.definition.effects_from_tracks` reduces them to effects: the one
definition, which :class:`~pik_kernel.effects.simulator.SimulatorEffects` applies to simulated
rollouts (closest approach within ``threshold`` and ``horizon``, average velocity over
``window``, ``min_change``, box centres). An executed action's effects are read off its real
rollout with that same definition (:meth:`NetworkEffects.effects_of_rollout`).

The network is frozen: eval mode, no parameter requires grad, so fitting a GP whose kernel
wraps it never changes it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import torch
from torch import Tensor, nn

from pik_kernel.action_space import TensorActionSpace
from pik_kernel.dynamics.network import UNIT, DynamicsNetwork
from pik_kernel.dynamics.scene import SceneBank, ToolShape, puzzle_scene, tool_shape
from pik_kernel.dynamics.weights import load_network, weights_for
from pik_kernel.effects.definition import (
    EffectParams,
    baseline_centres,
    effects_from_rollout,
    effects_from_tracks,
    model_inputs,
)
from pik_kernel.effects.protocol import freeze_module
from puzzles import Puzzle

__all__ = ["NetworkEffects"]


def _with_disc_radius(g: Any, rounded: Tensor, radius: Tensor) -> Any:
    r"""The graph ``g`` of ``m`` placed discs of radii ``rounded`` with the placed body
    (its last node) given the radii ``radius`` instead, differentiably: its point radii, and
    its mass and area features, which grow as the radius squared."""
    last = g.centre.shape[1] - 1
    dtype = g.pads.dtype
    growth = (radius / rounded).to(dtype) ** 2  # m
    pads, props = g.pads.clone(), g.props.clone()
    pads[:, last] = radius.to(dtype)[:, None].expand_as(pads[:, last])
    # props[..., :2] = log1p(mass) / 10, log1p(area) / 10 (SceneBank.graph's features).
    props[:, last, :2] = torch.log1p(torch.expm1(10.0 * props[:, last, :2]) * growth[:, None]) / 10
    return g._replace(pads=pads, props=props)


def _box_centre(points: np.ndarray, pads: np.ndarray) -> np.ndarray:
    lo = (points - pads[:, None]).min(0)
    hi = (points + pads[:, None]).max(0)
    return (lo + hi) / 2.0


class NetworkEffects(nn.Module):
    r"""An effect model that foresees effects with a frozen learned dynamics network.

    Implements :class:`~pik_kernel.effects.protocol.RolloutEffects`: it maps
    ``batch_shape x n x d`` encoded actions to ``batch_shape x n x D x s`` effects (``D`` the
    puzzle's dynamic objects, ``s = params.effect_dim``), scaled as
    :class:`~pik_kernel.effects.simulator.SimulatorEffects` scales them. Illegal actions (the
    action space's geometric rule; nothing is simulated) have zero effects. Rows are processed
    in chunks of ``chunk``; no gradient reaches the network's weights.

    Effects are differentiable in the placement (:attr:`differentiable`) when the action space
    places the body at a point, and a disc's radius, that are affine in its continuous unit
    columns up to a rounding of at most one unit (:meth:`_placement_map`): Virtual Tools' tool
    point exactly, PHYRE's ball ``(x, y, r)`` up to its whole pixels. Called on actions that
    require grad, with gradients enabled, the network then runs with autograd on that affine
    placement, unrounded, so that BoTorch's ``optimize_acqf`` can follow the gradient through
    the kernel. Without autograd the effects are those of the placement as simulated (PHYRE:
    rounded to whole pixels; the two differ by under a pixel). A categorical column (the tool)
    and the legality rule have no gradient, and effects are piecewise smooth (an event or
    ``min_change`` threshold crossed jumps).

    Caveat: the network predicts exact (noise-free) dynamics from the scene as it starts; its
    effects are its best single guess, not an average over possible futures.

    Args:
        puzzle: the puzzle.
        space: its action space (default :class:`~pik_kernel.action_space.TensorActionSpace`).
        params: the effect definition (default :class:`EffectParams`); its ``horizon + window``
            must fit in the network's predicted steps.
        seed: unused (the prediction is deterministic); accepted for the registry's call.
        network: the frozen network (default: the shipped weights of ``weights``).
        weights: a shipped weights name (a family, ``"vt"``, or a family and fold,
            ``"phyre-cross-0"``) or a ``weights.pt`` path; default, the puzzle's family's
            network for it (:func:`~pik_kernel.dynamics.weights.weights_for`: on PHYRE, a
            fold's network that never saw the task's template).
        chunk: rows per forward pass.
        step: seconds between the network's predicted steps (default: what its weights
            record, :attr:`step_seconds` set by :func:`~pik_kernel.dynamics.weights.
            load_network`, else the puzzle's clock step).
    """

    def __init__(self, puzzle: Puzzle, space: TensorActionSpace | None = None,
                 params: EffectParams | None = None, seed: int = 0,
                 network: DynamicsNetwork | None = None, weights: str | None = None,
                 chunk: int = 1024, step: float | None = None) -> None:
        super().__init__()
        if network is None:
            network, _ = load_network(weights or weights_for(puzzle))
        self.network = freeze_module(network)
        self.puzzle = puzzle
        self.space, self.params, self.objects = model_inputs(puzzle, space, params)
        if not self.params.use_box_centres:
            raise ValueError("NetworkEffects predicts box centres: EffectParams("
                             "use_box_centres=False) needs SimulatorEffects")
        self.num_objects = len(self.objects)
        # Seconds between the network's steps: its data's (PHYRE: every 6th 1/60 s step), or
        # the puzzle's clock step (VT's weights predict every 0.1 s clock step).
        self.step = float(step or getattr(network, "step_seconds", None) or puzzle.clock_step)
        need = self.params.sim_time if self.params.sim_time is not None else puzzle.max_time
        steps = network.config.steps
        if need > steps * self.step + 1e-9:
            raise ValueError(f"the effects need {need:g} s of {puzzle.name!r} but the network "
                             f"({weights or 'given'}) predicts {steps} steps of {self.step:g} s: "
                             "weights made for another family?")
        self.chunk = int(chunk)
        scene = puzzle_scene(puzzle)
        self.bank = SceneBank([scene], dtype=next(network.parameters()).dtype)
        self._start = torch.tensor(np.array([_box_centre(p, r) for p, r in
                                             zip(scene.points, scene.pads)]) + scene.centre,
                                   dtype=torch.float64)  # D x 2 box centres at t = 0
        self._shapes: dict[tuple, tuple[ToolShape, np.ndarray]] = {}
        self._baseline = self._baseline_tracks(steps + 1) if self.params.counterfactual else None
        self.predictions = 0
        self.differentiable = self._placement_map()

    def _baseline_tracks(self, T: int) -> Tensor:
        r"""``T x D x 2`` box centres of the puzzle's no-action rollout at the network's steps:
        the counterfactual of counterfactual effects. The network predicts an action's
        tracks; the world without the action is the simulator's own (one exact run)."""
        times = np.arange(T) * self.step
        return torch.from_numpy(baseline_centres(self.puzzle.baseline, self.objects, times))

    def _placement_map(self) -> bool:
        r"""Whether the placement is affine in the continuous unit columns, up to rounding.

        The placement point ``(x, y)`` and, for a disc, its ``radius`` are read at the unit
        encoding's origin and at each continuous column set to 1 (categorical columns at their
        first category), which gives an affine map ``offset + u_cont @ slope``; it must then
        agree with the placements of random rows to within one unit (the space may round to
        whole pixels, as PHYRE's does), else the effects are not differentiable. Sets
        ``_cont_dims`` (``k``), ``_offset`` (``c``) and ``_slope`` (``k x c``, ``c = 2`` or 3).
        """
        sp = self.space
        dims = list(sp.cont_dims)
        if len(dims) < 2:
            return False

        def read(U: np.ndarray) -> np.ndarray | None:
            rows = []
            for a in sp.space.from_unit(U):
                p = sp.placement(a)
                rows.append((p.x, p.y) if p.radius is None else (p.x, p.y, p.radius))
            return np.array(rows, float) if len({len(r) for r in rows}) == 1 else None

        corners = np.zeros((len(dims) + 1, sp.dim))
        corners[np.arange(1, len(dims) + 1), dims] = 1.0
        probe = np.random.default_rng(0).random((8, sp.dim))
        probe[:, sp.cat_dims] = 0.0
        q = read(np.vstack([corners, probe]))
        if q is None:  # some placements are discs and others not
            return False
        offset, slope = q[0], q[1:len(dims) + 1] - q[0]
        fitted = offset + probe[:, dims] @ slope
        if not np.all(np.abs(q[len(dims) + 1:] - fitted) <= 1.0 + 1e-9):
            return False
        self._cont_dims = dims
        self._offset = torch.from_numpy(offset)
        self._slope = torch.from_numpy(slope)
        return True

    @property
    def effect_dim(self) -> int:
        r"""``s``, from the effect definition."""
        return self.params.effect_dim

    def extra_repr(self) -> str:
        return f"{self.puzzle.name!r}, D={self.num_objects}, s={self.effect_dim}"

    def _shape(self, parts, radius: float | None = None) -> tuple[ToolShape, np.ndarray]:
        r"""The placed body's shape and its box centre relative to the placement point."""
        key = (id(parts), radius)
        if key not in self._shapes:
            s = tool_shape(parts, radius)
            self._shapes[key] = (s, _box_centre(s.points, s.pads) + s.offset)
        return self._shapes[key]

    def trajectories(self, actions: Sequence[Any], xy: Tensor | None = None,
                     radius: Tensor | None = None) -> tuple[Tensor, Tensor, Tensor]:
        r"""Predicted tracks of decoded (legal) actions.

        Args:
            actions: ``m`` actions.
            xy: ``m x 2`` placement points to use instead of the actions' own (carrying a
                gradient; see :attr:`differentiable`).
            radius: ``m`` disc radii to use instead of the placements' own (carrying a
                gradient; only where every placement is a disc).

        Returns:
            ``(objects, tool, angles)``: ``m x T x D x 2`` and ``m x T x 2`` box centres (px)
            and ``m x T x D`` angles, at steps ``0 .. steps`` (float64).
        """
        m, D = len(actions), self.num_objects
        placements = [self.space.placement(a) for a in actions]
        shapes, box = zip(*(self._shape(p.parts, p.radius) for p in placements)) if m \
            else ((), ())
        if xy is None:
            xy = torch.tensor([(p.x, p.y) for p in placements],
                              dtype=torch.float64).reshape(m, 2)
        g = self.bank.graph(torch.zeros(m, dtype=torch.long), shapes, xy)
        if radius is not None:
            g = _with_disc_radius(g, torch.tensor([p.radius for p in placements],
                                                  dtype=torch.float64), radius)
        # The network may have been cast since (e.g. with the GP it sits in, to float64).
        dtype = next(self.network.parameters()).dtype
        g = type(g)(*(t.to(dtype) if t.is_floating_point() else t for t in g))
        pred = self.network(g).double()  # m x N x steps x 3
        self.predictions += m
        zero = torch.zeros(m, g.centre.shape[1], 1, 3, dtype=torch.float64)
        pred = torch.cat([zero, pred], 2)  # step 0: no displacement
        start_tool = torch.tensor(np.array(box), dtype=torch.float64).reshape(m, 2) + xy.double()
        objects = self._start[None, None] + pred[:, :D, :, :2].transpose(1, 2) * UNIT
        tool = start_tool[:, None] + pred[:, -1, :, :2] * UNIT
        angles = pred[:, :D, :, 2].transpose(1, 2)
        return objects, tool, angles

    def effects_of(self, actions: Sequence[Any]) -> np.ndarray:
        r"""``m x D x s`` scaled effects of decoded actions (zeros for illegal ones)."""
        with torch.no_grad():
            return self._effects(actions).numpy()

    def _effects(self, actions: Sequence[Any], placed: Tensor | None = None) -> Tensor:
        r"""``m x D x s`` effects (float64); ``placed``: the ``m x 2`` placement points, or
        ``m x 3`` points and disc radii, with a gradient (rows of illegal actions are zero, with
        a zero gradient)."""
        out = torch.zeros(len(actions), self.num_objects, self.effect_dim, dtype=torch.float64)
        if placed is not None:  # a zero gradient, not none, where nothing is placed
            out = out + 0.0 * placed[:, :1, None]
        legal = np.flatnonzero(self.space.legal_mask(actions)) if len(actions) else []
        for start in range(0, len(legal), self.chunk):
            idx = legal[start:start + self.chunk]
            rows = None if placed is None else placed[idx]
            obj, tool, _ = self.trajectories(
                [actions[i] for i in idx], None if rows is None else rows[:, :2],
                None if rows is None or rows.shape[-1] < 3 else rows[:, 2])
            out = out.index_put((torch.as_tensor(idx),),
                                effects_from_tracks(obj, tool, self.step, self.params,
                                                    self._baseline))
        return out

    def effects_of_rollout(self, rollout: Any) -> Tensor:
        r"""The ``D x s`` scaled effects of a real rollout (float64), by the same definition."""
        baseline = self.puzzle.baseline if self.params.counterfactual else None
        return effects_from_rollout(rollout, self.objects, self.params, baseline)

    def forward(self, X: Tensor) -> Tensor:
        r"""Effects of encoded actions.

        Args:
            X: ``batch_shape x n x d`` encoded actions.

        Returns:
            ``batch_shape x n x D x s`` scaled effects (dtype and device of ``X``).
        """
        shape = X.shape[:-1] + torch.Size([self.num_objects, self.effect_dim])
        flat = X.reshape(-1, X.shape[-1]).cpu().double()
        if not len(flat):
            return X.new_zeros(shape)
        actions = self.space.decode(flat.detach())
        if self.differentiable and X.requires_grad and torch.is_grad_enabled():
            out = self._effects(actions, self._offset + flat[:, self._cont_dims] @ self._slope)
        else:
            out = torch.from_numpy(self.effects_of(actions))
        return out.to(dtype=X.dtype, device=X.device).reshape(shape)

    @classmethod
    def pretrained(cls, family: str, puzzle: Puzzle, fold: int | str | None = None,
                   **kwargs: Any) -> NetworkEffects:
        r"""The effect model of ``puzzle`` with ``family``'s shipped weights (checksum checked).

        Args:
            family: the family whose weights to use (``"vt"``, ``"phyre"``), or a shipped
                weights name (``"phyre-cross-0"``) or ``weights.pt`` path.
            puzzle: the puzzle.
            fold: for a family with folds (PHYRE), the fold whose network to use: a
                cross-template seed or ``"within:K"``; default, the first fold whose test
                set holds the puzzle (``puzzles.families.phyre.tasks.folds_of`` names them).
            **kwargs: as :class:`NetworkEffects`.

        Raises:
            ValueError: a fold that trained on the puzzle, or one given to a family without.

        Example:
            >>> from puzzles.families import get_family
            >>> basic = get_family("vt").load_puzzle("Basic")
            >>> effects = NetworkEffects.pretrained("vt", basic)
            >>> task = get_family("phyre").load_puzzle("00007:008")
            >>> effects = NetworkEffects.pretrained("phyre", task, fold=9)
        """
        from puzzles.families import FAMILIES

        if family not in FAMILIES:  # a shipped weights name ("phyre-cross-0") or a path
            if fold is not None:
                raise ValueError(f"fold={fold!r} needs a family name, got weights {family!r}")
            return cls(puzzle, weights=family, **kwargs)
        return cls(puzzle, weights=weights_for(puzzle, fold, family), **kwargs)
