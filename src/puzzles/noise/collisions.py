r"""Collision noise: an ``on_build`` hook that perturbs every contact of a run.

The noise of :func:`collision_noise`, an ``on_build`` hook for
:meth:`~puzzles.puzzle.Puzzle.run`: a ``pre_solve`` callback on solid-solid and tool-solid
contacts that, at every substep and for every contact pair, adds truncated normal noise (sd
``collision_elasticity``) to the arbiter's restitution (kept non-negative) and rotates the
contact normal by a normal angle (sd ``collision_direction``; the reference wraps the angle
to ``[0, 2 pi)``, which does not change the rotation). The normal is rotated through
Chipmunk's contact-point-set API directly because pymunk 6.4's
``Arbiter.contact_point_set`` setter copies the first contact point onto all of them (the
reference went through that setter; ``copy_first_point=True`` reproduces it).

The callback runs in C (``puzzles._native._collision_noise``) where that was built and the
``"collision_noise"`` path of :func:`puzzles._native.prefer_native` is on, else in Python; the
two draw the same numbers in the same order and give bit-identical rollouts.
"""

from __future__ import annotations

import functools
import math
import weakref
from collections.abc import Callable
from typing import Any

import numpy as np
import pymunk as pm
from pymunk._chipmunk_cffi import ffi, lib

from puzzles._native import chipmunk_function, enabled, load, void_pointer
from puzzles.building import COLTYPE_PLACED, COLTYPE_SOLID
from puzzles.noise.params import NoiseParams
from puzzles.world import Simulation

__all__ = ["collision_noise"]


_BLOCK = 4096
"""Normal draws per block: the compiled and Python callbacks must use the same size."""


def _normal_stream(rng: np.random.Generator, block: int = _BLOCK) -> Callable[[], float]:
    """Standard normal draws served from blocks (a scalar draw per contact would be slow)."""

    def draws():
        while True:
            yield from rng.standard_normal(block).tolist()

    return draws().__next__


_PRE_SOLVE = "cpBool(cpArbiter *, cpSpace *, cpDataPointer)"
"""Chipmunk's pre-solve callback type."""


def _noop(sim: Simulation) -> None:
    return None


def collision_noise(params: NoiseParams, rng: np.random.Generator, *,
                    copy_first_point: bool = False,
                    compiled: bool | None = None) -> Callable[[Simulation], None]:
    r"""An ``on_build`` hook that makes a simulation's collisions noisy.

    The hook installs a ``pre_solve`` callback on the solid-solid and tool-solid collision
    handlers. Existing callbacks are kept: the world's ``begin`` / ``separate`` callbacks (goal
    sensors, touch goals) are left in place, and an existing ``pre_solve`` is called after the
    noise. With no collision noise in ``params`` the hook does nothing.

    Chipmunk calls the callback for every contact pair at every substep. Where the compiled
    callback (``puzzles._native._collision_noise``, built at install) is available it is installed
    directly in Chipmunk; it draws the same numbers in the same order and does the same
    arithmetic as the Python callback, so the two give bit-identical rollouts, several times
    faster. A handler that already has a ``pre_solve`` gets the Python callback, chained.

    Args:
        params: noise levels (``collision_direction``, ``collision_elasticity``).
        rng: the random generator the callback draws from, in contact order.
        copy_first_point: reproduce pymunk 6.4's ``contact_point_set`` setter, which the
            reference used: every contact point is replaced by the first one.
        compiled: use the compiled callback; ``None`` (default) uses it when it was built
            (and not switched off by :func:`puzzles._native.prefer_native`).

    Returns:
        ``hook(sim)``, to pass as ``on_build`` to :meth:`~puzzles.puzzle.Puzzle.run`.

    Raises:
        RuntimeError: ``compiled=True`` and the compiled callback was not built.
    """
    if not params.collision_noise:
        return _noop
    if compiled and _compiled is None:
        raise RuntimeError("the compiled collision noise (puzzles._native._collision_noise) was "
                           "not built: reinstall the package with a C compiler (pip install -e .)")
    use_compiled = (_compiled is not None and enabled("collision_noise")) if compiled is None \
        else compiled
    sd_dir, sd_e = params.collision_direction, params.collision_elasticity

    def install(sim: Simulation) -> None:
        handlers = [sim.space.add_collision_handler(*pair) for pair in _NOISY_PAIRS]
        if use_compiled and all(h.pre_solve is None for h in handlers):
            if _install_compiled(sim, handlers, rng, sd_e, sd_dir, copy_first_point):
                return
        _install_python(handlers, rng, sd_e, sd_dir, copy_first_point)

    return install


_NOISY_PAIRS = ((COLTYPE_SOLID, COLTYPE_SOLID), (COLTYPE_PLACED, COLTYPE_SOLID))


