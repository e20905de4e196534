"""The dynamics pipeline on PHYRE: the solving mix, 0.1 s steps of the 1/60 s clock, the disc
as the placed body, per-fold weights by name, and the shipped fold-0 network."""

import json

import numpy as np
import pytest
import torch

from pik_kernel.action_space import TensorActionSpace
from pik_kernel.dynamics.data import NONE, DataConfig, _stamp, generate, load_puzzle_data
from pik_kernel.dynamics.network import NetworkConfig
from pik_kernel.dynamics.scene import puzzle_scene, tool_shape
from pik_kernel.dynamics.train import (
    TrainConfig,
    family_data,
    load_training_set,
    per_template,
    train,
)
from pik_kernel.dynamics.weights import (
    load_network,
    reproduce,
    sha256,
    shipped_path,
    weights_name,
)
from pik_kernel.effects.network import NetworkEffects
from puzzles.families import get_family

FAMILY = get_family("phyre")
TASK = "00002:007"  # a training task of cross-template fold 0 whose solutions are common
TINY = DataConfig(actions=20, stride=6, solve_share=0.3, solve_tries=10, seed=1)
SMALL = NetworkConfig(hidden=16, rounds=1, k_static=4, steps=60)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    cache = tmp_path_factory.mktemp("phyre-dyn")
    generate("phyre", [TASK], cache, TINY, n_jobs=1, progress=False)
    return cache


def test_vt_data_stamp_is_unchanged_by_the_new_settings():
    # VT's cached files stay valid: the fields added for PHYRE are not stamped at defaults.
    stamp = json.loads(_stamp(DataConfig()))
    assert not {"stride", "solve_share", "solve_tries", "solve_spread"} & set(stamp)
    assert json.loads(_stamp(family_data("phyre")))["stride"] == 6


def test_phyre_data_has_the_solving_mix_on_a_0_1_s_grid(tiny):
    assert TASK in FAMILY.puzzle_names("cross:0:train")
    d = load_puzzle_data(tiny / f"{TASK}.npz", TINY)
    puzzle = FAMILY.load_puzzle(TASK)
    D = len(puzzle.dynamic_objects())
    assert d.centres.shape == (20, 61, D + 1, 2)  # 6 s at 0.1 s: every 6th 1/60 s step
    np.testing.assert_allclose(np.diff(d.times), 0.1, atol=1e-9)
    assert (d.kind == NONE).sum() == 2 and (d.category[d.kind == NONE] == -1).all()
    assert 1 <= d.solved.sum() <= 6 and not d.solved[d.kind == NONE].any()
    # A stored row is the first 6 s of the real run, and its solved flag is the run's.
    space = puzzle.action_space
    i = int(np.flatnonzero(d.solved)[0])
    action = space.join(int(d.category[i]), d.values[i])
    run = puzzle.run(action)
    assert run.solved
    c = (run.boxes[..., :2] + run.boxes[..., 2:]) / 2
    idx = np.minimum(np.arange(61) * 6, len(run.times) - 1)
    np.testing.assert_allclose(d.centres[i], c[idx], atol=1e-3)


def test_one_epoch_on_one_task_and_effects_at_the_weights_step(tiny, tmp_path):
    ts = load_training_set("phyre", [TASK], tiny, TINY)
    summary = train(ts, ts, tmp_path, SMALL, TrainConfig(epochs=1, batch_size=8, threads=1),
                    meta={"family": "phyre", "step": 0.1}, progress=False)
    assert summary["validation"]["error_px"] > 0
    net, info = load_network(tmp_path / "weights.pt")
    assert net.step_seconds == pytest.approx(0.1)
    puzzle = FAMILY.load_puzzle(TASK)
    model = NetworkEffects(puzzle, network=net)
    assert model.step == pytest.approx(0.1)
    _, X = TensorActionSpace(puzzle).sobol_candidates(16, seed=0)
    e = model(X)
    assert e.shape == (len(X), len(puzzle.dynamic_objects()), 2) and torch.isfinite(e).all()


def test_the_placed_ball_is_a_disc_of_its_radius():
    puzzle = FAMILY.load_puzzle(TASK)
    p = puzzle.action_space.placement(puzzle.action_space.join(0, [0.5, 0.9, 0.5]))
    s = tool_shape(p.parts, p.radius)
    assert s.pads.tolist() == [p.radius] and s.area == pytest.approx(np.pi * p.radius ** 2)
    assert len(puzzle_scene(puzzle).segments) > 0  # static bars and walls as capsules


def test_per_template_takes_the_first_tasks_and_validates_on_the_next():
    names = [f"{t:05d}:{k:03d}" for t in range(5) for k in range(3)]
    train_names, val = per_template(names, 2)
    assert train_names == [n for n in names if int(n[-3:]) < 2]
    assert val == ["00000:002", "00004:002"]  # the next task of every 4th template


def test_weights_names_and_their_commands():
    assert weights_name("vt") == "vt" and weights_name("vt", "train") == "vt"
    assert weights_name("phyre", "cross:3:train") == "phyre-cross-3"
    assert reproduce("phyre-cross-3") == ("pik-bench train-dynamics --family phyre --split "
                                          "cross:3:train --tasks-per-template 2 --ship")
    assert reproduce("vt") == "pik-bench train-dynamics --family vt --ship"


def test_shipped_fold_0_weights_load_with_their_checksum():
    path = shipped_path("phyre-cross-0")
    expected = path.with_name(path.name + ".sha256").read_text().split()[0]
    assert sha256(path) == expected
    net, info = load_network("phyre-cross-0")
    meta = info["meta"]
    assert meta["family"] == "phyre" and meta["split"] == "cross:0:train"
    assert net.step_seconds == pytest.approx(0.1)
    test_templates = {n.partition(":")[0] for n in FAMILY.puzzle_names("cross:0:test")}
    trained = meta["train_puzzles"] + meta["validation_puzzles"]
    assert not {n.partition(":")[0] for n in trained} & test_templates  # never the test ones
    puzzle = FAMILY.load_puzzle(FAMILY.puzzle_names("cross:0:test")[0])
    model = NetworkEffects.pretrained("phyre-cross-0", puzzle)
    _, X = TensorActionSpace(puzzle).sobol_candidates(32, seed=0)
    assert torch.isfinite(model(X)).all()
