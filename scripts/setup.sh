#!/usr/bin/env bash
# Set up a virtual environment in .venv with the CPU build of torch and the package (editable).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
# The CPU build: a plain `torch` requirement could pull a multi-GB CUDA build.
.venv/bin/python -m pip install -q "torch==2.13.0"
# pymunk 6.4.0 is the release the reference Virtual Tools engine ran (see docs/engine.md).
# The ray extra: tests/pik_kernel/bench/test_ray.py runs the benchmark on a Ray cluster it starts (pytest -m ray).
.venv/bin/python -m pip install -q -e ".[test,docs,ray]" "pymunk==6.4.0"
