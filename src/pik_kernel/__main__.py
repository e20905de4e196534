r"""``python -m pik_kernel``: the ``pik-bench`` command (:mod:`pik_kernel.bench.cli`)."""

from pik_kernel.bench.cli import app

app(prog_name="pik-bench")
