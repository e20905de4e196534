r"""Seconds per decision of BoTorch's optimisers with the network kernel, side by side.

A user's loop on one level: ``--observations`` legal Sobol actions are simulated, their real
effects override the network's (as the agents record executed actions), a ``SingleTaskGP``
with ``ScaleKernel(PhysicsInformedKernel(CachedEffects(NetworkEffects)))`` is fitted, and one
UCB decision (q=1) is made by each of

* ``optimize_acqf``: :func:`~pik_kernel.acquisition.optimize_continuous` with
  ``mixed=False`` (BoTorch's ``optimize_acqf`` with the documented defaults);
* ``optimize_acqf_mixed``: ``optimize_continuous`` (BoTorch's ``optimize_acqf_mixed`` over the
  tools with the same defaults);
* ``optimize_acqf_discrete``: over ``--candidates`` legal Sobol candidates;
* with ``--reported``, also ``optimize_acqf`` as the old docs called it (4 restarts, 64 raw
  samples, BoTorch's retries) and on the process's torch threads.

Each of ``--decisions`` decisions uses its own observations (Sobol seed 0, 1, ...). The table
gives the median and the largest wall-clock seconds per decision, the CPU seconds, the
network's calls and rows, the L-BFGS-B restarts whose line search stopped (``ABNORMAL``: at a
jump of the piecewise-smooth effects; such warnings are counted here, never retried), the mean
acquisition value of the decoded choice, and the split of the median decision's time: the
network's forward pass, the rest of the effects (graphs, effects from tracks, cache keys),
the rest of the GP posterior (kernel arithmetic, linear algebra), the backward pass (autograd
through all of them), and the rest (BoTorch, scipy).

Usage::

    python -m benchmarks.acquisition_speed                  # Catapult, 10 observations
    python -m benchmarks.acquisition_speed --level Basic --decisions 5 --reported
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import torch
from botorch.acquisition import UpperConfidenceBound
from botorch.exceptions.warnings import OptimizationWarning
from botorch.fit import fit_gpytorch_mll
from botorch.generation.gen import gen_candidates_scipy
from botorch.models import SingleTaskGP
from botorch.optim import optimize_acqf, optimize_acqf_discrete
from gpytorch.kernels import ScaleKernel
from gpytorch.mlls import ExactMarginalLogLikelihood
from torch import Tensor

from pik_kernel.acquisition import (
    NUM_RESTARTS,
    OPTIONS,
    RAW_SAMPLES,
    optimize_continuous,
    torch_threads,
)
from pik_kernel.action_space import TensorActionSpace
from pik_kernel.effects import CachedEffects, NetworkEffects
from pik_kernel.gp import quiet
from pik_kernel.kernels import PhysicsInformedKernel
from puzzles.families import get_family
from puzzles.score import score

PARTS = ("network", "effects", "posterior", "backward", "rest")


@dataclass
class Clock:
    r"""Seconds spent inside the wrapped calls, and the network's calls."""

    seconds: dict[str, float] = field(default_factory=lambda: dict.fromkeys(PARTS[:4], 0.0))
    calls: int = 0

    def wrap(self, part: str, fn: Callable[..., Any], count: bool = False) -> Callable:
        def timed(*args: Any, **kwargs: Any) -> Any:
            start = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.seconds[part] += time.perf_counter() - start
                self.calls += count
        return timed


@dataclass
class Decision:
    seconds: float
    cpu: float
    calls: int
    rows: int
    stopped: int
    restarts: int
    value: float
    split: dict[str, float]


class Loop:
    r"""One level's fitted GP after ``n`` observations, instrumented for timing."""

    def __init__(self, family: str, level: str, n: int, seed: int) -> None:
        self.puzzle = get_family(family).load_puzzle(level)
        self.space = TensorActionSpace(self.puzzle)
        self.network = NetworkEffects(self.puzzle)
        self.effects = CachedEffects(self.network)
        actions, X = self.space.sobol_candidates(n, seed=seed)
        values = []
        for action, x in zip(actions, X):
            rollout = self.puzzle.run(action)
            values.append(score(self.puzzle, rollout))
            self.effects.override(x, self.network.effects_of_rollout(rollout))
        Y = torch.tensor(values, dtype=torch.float64).unsqueeze(-1)
        self.gp = SingleTaskGP(X, Y, covar_module=ScaleKernel(PhysicsInformedKernel(self.effects)))
        with quiet():
            fit_gpytorch_mll(ExactMarginalLogLikelihood(self.gp.likelihood, self.gp))
        self.acq = UpperConfidenceBound(self.gp, beta=2.0)

    def decide(self, optimise: Callable[[Loop, Callable], Tensor]) -> Decision:
        clock = Clock()
        # Instance attributes shadow the methods for this decision only.
        timed = [(self.gp, "posterior", "posterior"), (self.effects, "forward", "effects"),
                 (self.network.network, "forward", "network")]
        for obj, method, part in timed:
            setattr(obj, method, clock.wrap(part, getattr(obj, method), count=part == "network"))
        grad, torch.autograd.grad = torch.autograd.grad, clock.wrap("backward", torch.autograd.grad)
        stopped, restarts = [0], [0]

        def gen(initial_conditions: Tensor, *args: Any, **kwargs: Any):
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", OptimizationWarning)
                out = gen_candidates_scipy(initial_conditions, *args, **kwargs)
            stopped[0] += sum(issubclass(w.category, OptimizationWarning) for w in caught)
            restarts[0] += initial_conditions.shape[0]
            for w in caught:  # anything else is the caller's to see
                if not issubclass(w.category, OptimizationWarning):
                    warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
            return out

        rows = self.network.predictions
        try:
            cpu, start = time.process_time(), time.perf_counter()
            x = optimise(self, gen)
            seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
        finally:
            torch.autograd.grad = grad
            for obj, method, _ in timed:
                del obj.__dict__[method]
        with torch.no_grad(), quiet():
            value = float(self.acq(self.space.encode(self.space.decode(x)).unsqueeze(1)))
        s = clock.seconds
        split = {"network": s["network"], "effects": s["effects"] - s["network"],
                 "posterior": s["posterior"] - s["effects"], "backward": s["backward"],
                 "rest": seconds - s["posterior"] - s["backward"]}
        return Decision(seconds, cpu, clock.calls, self.network.predictions - rows, stopped[0],
                        restarts[0], value, split)


