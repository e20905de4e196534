"""PHYRE's fold networks out of the box: which fold's network a task uses, and the
benchmark's per-fold runs."""

from __future__ import annotations

import pytest

from pik_kernel.bench.phyre import (
    PhyreProtocol,
    attempt_caps,
    fold_cells,
    fold_network_runs,
    uses_fold_networks,
)
from pik_kernel.dynamics.weights import WeightsError, load_network, shipped_names, weights_for
from pik_kernel.effects.network import NetworkEffects
from puzzles.families import get_family
from puzzles.families.phyre import tasks


def test_folds_of_names_the_folds_that_hold_a_task_out():
    assert tasks.folds_of("00007:008") == [7, 9]
    for k in tasks.folds_of("00007:008"):
        assert "00007:008" in tasks.fold("cross", k)["test"]
        assert "00007:008" not in tasks.fold("cross", k)["train"]
    with pytest.raises(ValueError, match="no PHYRE task '99999:000'"):
        tasks.folds_of("99999:000")


def test_a_task_uses_a_network_that_never_saw_its_template():
    phyre = get_family("phyre")
    task = phyre.load_puzzle("00007:008")
    assert weights_for(task) == "phyre-cross-7"
    assert weights_for(task, fold=9) == "phyre-cross-9"
    assert weights_for(get_family("vt").load_puzzle("Basic")) == "vt"
    with pytest.raises(ValueError, match=r"not a test task of cross-template fold 0.*\[7, 9\]"):
        weights_for(task, fold=0)
    with pytest.raises(ValueError, match="has no folds"):
        get_family("vt").model_split("Basic", fold=1)
    with pytest.raises(ValueError, match="unknown PHYRE fold 'diagonal:1'"):
        phyre.model_split("00007:008", "diagonal:1")


def test_pretrained_loads_the_fold_network_and_the_default_one():
    task = get_family("phyre").load_puzzle("00007:008")
    by_fold = NetworkEffects.pretrained("phyre", task, fold=9)
    default = NetworkEffects(task)
    assert by_fold.params.counterfactual and default.params.counterfactual
    nine, _ = load_network("phyre-cross-9")
    assert all((a == b).all() for a, b in zip(by_fold.network.parameters(), nine.parameters()))


def test_a_missing_network_names_the_shipped_ones():
    with pytest.raises(WeightsError, match="'phyre' has one network per fold: .*phyre-cross-9"):
        load_network("phyre")
    with pytest.raises(WeightsError, match="the shipped ones are .*'vt'"):
        load_network("ramp")
    assert {"vt", *(f"phyre-cross-{k}" for k in range(10))} <= set(shipped_names())


def test_the_benchmark_runs_each_fold_with_its_network():
    assert uses_fold_networks("causal-pik", None)
    assert not uses_fold_networks("causal-pik-oracle", None)
    assert not uses_fold_networks("causal-pik", {"effects": {"options": {"weights": "vt"}}})
    protocol = PhyreProtocol("cross", (0, 7), 1)
    runs = fold_network_runs(protocol, {"effects": {"params": {"horizon": 3.0}}}, "me")
    assert [label for _, _, label in runs] == ["me-fold0-net", "me-fold7-net"]
    assert runs[1][0] == protocol.fold_tasks(7)
    assert runs[1][1]["effects"] == {"params": {"horizon": 3.0},
                                     "options": {"weights": "phyre-cross-7"}}
    with pytest.raises(ValueError, match="no shipped network for within-template fold 0"):
        fold_network_runs(PhyreProtocol("within", (0,), 1), None, "me")


def test_the_table_is_headed_by_the_attempts_run():
    records = [{"agent": "random", "puzzle": t, "seed": 0, "max_attempts": 3,
                "attempts_to_solve": None, "solved": False, "attempts": []}
               for t in PhyreProtocol("cross", (0,), 1).fold_tasks(0)]
    assert attempt_caps(records) == (3,)
    head, rows = fold_cells(records, PhyreProtocol("cross", (0,), 1))
    assert head[-1] == "K=3: mean ± std" and rows[0][-1] == "0.0 ± 0.0"
    assert attempt_caps([{"max_attempts": 100}]) == (100, 10)
