r"""How far does this machine disagree with an archive made elsewhere?

Replays seeds of an archived label (``docs/results/vt-<label>.jsonl.gz``) like
``benchmarks/reproduce_archives.py``, but keeps each new episode to say *where* and *how much*
it parts from the archive: the first attempt whose action, success or score differs, the
largest difference of the action's coordinates there (or the two tools), the attempt each run
solved at, and AUCCESS of the archived and the replayed episodes. Prints this machine's
:func:`~pik_kernel.bench.runner.platform_signature` and the environment variables that choose
floating-point code paths, so probes are run by prefixing them:

    nice -n 10 .venv/bin/python -m benchmarks.reproducibility --label causal-pik --seeds 0
    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python -m benchmarks.reproducibility --seeds 0
    ATEN_CPU_CAPABILITY=default nice -n 10 .venv/bin/python -m benchmarks.reproducibility
    nice -n 10 .venv/bin/python -m benchmarks.reproducibility --torch-threads 2
    MKL_CBWR=AUTO .venv/bin/python -m benchmarks.reproducibility --ops  # digests of kernels

Exits 0 whatever it finds: differences are the measurement here, not a failure.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pik_kernel.bench.manifest import RESULTS_DIR as ARCHIVE

# Environment variables that choose a numeric library's code path or thread count.
PATH_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_CBWR",
                  "ATEN_CPU_CAPABILITY", "NPY_DISABLE_CPU_FEATURES", "GLIBC_TUNABLES")


@dataclass(frozen=True)
class Divergence:
    r"""One archived episode against its replay: where they first part, and by how much."""

    puzzle: str
    seed: int
    first: int | None  # 1-based attempt that first differs; None: identical
    what: str  # the difference at ``first`` (empty if identical)
    archived_solved_at: int | None
    replayed_solved_at: int | None
    n_archived: int
    n_replayed: int

    @property
    def identical(self) -> bool:
        return self.first is None and self.n_archived == self.n_replayed


def action_difference(old: Mapping[str, Any], new: Mapping[str, Any]) -> str:
    r"""How two actions differ: the tools if they differ, else the largest coordinate change.

    Args:
        old, new: actions as :func:`~pik_kernel.bench.store.attempt_action` gives them.

    Returns:
        ``"tool obj1 -> obj2"``, ``"max |dx| = 3.2e-14"`` or ``"same action"``.
    """
    if old.get("tool") != new.get("tool"):
        return f"tool {old.get('tool')} -> {new.get('tool')}"
    numeric = [k for k in old if isinstance(old[k], (int, float)) and k in new]
    delta = max((abs(float(old[k]) - float(new[k])) for k in numeric), default=0.0)
    return f"max |d{'|,|d'.join(numeric)}| = {delta:.3g}" if delta else "same action"


def first_divergence(archived: Sequence[Mapping[str, Any]],
                     replayed: Sequence[Mapping[str, Any]]) -> tuple[int | None, str]:
    r"""The first attempt (1-based) whose action, success or score differs, and how.

    Returns:
        ``(None, "")`` if every common attempt agrees (a different count is not looked at).
    """
    from pik_kernel.bench.store import attempt_action

    for i, (a, b) in enumerate(zip(archived, replayed), 1):
        old, new = attempt_action(a), attempt_action(b)
        if old != new:
            return i, action_difference(old, new)
        if bool(a["solved"]) != bool(b["solved"]) or float(a["score"]) != float(b["score"]):
            return i, f"same action, score {a['score']!r} -> {b['score']!r}"
    return None, ""


def _solved_at(attempts: Sequence[Mapping[str, Any]]) -> int | None:
    return next((i for i, a in enumerate(attempts, 1) if a["solved"]), None)


def replay_episode(record: Mapping[str, Any], torch_threads: int | None = None) -> Divergence:
    r"""Run an archived record's agent, level and seed again, as
    :func:`pik_kernel.bench.reproduce.replay` does, and say where the attempts part.

    Args:
        record: an archived results record.
        torch_threads: if given, the agent's ``gp.torch_threads`` for the replay (a probe of
            torch's intra-op threads; agents without a GP ignore it).
    """
    from pik_kernel.bench.reproduce import rebuild  # the replay's own rule

    agent, puzzle = rebuild(record)
    config = getattr(agent, "config", None)
    if torch_threads is not None and hasattr(config, "gp"):
        agent.config = dataclasses.replace(
            config, gp=dataclasses.replace(config.gp, torch_threads=torch_threads))
    new = agent.solve(puzzle, record["max_attempts"], record["seed"]).to_dict()["attempts"]
    old = record["attempts"]
    first, what = first_divergence(old, new)
    return Divergence(str(record["puzzle"]), int(record["seed"]), first, what,
                      _solved_at(old), _solved_at(new), len(old), len(new))


def _auccess(solved_at: Sequence[int | None], max_attempts: int) -> float:
    from pik_kernel.auccess import auccess

    return float(auccess(list(solved_at), max_attempts))


def kernel_digests() -> dict[str, str]:
    r"""Digests of the bits of the torch kernels behind effects and the GP, on fixed inputs.

    Two settings (or machines) whose digests differ round some kernel differently; equal
    digests say nothing of other sizes. One thread, as the agents run.

    Returns:
        ``{"<op> <size>": <10 hex digits>}`` for float32 matrix products (the network) and
        float64 ``cdist``, Cholesky and ``cholesky_solve`` (the GP) of 5 to 200 rows.
    """
    import hashlib

    import torch

    def digest(t: torch.Tensor) -> str:
        return hashlib.sha1(t.detach().contiguous().numpy().tobytes()).hexdigest()[:10]

    torch.set_num_threads(1)
    gen = torch.Generator().manual_seed(0)
    out = {}
    for n, k in [(50, 64), (500, 128), (2000, 64)]:
        a, w = torch.randn(n, k, generator=gen), torch.randn(k, k, generator=gen)
        out[f"f32 mm {n}x{k}"] = digest(a @ w)
    for n in [5, 20, 60, 200]:
        x = torch.randn(n, 3, dtype=torch.float64, generator=gen)
        gram = torch.exp(-torch.cdist(x, x) ** 2) + 1e-3 * torch.eye(n, dtype=torch.float64)
        chol = torch.linalg.cholesky(gram)
        rhs = torch.randn(n, 1, dtype=torch.float64, generator=gen)
        out.update({f"f64 cdist {n}": digest(torch.cdist(x, x)),
                    f"f64 cholesky {n}": digest(chol),
                    f"f64 cholesky_solve {n}": digest(torch.cholesky_solve(rhs, chol))})
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--label", default="causal-pik")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0])
    parser.add_argument("--levels", nargs="+", default=None, help="default: every archived level")
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--torch-threads", type=int, default=None,
                        help="override the agents' gp.torch_threads (default: the archive's)")
    parser.add_argument("--json", type=Path, default=None, help="also write the rows here")
    parser.add_argument("--ops", action="store_true",
                        help="print digests of the torch kernels' bits instead of replaying")
    args = parser.parse_args(argv)
    if args.ops:
        print("environment:", {k: os.environ.get(k) for k in PATH_VARIABLES if k in os.environ})
        for name, value in kernel_digests().items():
            print(f"{name:24s} {value}")
        return 0

    from joblib import Parallel, delayed

    from pik_kernel.bench import read_results
    from pik_kernel.bench.reproduce import select
    from pik_kernel.bench.runner import platform_signature

    path = ARCHIVE / f"vt-{args.label}.jsonl.gz"
    if not path.exists():
        parser.error(f"no archive {path} (labels are the vt-<label>.jsonl.gz files there)")
    records = select(read_results(path), args.seeds, args.levels)
    if not records:
        where = args.levels or "any level"
        parser.error(f"{path.name} has no record of seeds {args.seeds} on {where}")
    print("platform:", json.dumps(platform_signature(), sort_keys=True))
    print("environment:", {k: os.environ.get(k) for k in PATH_VARIABLES if k in os.environ})
    rows = Parallel(n_jobs=args.jobs)(delayed(replay_episode)(r, args.torch_threads)
                                      for r in records)

    print(f"\n{'level':14s} {'seed':>4s} {'first diff':>10s} {'solved at':>12s}  difference")
    for d in rows:
        solved = f"{d.archived_solved_at or '-'} -> {d.replayed_solved_at or '-'}"
        first = "-" if d.identical else str(d.first or f"n={d.n_replayed}")
        print(f"{d.puzzle:14s} {d.seed:4d} {first:>10s} {solved:>12s}  {d.what}")
    max_attempts = int(records[0]["max_attempts"])
    for seed in args.seeds:
        mine = [d for d in rows if d.seed == seed]
        if not mine:
            continue
        old = _auccess([d.archived_solved_at for d in mine], max_attempts)
        new = _auccess([d.replayed_solved_at for d in mine], max_attempts)
        print(f"seed {seed}: {sum(d.identical for d in mine)} of {len(mine)} episodes identical;"
              f" AUCCESS archived {old:.1f}, replayed {new:.1f}")
    if args.json:
        args.json.write_text(json.dumps([dataclasses.asdict(d) for d in rows], indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
