r"""The benchmark's exception and warning classes."""

from __future__ import annotations


class BenchmarkError(Exception):
    r"""A user error: unknown agent or level, bad config, inconsistent results file."""


class ResultsFileWarning(UserWarning):
    r"""A line of a results file could not be read and was ignored."""


class BenchmarkInterrupted(KeyboardInterrupt):
    r"""Ctrl-C stopped a benchmark; every run finished before it is saved.

    A :class:`KeyboardInterrupt`, so code that stops on Ctrl-C still does.

    Attributes:
        path: the results file.
        saved: the benchmark's runs in it (those found there at the start and the new ones).
        total: the runs the benchmark asked for.
    """

    def __init__(self, path: object, saved: int, total: int) -> None:
        super().__init__(f"interrupted: {saved} of {total} runs saved in {path}")
        self.path, self.saved, self.total = path, saved, total
