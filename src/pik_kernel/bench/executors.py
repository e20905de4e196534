r"""Executors: run tasks in parallel and yield their results as they finish.

``"joblib"`` runs processes on this machine (``n_jobs=1``: in this process, easiest to debug
and to profile); ``"ray"`` runs Ray tasks on a cluster (or a local Ray). Either yields each
result the moment its task ends, in the order they end.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar

from pik_kernel.bench.errors import BenchmarkError

T = TypeVar("T")
EXECUTORS = ("joblib", "ray")
RAY_MISSING = ("the Ray executor needs Ray, which is not installed: "
               "pip install ray  (or: pip install 'pik-kernel[ray]')")


def check_executor(executor: str, n_jobs: int) -> None:
    r"""Fail early on an unknown executor or a worker count that cannot run.

    Args:
        executor: ``"joblib"`` or ``"ray"``.
        n_jobs: parallel workers (negative: all cores, or no limit for Ray; 0 is refused).

    Raises:
        BenchmarkError: unknown executor, or ``n_jobs == 0``.
    """
    if executor not in EXECUTORS:
        raise BenchmarkError(
            f"unknown executor {executor!r}; executors are: {', '.join(EXECUTORS)}")
    if n_jobs == 0:
        raise BenchmarkError("--jobs (n_jobs) must be a number of workers (1 or more) or negative "
                             "(-1 = all cores), not 0")


def import_ray() -> Any:
    r"""The ``ray`` module.

    Returns:
        ``ray``.

    Raises:
        BenchmarkError: Ray is not installed (the message says how to install it).
    """
    try:
        import ray
    except ImportError as err:
        raise BenchmarkError(RAY_MISSING) from err
    return ray


def joblib_results(fn: Callable[[T], dict], tasks: Sequence[T], n_jobs: int) -> Iterator[dict]:
    r"""``fn(task)`` for every task in joblib worker processes, as they finish.

    Args:
        fn: a module-level function (pickled to the workers).
        tasks: its arguments.
        n_jobs: joblib's ``n_jobs`` (``-1`` = all cores; ``1`` = in this process, in order).

    Returns:
        An iterator of the results, in the order they finish.
    """
    if n_jobs == 1:  # in-process: easiest to debug and to profile
        for t in tasks:
            yield fn(t)
        return
    from joblib import Parallel, delayed

    jobs = (delayed(fn)(t) for t in tasks)
    try:
        parallel = Parallel(n_jobs=n_jobs, batch_size=1, return_as="generator_unordered")
    except ValueError:  # joblib < 1.4
        parallel = Parallel(n_jobs=n_jobs, batch_size=1, return_as="generator")
    yield from parallel(jobs)


def ray_results(fn: Callable[[T], dict], tasks: Sequence[T], n_jobs: int | None,
                address: str | None) -> Iterator[dict]:
    r"""``fn(task)`` for every task as Ray tasks (one CPU each), as they finish.

    Ray is started if it is not: at ``address``, else ``RAY_ADDRESS``, else a running cluster
    (``"auto"``), else a local Ray. Tasks still pending when the iterator is closed are
    cancelled.

    Args:
        fn: the function to run remotely.
        tasks: its arguments.
        n_jobs: the most tasks in flight (``None`` or below 1: no limit).
        address: the Ray cluster address.

    Returns:
        An iterator of the results, in the order they finish.

    Raises:
        BenchmarkError: Ray is not installed.
    """
    ray = import_ray()
    if not ray.is_initialized():
        address = address or os.environ.get("RAY_ADDRESS")
        if address:
            ray.init(address=address)
        else:
            try:
                ray.init(address="auto")  # a running cluster
            except (ConnectionError, RuntimeError):
                ray.init()  # none: a local one
    remote = ray.remote(num_cpus=1)(fn)
    todo = list(tasks)
    limit = len(todo) if n_jobs is None or n_jobs < 1 else n_jobs
    pending: list = []
    try:
        while todo or pending:
            while todo and len(pending) < limit:
                pending.append(remote.remote(todo.pop(0)))
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                yield ray.get(ref)
    finally:
        for ref in pending:
            ray.cancel(ref)


def executor_results(executor: str, fn: Callable[[T], dict], tasks: Sequence[T], n_jobs: int,
                     ray_address: str | None = None) -> Iterator[dict]:
    r"""``fn(task)`` for every task on the named executor, as they finish.

    Args:
        executor: ``"joblib"`` or ``"ray"``.
        fn: a module-level function.
        tasks: its arguments.
        n_jobs: workers (joblib) or the most tasks in flight (Ray).
        ray_address: the Ray cluster address.

    Returns:
        An iterator of the results.
    """
    if executor == "ray":
        return ray_results(fn, tasks, n_jobs, ray_address)
    return joblib_results(fn, tasks, n_jobs)
