r"""Gates and speed benchmarks of the engine and the agents; run each from the repository root
as ``python -m benchmarks.NAME`` (the table: ``benchmarks/README.md``)."""
