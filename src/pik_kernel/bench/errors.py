r"""The benchmark's exception and warning classes."""

from __future__ import annotations


class BenchmarkError(Exception):
    r"""A user error: unknown agent or level, bad config, inconsistent results file."""


class ResultsFileWarning(UserWarning):
    r"""A line of a results file could not be read and was ignored."""
