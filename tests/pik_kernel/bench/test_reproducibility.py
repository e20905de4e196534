"""Same machine, same seed, same episode: in one process, across processes, whatever torch's
thread setting. (Across machines episodes may part; docs/results-history.md, "Reproducibility across
machines", and ``benchmarks/reproducibility.py`` measure by how much.)"""

import json
import os
import subprocess
import sys

import pytest
import torch

from pik_kernel.bench.levels import load_puzzle
from pik_kernel.bench.registry import make_agent

# Unsolved within these attempts by this seed (so every attempt runs), and cheap.
LEVEL, SEED, ATTEMPTS = "Bridge", 29, 3

_EPISODE_SCRIPT = """
import json, sys
from pik_kernel.bench.levels import load_puzzle
from pik_kernel.bench.registry import make_agent
level, seed, attempts = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
episode = make_agent("causal-pik").solve(load_puzzle(level), attempts, seed)
print(json.dumps(episode.to_dict()["attempts"]))
"""


def _decisions(attempts):
    r"""What must repeat of an episode: every attempt's action, success and exact score."""
    return [(a["action"], a["solved"], a["score"]) for a in attempts]


def _episode(seed=SEED):
    episode = make_agent("causal-pik").solve(load_puzzle(LEVEL), ATTEMPTS, seed)
    return _decisions(episode.to_dict()["attempts"])


@pytest.fixture(scope="module")
def first_run():
    return _episode()


def test_first_run_makes_every_attempt(first_run):
    assert len(first_run) == ATTEMPTS and not any(solved for _, solved, _ in first_run)


def test_same_seed_same_attempts_in_one_process(first_run):
    assert _episode() == first_run


def test_another_seed_other_attempts(first_run):
    assert _episode(SEED + 1) != first_run


def test_the_callers_torch_threads_change_nothing(first_run):
    before = torch.get_num_threads()
    try:
        torch.set_num_threads(2 if before == 1 else 1)
        assert _episode() == first_run
    finally:
        torch.set_num_threads(before)
    assert torch.get_num_threads() == before


def test_same_seed_same_attempts_in_a_fresh_process(first_run):
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    out = subprocess.run([sys.executable, "-c", _EPISODE_SCRIPT, LEVEL, str(SEED),
                          str(ATTEMPTS)], capture_output=True, text=True, check=True, env=env,
                         timeout=300)
    # JSON keeps floats' shortest round-trip repr: equality here is bit for bit.
    assert _decisions(json.loads(out.stdout.strip().splitlines()[-1])) == first_run
