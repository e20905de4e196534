"""Causal-PIK: a physics-informed GP kernel comparing actions by their predicted causal effects.

Names are imported on first use, so that tools which need only part of the package (the
benchmark runner's worker processes, the command line) do not pay for importing torch.
"""

import warnings as _warnings
from importlib import import_module
from importlib import metadata as _metadata

# Known noise of a dependency, silenced before anything here imports it (this module runs first
# in every process that uses the package, joblib's and Ray's workers included): importing
# gpytorch imports linear_operator, whose @torch.jit.script functions make recent torch warn
# that torch.jit.script is deprecated (a DeprecationWarning, in later releases a FutureWarning,
# which Python shows by default). Only that message, of those categories, raised in torch.jit,
# is ignored.
_TORCH_JIT_SCRIPT = r"`torch\.jit\.script` is (deprecated|not supported)"
for _category in (DeprecationWarning, FutureWarning):
    _warnings.filterwarnings("ignore", message=_TORCH_JIT_SCRIPT, category=_category,
                             module=r"torch\.jit(\.|$)")
del _category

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
