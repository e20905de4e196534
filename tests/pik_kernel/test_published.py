r"""The published Virtual Tools runs (pik_kernel.published): the packaged counts against the
published figures and against the backbone's CSVs."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from pik_kernel.published import (
    backbone_first_solves,
    counts_to_attempts,
    reference_attempts,
    reference_auccess,
    reference_counts,
    reference_curves,
    write_reference_solves,
)
from puzzles.families.vt.library import ORIGINAL_LEVELS


def test_packaged_reference_matches_published_figures(reference):
    ref_csv = reference / "vt_auccess_reference.csv"
    with ref_csv.open() as f:
        published = {r["puzzle"]: r for r in csv.DictReader(f)}
    ours = reference_auccess()
    assert set(ours) == {"humans", "ssup", "dqn"}
    for src in ours:
        assert set(ours[src]) == set(ORIGINAL_LEVELS)
        for lvl, v in ours[src].items():
            assert abs(v - float(published[lvl][src])) < 0.006, (src, lvl)
    counts = reference_counts()
    for lvl in ORIGINAL_LEVELS:
        assert sum(counts["ssup"][lvl][0]) + counts["ssup"][lvl][1] == \
            int(published[lvl]["n_ssup_runs"])
        assert sum(counts["humans"][lvl][0]) + counts["humans"][lvl][1] == \
            int(published[lvl]["n_human_participants"])
    assert np.mean(list(ours["humans"].values())) == pytest.approx(54.64, abs=0.01)
    assert np.mean(list(ours["ssup"].values())) == pytest.approx(57.82, abs=0.01)
    curves = reference_curves("humans")
    assert math.isclose(curves["Basic"][0], 47 / 94)


def test_packaged_counts_recomputed_from_backbone_csvs(reference, tmp_path):
    trials = reference / "virtual-tools-backbone" / "virtualtools" / "trials_data"
    if not trials.is_dir():
        pytest.skip("virtual-tools-backbone trials_data not available")
    counts = reference_counts()
    for src in ("humans", "ssup", "dqn"):
        runs = backbone_first_solves(trials, src)
        for lvl, ats in runs.items():
            c, u = counts[src][lvl]
            assert [sum(1 for a in ats if a == k) for k in range(1, 11)] == list(c)
            assert sum(1 for a in ats if a is None) == u
    written = write_reference_solves(trials, tmp_path / "solves.csv")
    assert reference_counts(written) == counts


def test_counts_expand_to_runs_and_unknown_sources_are_named(tmp_path):
    assert counts_to_attempts([2, 0, 1], 2) == [1, 1, 3, None, None]
    runs = reference_attempts("dqn")
    c, u = reference_counts()["dqn"]["Basic"]
    assert len(runs["Basic"]) == sum(c) + u
    with pytest.raises(KeyError, match="no reference source 'people'; sources are"):
        reference_attempts("people")
    with pytest.raises(ValueError, match="unknown source 'people'"):
        backbone_first_solves(tmp_path, "people")
