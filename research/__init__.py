r"""Research probes: one-off measurements behind figures of ``docs/results-history.md`` and the
guide pages, kept to be rerun (``python -m research.NAME`` from the repository's root). Not part
of the product: nothing imports them, no test runs them, and a probe may need updating before
it runs on a later tree (each last ran at commit ``b3da5e5``)."""
