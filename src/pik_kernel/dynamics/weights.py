r"""The dynamics network's shipped weights, checked against their checksum on load.

A family's weights live inside the package as ``pik_kernel/data/dynamics-<family>.pt`` with the
SHA-256 of the file in ``dynamics-<family>.pt.sha256``. They are made by one command from a
fresh clone (it generates the cached training data first)::

    pik-bench train-dynamics --family vt --ship

(:data:`REPRODUCE`). A family judged per fold has one file per fold, named by
:func:`weights_name` (PHYRE's cross-template fold 0: ``dynamics-phyre-cross-0.pt``, made by
``pik-bench train-dynamics --family phyre --split cross:0:train --ship``, its data limited by
``--tasks-per-template``; :func:`reproduce` gives each file's command). A weights file of
one's own (``weights.pt`` in a training folder) loads the same way by path; its checksum is
checked when a ``.sha256`` file lies beside it.
"""

from __future__ import annotations

import hashlib
from importlib import resources
from pathlib import Path
from typing import Any

import torch

from pik_kernel.dynamics.network import DynamicsNetwork, NetworkConfig
from puzzles.families import DEFAULT_FAMILY, get_family

__all__ = ["REPRODUCE", "WeightsError", "load_network", "reproduce", "shipped_names",
           "shipped_path", "weights_for", "weights_name", "write_checksum"]

REPRODUCE = "pik-bench train-dynamics --family {family} --ship"
"""The command that makes a family's shipped weights."""


def weights_name(family: str, split: str | None = None) -> str:
    r"""The shipped name of the weights trained on ``family``'s training split ``split``:
    the family (``"vt"``) for its default split, else the family and the fold
    (``"phyre"``, ``"cross:0:train"``: ``"phyre-cross-0"``)."""
    if split is None:
        return family
    parts = split.split(":")
    if parts[-1] == "train":
        parts = parts[:-1]
    return "-".join([family, *parts])


def shipped_names() -> list[str]:
    r"""The names of every shipped weights file (``["phyre-cross-0", ..., "vt"]``)."""
    data = Path(str(resources.files("pik_kernel") / "data"))
    return sorted(p.name[len("dynamics-"):-len(".pt")] for p in data.glob("dynamics-*.pt"))


def weights_for(puzzle: Any, fold: int | str | None = None, family: Any = None) -> str:
    r"""The shipped weights name for ``puzzle``: its family's network trained on the split
    the family names for it (:meth:`~puzzles.families.base.Family.model_split`). On Virtual
    Tools that is ``"vt"``; on PHYRE, the network of fold ``fold``, by default of the first
    cross-template fold whose test set holds the task (``"phyre-cross-7"`` for
    ``00007:008``). ``family`` (a name or a family) stands for the puzzle's own.

    A family that ships no network of its own (a user's) gets Virtual Tools' network, the
    one trained on the most varied scenes.

    Raises:
        ValueError: a fold that does not hold the puzzle out, or one given to a family
            without folds.
    """
    fam = get_family(family if family is not None else
                     getattr(puzzle, "family", None) or DEFAULT_FAMILY)
    own = fam.model_family
    name = weights_name(own, fam.model_split(puzzle.name, fold))
    if not any(n == own or n.startswith(f"{own}-") for n in shipped_names()):
        return "vt"
    return name


def reproduce(name: str) -> str:
    r"""The command that makes the shipped weights ``name`` (see :func:`weights_name`)."""
    family, _, fold = name.partition("-")
    if not fold:
        return REPRODUCE.format(family=family)
    setup, _, seed = fold.rpartition("-")
    split = f"{setup}:{seed}:train" if setup else f"{seed}:train"
    per_template = get_family(family).training_tasks_per_template
    extra = f" --tasks-per-template {per_template}" if per_template else ""
    return f"pik-bench train-dynamics --family {family} --split {split}{extra} --ship"


class WeightsError(ValueError):
    """A weights file that is missing, corrupt, or not a dynamics network's."""


def shipped_path(family: str) -> Path:
    r"""Where the package keeps ``family``'s weights (the file may not exist)."""
    return Path(str(resources.files("pik_kernel") / "data" / f"dynamics-{family}.pt"))


def sha256(path: Path) -> str:
    r"""The SHA-256 hex digest of a file."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def write_checksum(path: Path) -> Path:
    r"""Write ``<path>.sha256`` (the digest and the file name) and return its path."""
    out = path.with_name(path.name + ".sha256")
    out.write_text(f"{sha256(path)}  {path.name}\n")
    return out


def _check(path: Path, required: bool) -> None:
    sums = path.with_name(path.name + ".sha256")
    if not sums.exists():
        if required:
            raise WeightsError(f"{sums}: checksum file missing; rebuild the weights with "
                               f"`{reproduce(path.stem.split('-', 1)[-1])}`")
        return
    expected = (sums.read_text().split() or [""])[0]
    actual = sha256(path)
    if actual != expected:
        raise WeightsError(f"{path}: checksum mismatch (file {actual[:12]}..., expected "
                           f"{expected[:12]}...); the file is corrupt or was replaced")


def _missing_hint(name: str) -> str:
    r"""What to use instead of the shipped weights ``name`` that do not exist."""
    per_fold = [n for n in shipped_names() if n.startswith(f"{name}-")]
    if per_fold:
        return (f"; {name!r} has one network per fold: {per_fold} (or "
                f"NetworkEffects.pretrained({name!r}, puzzle, fold=K))")
    return f"; the shipped ones are {shipped_names()}; build these with `{reproduce(name)}`"


def load_network(source: str | Path, dtype: torch.dtype = torch.float32
                 ) -> tuple[DynamicsNetwork, dict[str, Any]]:
    r"""A frozen network from a family's shipped weights or a weights file.

    Args:
        source: a shipped name (``"vt"``, ``"phyre-cross-0"``: see :func:`weights_name`) or
            a path to a ``weights.pt``.
        dtype: the network's floating dtype.

    Returns:
        ``(network, info)``: the network in eval mode with no parameter requiring grad (its
        ``step_seconds``: the seconds between predicted steps its weights record, or ``None``),
        and the file's ``meta`` and ``summary``.

    Raises:
        WeightsError: the file is missing, fails its checksum, or is not a network's weights.
    """
    shipped = not (isinstance(source, Path) or str(source).endswith(".pt"))
    path = shipped_path(str(source)) if shipped else Path(source)
    if not path.is_file():
        hint = _missing_hint(str(source)) if shipped else ""
        raise WeightsError(f"{path}: dynamics weights not found{hint}")
    _check(path, required=shipped)
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
        net = DynamicsNetwork(NetworkConfig(**blob["network"]))
        net.load_state_dict(blob["model"])
    except Exception as err:  # torch raises many kinds for a file that is not ours
        raise WeightsError(f"{path}: not a dynamics network's weights ({err})") from None
    net = net.to(dtype).eval()
    for p in net.parameters():
        p.requires_grad_(False)
    # Seconds between predicted steps, when the data recorded it (None: the clock step).
    net.step_seconds = (blob.get("meta") or {}).get("step")
    return net, {"meta": blob.get("meta", {}), "summary": blob.get("summary", {}),
                 "path": str(path)}