def _continuous(mixed: bool, settings: dict[str, Any]) -> Callable[[Loop, Callable], Tensor]:
    def run(loop: Loop, gen: Callable) -> Tensor:
        return optimize_continuous(loop.acq, loop.space, mixed=mixed, gen_candidates=gen,
                                   threads=None, **settings)[0]
    return run


def _reported(loop: Loop, gen: Callable) -> Tensor:
    return optimize_acqf(loop.acq, bounds=loop.space.bounds(), q=1, num_restarts=4,
                         raw_samples=64, gen_candidates=gen)[0]


def _discrete(n: int) -> Callable[[Loop, Callable], Tensor]:
    def run(loop: Loop, gen: Callable) -> Tensor:
        choices = loop.space.sobol_candidates(n, seed=10_000)[1]
        return optimize_acqf_discrete(loop.acq, q=1, choices=choices)[0]
    return run


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--family", default="vt")
    parser.add_argument("--level", default="Catapult")
    parser.add_argument("--observations", type=int, default=10)
    parser.add_argument("--decisions", type=int, default=3)
    parser.add_argument("--candidates", type=int, default=500)
    parser.add_argument("--threads", type=int, default=1,
                        help="torch threads for every row but --reported's (default 1)")
    parser.add_argument("--reported", action="store_true",
                        help="also optimize_acqf as the old docs called it")
    parser.add_argument("--num-restarts", type=int, default=NUM_RESTARTS)
    parser.add_argument("--raw-samples", type=int, default=RAW_SAMPLES)
    parser.add_argument("--options", type=json.loads, default=OPTIONS,
                        help=f"candidate-generation options as JSON (default {OPTIONS})")
    args = parser.parse_args(argv)
    default_threads = torch.get_num_threads()
    settings = dict(num_restarts=args.num_restarts, raw_samples=args.raw_samples,
                    options=args.options)
    methods: dict[str, tuple[Callable, int | None]] = {
        "optimize_acqf": (_continuous(False, settings), args.threads),
        "optimize_acqf_mixed": (_continuous(True, settings), args.threads),
        "optimize_acqf_discrete": (_discrete(args.candidates), args.threads),
    }
    if args.reported:
        methods["optimize_acqf (4, 64, retries)"] = (_reported, None)
    results: dict[str, list[Decision]] = {name: [] for name in methods}
    for seed in range(args.decisions):
        loop = Loop(args.family, args.level, args.observations, seed)
        for name, (optimise, threads) in methods.items():
            torch.manual_seed(seed)
            with torch_threads(threads):
                results[name].append(loop.decide(optimise))
    print(f"{args.family} {args.level}, {args.observations} observations, "
          f"{args.decisions} decisions, UCB(beta=2), q=1; num_restarts={args.num_restarts}, "
          f"raw_samples={args.raw_samples}, options={args.options}; torch threads {args.threads} "
          f"(process default {default_threads}), load average {os.getloadavg()[0]:.1f}\n")
    print("| method | s / decision (median) | max | CPU s | network calls | rows | "
          "line searches stopped | UCB | " + " | ".join(PARTS) + " |")
    print("|---|" + "---:|" * (8 + len(PARTS)))
    for name, ds in results.items():
        med = sorted(ds, key=lambda d: d.seconds)[len(ds) // 2]
        split = " | ".join(f"{100 * med.split[p] / med.seconds:.0f}%" for p in PARTS)
        stopped = f"{sum(d.stopped for d in ds)}/{sum(d.restarts for d in ds)}" \
            if any(d.restarts for d in ds) else "-"
        print(f"| {name} | {med.seconds:.2f} | {max(d.seconds for d in ds):.2f} | "
              f"{statistics.median(d.cpu for d in ds):.2f} | "
              f"{statistics.median(d.calls for d in ds):.0f} | "
              f"{statistics.median(d.rows for d in ds):.0f} | {stopped} | "
              f"{statistics.mean(d.value for d in ds):.4f} | {split} |")


if __name__ == "__main__":
    main()
