r"""Memoising an effect model: the package's one effect cache.

:class:`CachedEffects` wraps any :class:`~pik_kernel.effects.protocol.EffectModel` and keys
every action row on its dtype and exact bytes, so a kernel evaluated again and again on the
same candidates (every fit, every acquisition) computes each candidate's effects once. It is
also where an agent records what it *observed*: :meth:`CachedEffects.override` makes the
effects of one action row those of its real rollout, whatever the wrapped model predicts.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any

import torch
from torch import Tensor, nn

from pik_kernel.effects.protocol import (
    EffectModel,
    check_effects_shape,
    freeze_module,
    is_differentiable,
)

__all__ = ["CachedEffects"]

Key = tuple[str, bytes]


_SAME_SIZE_INT = {1: torch.uint8, 2: torch.int16, 4: torch.int32, 8: torch.int64}


def _bits(t: Tensor) -> Tensor:
    r"""``t`` reinterpreted as integers of its element size, so that ``==`` compares bytes
    (``0.0`` and ``-0.0`` differ, a NaN equals itself), as the cache keys do."""
    if t.is_complex():
        t = torch.view_as_real(t)
    if t.is_floating_point():
        return t.view(_SAME_SIZE_INT[t.element_size()])
    return t


def _same_bytes(whole: Tensor, first: Tensor) -> bool:
    r"""Whether every slice of ``whole`` has the bytes of ``first`` (its first slice)."""
    bits = _bits(whole)
    return torch.equal(bits, _bits(first).expand_as(bits))


def _distinct_part(actions: Tensor) -> Tensor:
    r"""The smallest part of ``batch_shape x n x d`` actions that the rest only repeats.

    A dimension (all but the last) is a repeat if it has stride 0 (``expand``), or, for the
    batch dimensions, if every slice along it has the first slice's bytes. BoTorch's batch of
    ``b`` one-point posteriors is the case that matters: gpytorch hands the kernel the
    training inputs as ``b x n x d``, ``b`` copies of one ``n x d`` tensor, and keying
    ``b * n`` rows one by one costs more than the whole posterior.
    """
    part = actions
    for i in range(actions.dim() - 1):
        if part.shape[i] < 2:
            continue
        first = part.narrow(i, 0, 1)
        if part.stride(i) == 0 or (i < actions.dim() - 2 and _same_bytes(part, first)):
            part = first
    return part


def _view_key(t: Tensor) -> tuple:
    r"""What picks ``t`` out of the memory it views: its offset, shape, strides and dtype."""
    return t.storage_offset(), tuple(t.shape), t.stride(), t.dtype


def _row_slice(t: Tensor, base: Tensor) -> slice | None:
    r"""The rows ``a:b`` of ``base`` that ``t`` is, if ``t`` is ``base[..., a:b, :]`` (same
    batch shape and strides, at least one batch dimension), else ``None``."""
    if t.dim() < 3 or t.shape[:-2] != base.shape[:-2] or t.shape[-1] != base.shape[-1] \
            or t.stride() != base.stride() or base.stride(-2) == 0:
        return None
    start, rest = divmod(t.storage_offset() - base.storage_offset(), base.stride(-2))
    if rest or start < 0 or start + t.shape[-2] > base.shape[-2]:
        return None
    return slice(start, start + t.shape[-2])


def _row_keys(flat: Tensor) -> list[Key]:
    r"""Cache keys of ``m x d`` action rows: the dtype and the raw bytes of each row."""
    rows = flat.detach().cpu().contiguous()
    tag = str(rows.dtype)
    return [(tag, r.tobytes()) for r in rows.view(torch.uint8).numpy()]


class CachedEffects(nn.Module):
    r"""Memoise an effect model on the exact bytes of each action row.

    Every action row (the last dimension of ``batch_shape x n x d`` actions) is keyed on its
    dtype and raw bytes, so only rows never seen before are sent to the wrapped model, in one
    batched ``m x d`` call (each distinct row once, in order of first appearance). The output
    is ``batch_shape x n x D x s`` with ``D`` and ``s`` the wrapped model's.

    Caveats:

    * Two rows that differ in any bit (including ``0.0`` vs ``-0.0``, or the same values in
      another dtype) are different keys: query with the dtype the rows were cached in.
    * Cached effects are detached (constants), in the dtype the wrapped model returned them;
      the result is moved to the device of the actions but not cast.
    * When the wrapped model is differentiable
      (:func:`~pik_kernel.effects.protocol.is_differentiable`) and the actions require grad
      (``optimize_acqf``), the wrapped model is called once, with autograd: cached rows keep
      their cached values (overrides included) with the model's gradient, so that an
      optimiser started on an executed action still has a direction; new rows get the model's
      values and gradient and are not cached (an optimiser's iterates would only fill the
      cache). A batch slice that repeats the first bitwise (gpytorch's ``b`` copies of the
      training inputs in a batch of ``b`` posteriors) is computed once, and its gradient
      reaches the first copy only. The same view of the same tensor, unmodified, queried
      again before a backward pass has gone through the answer (a posterior's variance and
      its cross-covariance both read the test points) gets the same answer, graph included.
    * The wrapped model is assumed frozen; if it is an ``nn.Module`` it is frozen here (no
      parameter requires grad, eval mode). Call :meth:`clear` if it ever changes (that also
      forgets every :meth:`override`).
    * A wrapped ``nn.Module`` is referenced, not registered as a submodule: the cache's
      ``parameters()``, ``modules()`` and ``state_dict()`` leave it out, because gpytorch
      walks a GP's whole module tree on every marginal-likelihood evaluation (priors, added
      loss terms) and a dynamics network is most of that tree. Casts and moves
      (``.to``, ``.double()``, ``.cuda()``) still reach it, as they would a submodule, so a
      GP built on float64 data runs its network in float64. Save the network on its own.
    * With ``max_size``, overridden rows may be evicted like any other, after which the model's
      prediction is used again; leave ``max_size=None`` when overrides must persist.

    Example:
        >>> cached = CachedEffects(FunctionEffects(fn, num_objects=2))
        >>> cached.prefetch(candidates)               # n x d: each row computed once
        >>> cached.override(x_executed, observed)     # D x s: the real rollout's effects win

    Attributes:
        model: The wrapped effect model.
        hits: Number of action rows answered from the cache.
        misses: Number of action rows sent to the wrapped model.
        revision: Number of changes to cached values (:meth:`override`, :meth:`clear`).
    """

    def __init__(self, model: EffectModel, max_size: int | None = None) -> None:
        r"""
        Args:
            model: The effect model to memoise.
            max_size: Keep at most this many rows (least recently used are evicted);
                ``None`` (default) keeps everything.
        """
        super().__init__()
        if not isinstance(model, EffectModel):
            raise TypeError("model must satisfy the EffectModel protocol.")
        if max_size is not None and max_size < 1:
            raise ValueError("max_size must be positive or None.")
        if isinstance(model, nn.Module):
            freeze_module(model)
        object.__setattr__(self, "model", model)  # referenced, not a submodule (see Caveats)
        self.num_objects = int(model.num_objects)
        self.effect_dim = int(model.effect_dim)
        self.differentiable = is_differentiable(model)
        self.max_size = max_size
        self._cache: OrderedDict[Key, Tensor] = OrderedDict()
        # The last query and its answer: a GP fit evaluates its kernel on the very same
        # training tensor hundreds of times, and keying its rows each time costs more than
        # the kernel itself. Any change to the cache forgets it.
        self._last: tuple[Tensor, int, Tensor] | None = None
        # The same for queries with autograd (see _live); dropped once a backward pass uses it.
        self._last_live: tuple[Tensor, tuple, Tensor] | None = None
        self.hits = 0
        self.misses = 0
        # Counts the changes to cached values (overrides, clears), so that a kernel keeping
        # results derived from them (PhysicsInformedKernel's Gram parts) can tell they changed.
        self.revision = 0

    def __len__(self) -> int:
        return len(self._cache)

    def clear(self) -> None:
        r"""Empty the cache (overrides included) and reset the hit/miss counters."""
        self._cache.clear()
        self._last = self._last_live = None
        self.revision += 1
        self.hits = 0
        self.misses = 0

    def train(self, mode: bool = True) -> CachedEffects:
        r"""Set the training flag of this wrapper; a wrapped module always stays in eval mode."""
        super().train(mode)
        # A GP sets its modes several times per fit; setting every module of a network that
        # is already all in eval mode would change nothing and cost more than checking.
        if isinstance(self.model, nn.Module) and any(m.training for m in self.model.modules()):
            self.model.eval()
        return self

    def _apply(self, fn: Any, recurse: bool = True) -> CachedEffects:
        r"""Casts and moves of the cache (``.to``, ``.double()``) reach the wrapped module."""
        super()._apply(fn, recurse)
        if recurse and isinstance(self.model, nn.Module) and not _keeps_tensors(fn, self.model):
            self.model._apply(fn)
        return self

    def _evict(self, keys: list[Key]) -> None:
        r"""Mark ``keys`` most recently used and drop the oldest rows beyond ``max_size``."""
        if self.max_size is None:
            return
        for k in keys:
            if k in self._cache:
                self._cache.move_to_end(k)
        while len(self._cache) > self.max_size:
            self._cache.popitem(last=False)

    def forward(self, actions: Tensor) -> Tensor:
        r"""Effects of ``actions``: ``batch_shape x n x d -> batch_shape x n x D x s``."""
        if self.differentiable and actions.requires_grad and torch.is_grad_enabled():
            return self._live(actions)
        # Inference tensors have no version counter; an LRU cache must see every query.
        memo = self.max_size is None and not actions.is_inference()
        last = self._last
        if memo and last is not None and last[0] is actions and last[1] == actions._version:
            self.hits += actions.shape[:-1].numel()
            return last[2]
        batch = actions.shape[:-1]
        out_shape = batch + torch.Size([self.num_objects, self.effect_dim])
        distinct = _distinct_part(actions)
        if distinct is not actions:
            # Key each distinct row once, not once per repeat: the answer is the same rows'
            # cached effects, laid out as a full query's (contiguous), so every value and
            # every later operation on it is as if all rows had been keyed.
            result = self._lookup(distinct)
            self.hits += batch.numel() - distinct.shape[:-1].numel()
            result = result.expand(out_shape).contiguous()
        else:
            result = self._lookup(actions)
        if memo:
            self._last = (actions, actions._version, result)
        return result

    def _live(self, actions: Tensor) -> Tensor:
        r"""Effects of ``batch_shape x n x d`` actions that require grad, with the wrapped
        model's gradient (see the Caveats).

        A view of rows ``a:b`` of a tensor of the same batch shape (gpytorch's test and
        training points, slices of one ``cat``) is answered from the effects of the whole
        tensor, computed on the first such query: one model call per posterior."""
        out_shape = actions.shape[:-1] + torch.Size([self.num_objects, self.effect_dim])
        if out_shape.numel() == 0:
            return actions.new_zeros(out_shape)
        base = actions if actions._base is None else actions._base
        rows = _row_slice(actions, base) if base.requires_grad else None
        key = (base._version, None if rows is not None else _view_key(actions))
        last = self._last_live
        if last is None or last[0] is not base or last[1] != key:
            whole = self._live_effects(base if rows is not None else actions)
            self._last_live = last = (base, key, whole)
            if whole.requires_grad:
                whole.register_hook(self._forget_live)
        else:
            self.hits += actions.shape[:-1].numel()
        return last[2] if rows is None else last[2][..., rows, :, :]

    def _live_effects(self, actions: Tensor) -> Tensor:
        r"""``batch_shape x n x D x s`` effects with the model's gradient, in one model call:
        cached rows keep their values; a position ``j`` of the ``n`` whose rows are the same
        bits in every batch slice is computed once (its gradient reaches the first slice)."""
        n, d = actions.shape[-2:]
        slices = actions.reshape(-1, n, d)
        same = (_bits(slices) == _bits(slices[:1])).reshape(len(slices), n, -1).all(-1).all(0)
        once, each = same.nonzero().squeeze(-1), (~same).nonzero().squeeze(-1)
        flat = torch.cat([slices[0, once], slices[:, each].reshape(-1, d)])
        index = torch.empty(len(slices), n, dtype=torch.long)
        index[:, once] = torch.arange(len(once))
        index[:, each] = len(once) + torch.arange(len(slices) * len(each)).reshape(len(slices), -1)
        keys = _row_keys(flat)
        cached = [self._cache.get(k) for k in keys]
        known = sum(c is not None for c in cached)
        self.hits += index.numel() - len(keys) + known
        self.misses += len(keys) - known
        self._evict([k for k, c in zip(keys, cached) if c is not None])
        live = check_effects_shape(self.model(flat), flat, self)
        values = torch.stack([live[i].detach() if c is None else c.to(live)
                              for i, c in enumerate(cached)])
        values = (values + (live - live.detach())).to(actions.device)  # the model's gradient
        return values[index].reshape(actions.shape[:-1] + values.shape[-2:])

    def _forget_live(self, grad: Tensor) -> None:
        r"""A backward pass reached the last live answer: its graph may be freed now."""
        self._last_live = None

    def _lookup(self, actions: Tensor) -> Tensor:
        r"""Cached effects of ``batch_shape x n x d`` actions (rows never seen are computed,
        in one batched call), ``batch_shape x n x D x s``, counting hits and misses."""
        flat = actions.reshape(-1, actions.shape[-1])
        out_shape = actions.shape[:-1] + torch.Size([self.num_objects, self.effect_dim])
        if flat.shape[0] == 0:
            return actions.new_zeros(out_shape)
        keys = _row_keys(flat)
        missing: dict[Key, int] = {}
        for i, key in enumerate(keys):
            if key not in self._cache and key not in missing:
                missing[key] = i
        if missing:
            self._last = None
            rows = flat[list(missing.values())].detach()
            new = check_effects_shape(self.model(rows), rows, self).detach()
            for j, key in enumerate(missing):
                self._cache[key] = new[j]
        self.misses += len(missing)
        self.hits += len(keys) - len(missing)
        result = torch.stack([self._cache[k] for k in keys]).to(actions.device)
        self._evict(keys)
        return result.reshape(out_shape)

    def prefetch(self, actions: Tensor) -> None:
        r"""Compute (and cache) the effects of ``batch_shape x n x d`` actions ahead of use."""
        self(actions.reshape(-1, actions.shape[-1]))

    def override(self, action: Tensor, effects: Any) -> Tensor:
        r"""Make ``effects`` the effects of one action row, whatever the model predicts.

        Used for "the executed action's effects are taken from its real rollout": pass the
        row the action is encoded as and, e.g., ``model.effects_of_rollout(rollout)``
        (:class:`~pik_kernel.effects.protocol.RolloutEffects`).

        Args:
            action: The action's ``d`` row (any shape with ``d`` elements), in the dtype later
                queries use (the key is the dtype and the bytes).
            effects: Its ``D x s`` effects (tensor or array).

        Returns:
            The ``D x s`` effects now cached for the row (detached, in the row's dtype if it
            is a floating dtype).
        """
        row = action.detach().reshape(1, -1)
        shape = torch.Size([self.num_objects, self.effect_dim])
        value = torch.as_tensor(effects).detach().clone()
        if value.shape != shape:
            raise ValueError(f"override expects D x s = {tuple(shape)} effects, "
                             f"got {tuple(value.shape)}")
        if row.is_floating_point():
            value = value.to(dtype=row.dtype)
        key = _row_keys(row)[0]
        self._cache[key] = value
        self._last = self._last_live = None
        self.revision += 1
        self._evict([key])
        return value

    def extra_repr(self) -> str:
        return (f"model={type(self.model).__name__}, size={len(self._cache)}, "
                f"max_size={self.max_size}")


def _keeps_tensors(fn: Any, module: nn.Module) -> bool:
    r"""Whether ``fn`` returns every parameter and buffer of ``module`` itself, as a cast to
    the dtype and device they already have does: applying it would then change nothing. (A GP
    casts its modules to its data's dtype each time it is built.)"""
    tensors = list(module.parameters()) + list(module.buffers())
    return all(t.grad is None and fn(t) is t for t in tensors)
