"""Today's agents reproduce archived runs action for action (a subset; the full check is
``benchmarks/reproduce_archives.py``)."""

from pathlib import Path

import pytest

from pik_kernel.bench import read_results
from pik_kernel.bench.reproduce import replay, select

ARCHIVE = Path(__file__).resolve().parents[3] / "docs" / "results"
# Exact replays hold on the machine kind that made the archives; on another one a last-bit
# difference in a float64 function can change a later decision (docs/results-history.md, "Replays
# across machines"). These episodes replay on both kinds this project has run on.
CASES = [("random", 0, "Basic"), ("random", 1, "Towers_A"), ("ssup", 0, "Basic"),
         ("ssup", 1, "Unbox"), ("causal-pik", 0, "Catapult"), ("rbf", 0, "Basic"),
         ("causal-pik-paper", 0, "Gap"), ("causal-pik-oracle", 0, "Catapult")]


@pytest.mark.parametrize(("label", "seed", "level"), CASES)
def test_archived_run_reproduces(label, seed, level):
    (record,) = select(read_results(ARCHIVE / f"vt-{label}.jsonl.gz"), [seed], [level])
    result = replay(record)
    assert result.identical, result.differences


def test_a_changed_record_is_reported():
    (record,) = select(read_results(ARCHIVE / "vt-random.jsonl.gz"), [0], ["Basic"])
    first = dict(record["attempts"][0], score=record["attempts"][0]["score"] + 0.5)
    result = replay({**record, "attempts": [first, *record["attempts"][1:]]})
    assert not result.identical and result.differences[0].startswith("attempt 1:")
