r"""``python -m puzzles``: the ``puzzles`` command (:mod:`puzzles.cli`)."""

from puzzles.cli import app

app(prog_name="puzzles")
