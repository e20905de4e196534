"""Causal-PIK: a physics-informed GP kernel comparing actions by their predicted causal effects.

Names are imported on first use, so that tools which need only part of the package (the
benchmark runner's worker processes, the command line) do not pay for importing torch.
"""

from importlib import import_module
from importlib import metadata as _metadata

try:
    __version__ = _metadata.version("pik-kernel")  # the distribution that ships this package
except _metadata.PackageNotFoundError:  # run from a source tree that was never installed
    __version__ = "0+unknown"

_EXPORTS = {
    "CachedEffects": "pik_kernel.effects.cache",
    "EffectModel": "pik_kernel.effects.protocol",
    "FunctionEffects": "pik_kernel.effects.protocol",
    "LookupEffects": "pik_kernel.effects.protocol",
    "PhysicsInformedKernel": "pik_kernel.kernels",
    "analytic_mll_closure": "pik_kernel.analytic_mll",
    "dense_mll_closure": "pik_kernel.dense_mll",
    "nearest_psd": "pik_kernel.kernels",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'pik_kernel' has no attribute {name!r}")