def _python_noisify(rng: np.random.Generator, sd_e: float, sd_dir: float,
                    copy_first_point: bool) -> Callable[[Any], None]:
    """The Python callback's body: noise on one raw ``cpArbiter *``."""
    normal = _normal_stream(rng)
    get_e, set_e = lib.cpArbiterGetRestitution, lib.cpArbiterSetRestitution
    get_set, set_set = lib.cpArbiterGetContactPointSet, lib.cpArbiterSetContactPointSet
    cps = ffi.new("cpContactPointSet *")
    cos, sin = math.cos, math.sin

    def noisify_raw(a: Any) -> None:
        if sd_e > 0:
            e = get_e(a)
            for _ in range(100):  # acceptance >= 1/2 per draw
                noisy = e + sd_e * normal()
                if noisy >= 0:
                    set_e(a, noisy)
                    break
        if sd_dir > 0:
            theta = sd_dir * normal()
            c, s = cos(theta), sin(theta)
            cps[0] = get_set(a)
            n = cps.normal
            nx, ny = n.x, n.y
            n.x, n.y = nx * c - ny * s, nx * s + ny * c
            if copy_first_point:
                first = cps.points[0]
                for i in range(1, cps.count):
                    cps.points[i] = first
            set_set(a, cps)

    return noisify_raw


def _install_python(handlers: list[Any], rng: np.random.Generator, sd_e: float, sd_dir: float,
                    copy_first_point: bool) -> None:
    noisify_raw = _python_noisify(rng, sd_e, sd_dir, copy_first_point)

    def noisify(arb: pm.Arbiter, space: pm.Space, data: Any) -> bool:
        noisify_raw(arb._arbiter)
        return True

    # A raw cffi callback skips pymunk's dispatch (a handle lookup and an Arbiter object per
    # call), a third of a noisy rollout's time. ``handler.pre_solve`` still reports ``noisify``.
    def raw(a: Any, space: Any, data: Any) -> int:
        noisify_raw(a)
        return 1

    for handler in handlers:
        previous = handler.pre_solve
        if previous is None:
            handler.pre_solve = noisify
            handler._noise_callback = ffi.callback(_PRE_SOLVE, raw)  # kept alive here
            handler._handler.preSolveFunc = handler._noise_callback
        else:
            def chained(arb, space, data, _prev=previous):
                noisify(arb, space, data)
                return _prev(arb, space, data)

            handler.pre_solve = chained


# ---- the compiled callback ----------------------------------------------------------------
_compiled = load("_collision_noise")  # without it the Python callback gives the same rollouts

if _compiled is not None:
    @_compiled.ffi.def_extern()
    def noise_refill(handle: Any, buffer: Any, n: int) -> None:
        """Fills the compiled callback's buffer with the next ``n`` standard normal draws."""
        draws = np.ascontiguousarray(_compiled.ffi.from_handle(handle).standard_normal(n))
        _compiled.ffi.memmove(buffer, draws, draws.nbytes)


def _address(cdata: Any) -> int:
    return int(ffi.cast("uintptr_t", cdata))


class _CompiledNoise:
    """The compiled callback's state for one space: its draws, levels and registration."""

    def __init__(self, space: pm.Space, rng: np.random.Generator, sd_e: float, sd_dir: float,
                 copy_first_point: bool):
        cffi, clib = _compiled.ffi, _compiled.lib
        self._handle = cffi.new_handle(rng)
        state = clib.noise_new(
            *(chipmunk_function(_compiled, name) for name in (
                "cpArbiterGetRestitution", "cpArbiterSetRestitution",
                "cpArbiterGetContactPointSet", "cpArbiterSetContactPointSet")),
            sd_e, sd_dir, int(copy_first_point), self._handle, _BLOCK)
        if state == cffi.NULL:
            raise MemoryError("could not allocate the collision-noise state")
        self._state = cffi.gc(state, clib.noise_free)
        self._space = void_pointer(_compiled, space._space)
        self.registered = bool(clib.noise_register(self._space, self._state))
        if self.registered:
            weakref.finalize(self, clib.noise_unregister, self._space, self._state)


@functools.cache
def _compiled_pre_solve() -> Any:
    """The compiled callback as a pointer of pymunk's ``cpCollisionPreSolveFunc`` type."""
    return ffi.cast("cpCollisionPreSolveFunc", _address(_compiled.lib.noise_pre_solve()))


def _install_compiled(sim: Simulation, handlers: list[Any], rng: np.random.Generator,
                      sd_e: float, sd_dir: float, copy_first_point: bool) -> bool:
    """Installs the compiled callback; ``False`` if the registry of spaces is full."""
    state = _CompiledNoise(sim.space, rng, sd_e, sd_dir, copy_first_point)
    if not state.registered:
        return False
    pre_solve = _compiled_pre_solve()

    def noisify(arb: pm.Arbiter, space: pm.Space, data: Any) -> bool:
        """The compiled callback, for code that calls ``handler.pre_solve`` itself."""
        return bool(pre_solve(arb._arbiter, space._space, ffi.NULL))

    for handler in handlers:
        handler.pre_solve = noisify
        handler._noise_state = state  # kept alive with the space
        handler._handler.preSolveFunc = pre_solve
    return True
