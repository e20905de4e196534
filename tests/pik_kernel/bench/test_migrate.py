"""Records written before the configs had one name per knob are read, and replayed, as today's
(``pik_kernel.bench.migrate``)."""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from pik_kernel.bench import RECORD_FORMAT, make_agent, read_results
from pik_kernel.bench.migrate import BO_FLAT, SSUP_FLAT, migrate_config, migrate_record
from pik_kernel.bench.registry import agent_settings
from pik_kernel.bench.reproduce import replay

ARCHIVE = Path(__file__).resolve().parents[3] / "docs" / "results"

# A Causal-PIK record as the runner wrote it in format pik-bench/1 (vt-causal-pik-paper, seed
# 0, Basic): flat settings, options since removed, no effect model named (the simulator's).
OLD_PAPER = {
    "agent": "causal-pik", "puzzle": "Basic", "seed": 0, "max_attempts": 10,
    "attempts": [{"tool": "obj1", "x": 81.5, "y": 345.25, "solved": True, "score": 1.0,
                  "decision_time": 2.5}],
    "notes": [], "solved": True, "attempts_to_solve": 1, "label": "causal-pik-paper",
    "agent_key": "causal-pik-paper", "config": {}, "wall_time": 3.0,
    "finished_at": "2025-01-01T00:00:00+00:00", "host": "h", "format": "pik-bench/1",
    "settings": {
        "beta": 2.0, "effect_jobs": 1,
        "effect_noise": {"collision_direction": 0.0, "collision_elasticity": 0.0,
                         "density": 0.1, "elasticity": 0.1, "friction": 0.1, "gravity": 0.1,
                         "position_moving": 5.0, "position_static": 5.0},
        "effect_params": {"horizon": 4.0, "min_change": 10.0, "scale": 100.0,
                          "threshold": 100.0, "use_box_centres": True, "window": 2.0},
        "jitter": 0.001, "kernel_variant": "psd", "mental_samples": 3,
        "noise": {"collision_direction": 0.2, "collision_elasticity": 0.2, "density": 0.1,
                  "elasticity": 0.1, "friction": 0.1, "gravity": 0.1,
                  "position_moving": 5.0, "position_static": 5.0},
        "num_candidates": 500, "num_prior": 9, "num_top": 5,
        "prior": {"max_tries": 200, "mode": "gaussian", "sigma": 50.0}, "prior_samples": 1,
        "refresh_candidates": False, "robust_min_noise": 0.01, "torch_threads": 1,
        "warm_start": True}}

# An SSUP record of format pik-bench/2: sections, with the names SSUP had for shared knobs.
OLD_SSUP_SETTINGS = {
    "deliberation": {"action_threshold": 0.6, "first_action_threshold": None,
                     "first_max_sims": 273, "max_sims_per_attempt": 20, "n_sims": 4,
                     "reward": "score"},
    "mental": {"counterfactual": False, "scene_pool": 12},
    "policy": {"other_tools": False},
    "sampling": {"n_init_per_category": 3, "prior_reach": None, "prior_mode": "band"}}


def test_a_first_format_record_gets_todays_sections_and_names():
    new = migrate_record(OLD_PAPER)
    assert new["format"] == RECORD_FORMAT and new["config"] == {}
    s = new["settings"]
    assert s["effects"]["model"] == "simulator"  # the default of pik-bench/1
    assert s["effects"]["params"]["counterfactual"] is False  # absolute effects then
    assert s["candidates"] == {"num_candidates": 500, "num_prior": 9, "prior_samples": 1,
                               "prior": OLD_PAPER["settings"]["prior"], "snap": 0.0,
                               "prior_candidates": 0}  # options born later: their off values
    assert math.isinf(s["deliberation"]["act_threshold"])  # no early stop before it existed
    assert s["mental"]["settle"] is None and s["deliberation"]["first_mental_rounds"] is None
    for gone in ("effect_jobs", "warm_start", "refresh_candidates", "noise", "beta"):
        assert gone not in s
    # every other field as it was
    assert {k: v for k, v in new.items() if k not in ("settings", "format")} == \
        {k: v for k, v in OLD_PAPER.items() if k not in ("settings", "format")}
    assert migrate_record(new) == new  # today's format is left alone


def test_the_old_record_builds_the_agent_that_made_it():
    agent = make_agent("causal-pik-paper", migrate_record(OLD_PAPER)["settings"])
    c = agent.config
    assert c.effects.model == "simulator" and c.candidates.num_candidates == 500
    assert c.candidates.prior_candidates == 0 and not c.deliberation.learn_from_mental
    assert c.mental.noise.position_static == 5.0 and c.mental.settle is None
    # the paper preset with the simulator's effects is what ran
    assert c == make_agent("causal-pik-paper",
                           {"effects": {"model": "simulator",
                                        "params": c.effects.params}}).config


def test_ssup_names_move_to_the_shared_vocabulary():
    s = migrate_config(OLD_SSUP_SETTINGS, "ssup")
    assert s["deliberation"]["mental_samples"] == 4 and s["deliberation"]["act_threshold"] == 0.6
    assert "first_act_threshold" in s["deliberation"] and "n_sims" not in s["deliberation"]
    assert s["sampling"] == {"num_prior_per_category": 3, "prior_mode": "band"}
    assert "counterfactual" not in s["mental"]  # removed at its off value
    assert make_agent("ssup", s).config == make_agent("ssup").config


def test_a_removed_option_that_was_on_is_kept_and_refused():
    on = migrate_config({"candidates": {"refresh": True}}, "bo")
    assert on == {"candidates": {"refresh": True}}
    with pytest.raises(Exception, match="refresh"):
        make_agent("causal-pik", on)


@given(st.dictionaries(st.sampled_from(sorted(BO_FLAT)), st.integers(0, 3), max_size=6))
def test_flat_names_land_in_their_sections(flat):
    nested = migrate_config(flat, "bo")
    dotted = {f"{s}.{k}" for s, fields in nested.items() for k in fields}
    assert dotted <= set(BO_FLAT.values())
    assert len(dotted) <= len(flat)  # two old names of one knob become one


@given(st.dictionaries(st.sampled_from(sorted(SSUP_FLAT)), st.booleans(), max_size=6))
def test_migrating_twice_changes_nothing(flat):
    once = migrate_config(flat, "ssup")
    assert migrate_config(once, "ssup") == once


def test_read_results_migrates_and_an_old_record_still_replays(tmp_path):
    (record,) = [r for r in read_results(ARCHIVE / "vt-random.jsonl.gz")
                 if r["seed"] == 0 and r["puzzle"] == "Basic"]
    old = {**record, "format": "pik-bench/1"}
    path = tmp_path / "old.jsonl.gz"
    path.write_bytes(gzip.compress((json.dumps(old) + "\n").encode()))
    (read,) = read_results(path)
    assert read["format"] == RECORD_FORMAT and read["attempts"] == record["attempts"]
    assert replay(old).identical
    assert agent_settings(make_agent("random")) is None
