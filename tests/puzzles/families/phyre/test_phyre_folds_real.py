"""The stored folds are the real package's: ``phyre.get_fold(setup, seed)`` for both BALL
setups and seeds 0-9, compared list for list where a PHYRE interpreter is set up
(``PIK_PHYRE_PYTHON``); skipped elsewhere."""

from __future__ import annotations

import json
import os
import subprocess

import pytest

from puzzles.families.phyre import tasks
from puzzles.families.phyre.bridge import ENV_VAR

PYTHON = os.environ.get(ENV_VAR)
pytestmark = pytest.mark.skipif(not PYTHON, reason=f"${ENV_VAR} is not set: no real PHYRE here")

SCRIPT = """
import json, phyre
out = {}
for setup in ("ball_cross_template", "ball_within_template"):
    out[setup] = {str(k): dict(zip(("train", "dev", "test"), map(list, phyre.get_fold(setup, k))))
                  for k in range(10)}
print(json.dumps(out))
"""


def test_stored_folds_equal_the_real_packages():
    run = subprocess.run([PYTHON, "-c", SCRIPT], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-500:]
    real = json.loads(run.stdout)
    for short, setup in tasks.SETUPS.items():
        for seed in range(10):
            assert tasks.fold(short, seed) == real[setup][str(seed)], (setup, seed)
