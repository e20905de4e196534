"""The dynamics network: scenes, data, training that resumes, weights, and NetworkEffects."""

from dataclasses import replace

import numpy as np
import pytest
import torch

from pik_kernel.action_space import TensorActionSpace
from pik_kernel.dynamics.data import DataConfig, generate, load_puzzle_data
from pik_kernel.dynamics.network import DynamicsNetwork, NetworkConfig
from pik_kernel.dynamics.scene import SceneBank, puzzle_scene, tool_shape
from pik_kernel.dynamics.train import TrainConfig, load_training_set, train, validation_split
from pik_kernel.dynamics.weights import WeightsError, load_network, write_checksum
from pik_kernel.effects import EffectParams, effects_from_rollout, effects_from_tracks
from pik_kernel.effects.network import NetworkEffects
from puzzles.families import get_family

load_puzzle = get_family("vt").load_puzzle
SMALL = NetworkConfig(hidden=16, rounds=1, k_static=4, steps=60)
TINY_DATA = DataConfig(actions=20, max_tries=40)


@pytest.fixture(scope="module")
def basic():
    return load_puzzle("Basic")


@pytest.fixture(scope="module")
def tiny_cache(tmp_path_factory):
    names = get_family("vt").puzzle_names("train")[:3]
    cache = tmp_path_factory.mktemp("dyn")
    generate("vt", names, cache, TINY_DATA, n_jobs=1, progress=False)
    return cache, names


def test_tracks_held_at_their_last_state_give_the_rollouts_effects(basic):
    # The network predicts all 61 steps; a simulated run that stops early holds its last state.
    p = basic.with_time_limit(6.0)
    rng = np.random.default_rng(3)
    D = len(p.dynamic_objects())
    for _ in range(10):
        r = p.run(p.action_space.sample_legal(rng))
        b = r.boxes
        c = (b[..., :2] + b[..., 2:]) / 2
        idx = np.minimum(np.arange(61), len(r.times) - 1)
        got = effects_from_tracks(torch.tensor(c[idx][None, :, :D]),
                                  torch.tensor(c[idx][None, :, D]), 0.1, EffectParams())
        assert torch.equal(got[0], effects_from_rollout(r, p.dynamic_objects(), EffectParams()))


def test_scene_reads_the_engine_world(basic):
    s = puzzle_scene(basic)
    assert s.names == basic.dynamic_objects()
    assert s.segments.shape[1] == 5 and len(s.segments) > 0
    bank = SceneBank([s])
    shape = tool_shape(basic.spec.tools[basic.tool_names[0]])
    g = bank.graph(torch.zeros(2, dtype=torch.long), [shape, None], torch.tensor([[300., 400.],
                                                                              [0., 0.]]))
    assert g.mask.tolist() == [[True, True], [True, False]]
    assert torch.allclose(g.centre[0, -1], torch.tensor([300., 400.]) +
                          torch.as_tensor(shape.offset, dtype=torch.float32))


def test_network_is_equivariant_to_the_order_of_objects():
    p = load_puzzle("Towers_A")
    s = puzzle_scene(p)
    perm = np.random.default_rng(0).permutation(len(s.names))
    s2 = s._replace(names=[s.names[i] for i in perm], centre=s.centre[perm],
                    points=[s.points[i] for i in perm], pads=[s.pads[i] for i in perm],
                    props=s.props[perm])
    torch.manual_seed(0)
    net = DynamicsNetwork(SMALL).double().eval()
    shape = tool_shape(p.spec.tools[p.tool_names[1]])
    xy = torch.tensor([[120.0, 500.0]])
    a = net(SceneBank([s], torch.float64).graph(torch.zeros(1, dtype=torch.long), [shape], xy))
    b = net(SceneBank([s2], torch.float64).graph(torch.zeros(1, dtype=torch.long), [shape], xy))
    D = len(s.names)
    torch.testing.assert_close(a[0, :D][perm], b[0, :D])
    torch.testing.assert_close(a[0, -1], b[0, -1])


def test_generated_data_has_the_paper_mix_and_resumes(tiny_cache):
    cache, names = tiny_cache
    d = load_puzzle_data(cache / f"{names[0]}.npz", TINY_DATA)
    assert len(d.category) == TINY_DATA.actions
    assert (d.category == -1).sum() == 2  # 10% no action
    counts = np.bincount(d.category[d.category >= 0])
    assert counts.max() - counts.min() <= 1  # even over the tools
    assert d.hit.mean() >= 0.5
    assert d.centres.shape == (20, 61, len(get_family("vt").load_puzzle(names[0])
                                          .dynamic_objects()) + 1, 2)
    before = {f: f.stat().st_mtime_ns for f in cache.glob("*.npz")}
    generate("vt", names, cache, TINY_DATA, n_jobs=1, progress=False)
    assert {f: f.stat().st_mtime_ns for f in cache.glob("*.npz")} == before
    assert load_puzzle_data(cache / f"{names[0]}.npz", replace(TINY_DATA, seed=1)) is None


def test_validation_split_holds_out_one_variation_per_level():
    names = ["A_A_1", "A_A_2", "B_B_1", "B_B_3", "B_B_2", "C"]
    train_names, val = validation_split(names)
    assert val == ["A_A_2", "B_B_3"] and set(train_names) == {"A_A_1", "B_B_1", "B_B_2", "C"}


def test_killed_training_resumes_to_the_same_weights(tiny_cache, tmp_path):
    cache, names = tiny_cache
    ts = load_training_set("vt", names[:2], cache, TINY_DATA)
    vs = load_training_set("vt", names[2:], cache, TINY_DATA)
    cfg = TrainConfig(epochs=2, batch_size=8, checkpoint_every=2, threads=1)
    train(ts, vs, tmp_path / "a", SMALL, cfg, progress=False)
    assert train(ts, vs, tmp_path / "b", SMALL, cfg, progress=False, stop_after=3) is None
    summary = train(ts, vs, tmp_path / "b", SMALL, cfg, progress=False)
    assert summary["validation"]["error_px"] > 0
    a, _ = load_network(tmp_path / "a" / "weights.pt")
    b, _ = load_network(tmp_path / "b" / "weights.pt")
    for x, y in zip(a.state_dict().values(), b.state_dict().values()):
        torch.testing.assert_close(x, y)
    with pytest.raises(ValueError, match="other settings"):
        train(ts, vs, tmp_path / "b", SMALL, replace(cfg, lr=0.1), progress=False)


@pytest.fixture(scope="module")
def small_weights(tiny_cache, tmp_path_factory):
    cache, names = tiny_cache
    out = tmp_path_factory.mktemp("w")
    train(load_training_set("vt", names[:2], cache, TINY_DATA),
          load_training_set("vt", names[2:], cache, TINY_DATA), out, SMALL,
          TrainConfig(epochs=1, batch_size=16, threads=1), progress=False)
    return out / "weights.pt"


def test_weights_are_checked(small_weights, tmp_path):
    bad = tmp_path / "weights.pt"
    bad.write_bytes(small_weights.read_bytes())
    write_checksum(bad)
    net, info = load_network(bad)
    assert not any(p.requires_grad for p in net.parameters()) and not net.training
    bad.write_bytes(small_weights.read_bytes()[:-10] + b"0123456789")
    with pytest.raises(WeightsError, match="checksum mismatch"):
        load_network(bad)
    junk = tmp_path / "junk.pt"
    junk.write_text("not torch")
    with pytest.raises(WeightsError, match="junk.pt"):
        load_network(junk)
    with pytest.raises(WeightsError, match="not found"):
        load_network(tmp_path / "missing.pt")


def test_shipped_weights_load_and_pass_their_checksum(basic):
    effects = NetworkEffects.pretrained("vt", basic)
    X = TensorActionSpace(basic).sobol_candidates(64, seed=0)[1]
    e = effects(X)
    assert e.shape == (len(X), 1, 2) and torch.isfinite(e).all()


def test_network_effects_frozen_through_gp_fitting(basic, small_weights):
    from botorch.fit import fit_gpytorch_mll
    from botorch.models import SingleTaskGP
    from gpytorch.kernels import ScaleKernel
    from gpytorch.mlls import ExactMarginalLogLikelihood

    from pik_kernel.effects import CachedEffects
    from pik_kernel.kernels import PhysicsInformedKernel

    net, _ = load_network(small_weights, dtype=torch.float64)
    before = {k: v.clone() for k, v in net.state_dict().items()}
    model = NetworkEffects(basic, network=net)
    space = TensorActionSpace(basic)
    _, X = space.sobol_candidates(40, seed=1)
    illegal = torch.tensor([[0.5, 0.02, 0.0]], dtype=X.dtype)  # inside the floor
    assert not basic.is_legal(space.decode(illegal)[0])
    assert model(illegal).abs().sum() == 0
    Y = torch.randn(len(X), 1, dtype=torch.float64)
    gp = SingleTaskGP(X, Y, covar_module=ScaleKernel(PhysicsInformedKernel(CachedEffects(model))))
    fit_gpytorch_mll(ExactMarginalLogLikelihood(gp.likelihood, gp))
    for k, v in net.state_dict().items():
        assert torch.equal(v, before[k]), k
    assert not any(p.requires_grad for p in model.parameters())


def test_train_dynamics_command_smoke(tmp_path, monkeypatch):
    from typer.testing import CliRunner

    from pik_kernel.bench.cli import app

    monkeypatch.setenv("PIK_CACHE", str(tmp_path))
    res = CliRunner().invoke(app, ["train-dynamics", "--puzzles", "2", "--actions", "10",
                                   "--epochs", "1", "--no-progress"])
    assert res.exit_code == 0, res.output
    assert "validation box-centre error" in res.output
    assert (tmp_path / "dynamics" / "vt" / "train-seed0" / "weights.pt").is_file()


def test_train_dynamics_passes_the_action_mix(tmp_path, monkeypatch):
    from typer.testing import CliRunner

    from pik_kernel.bench.cli import app
    from pik_kernel.dynamics import train

    seen = {}

    def fake(family, out, cache, data, **kwargs):
        seen["data"] = data
        raise ValueError("stop here")

    monkeypatch.setattr(train, "train_family", fake)
    monkeypatch.setenv("PIK_CACHE", str(tmp_path))
    res = CliRunner().invoke(app, ["train-dynamics", "--family", "phyre", "--actions", "550",
                                   "--none-share", "0.0909", "--solve-share", "0.2727"])
    assert res.exit_code == 1 and "stop here" in res.output
    data = seen["data"]
    assert (round(data.actions * data.none_share), round(data.actions * data.solve_share)) \
        == (50, 150)
    assert data.stride == 6  # the family's default, kept


def test_network_effects_follow_a_cast_of_the_gp_they_sit_in(basic, small_weights):
    from pik_kernel.effects import CachedEffects

    net, _ = load_network(small_weights)
    model = NetworkEffects(basic, network=net)
    X = TensorActionSpace(basic).sobol_candidates(16, seed=2)[1]
    before = model(X)
    CachedEffects(model).double()  # what SingleTaskGP(...).to(float64) does to its kernel
    assert next(net.parameters()).dtype == torch.float64
    torch.testing.assert_close(model(X), before, atol=1e-5, rtol=1e-4)


def test_cached_network_stays_in_eval_mode_and_follows_every_cast(basic, small_weights):
    from pik_kernel.effects import CachedEffects

    net, _ = load_network(small_weights)
    cache = CachedEffects(NetworkEffects(basic, network=net))
    inner = next(m for m in net.modules() if m is not net)
    inner.train()  # a submodule set to training behind the cache's back
    cache.train()
    assert not any(m.training for m in net.modules())
    cache.double()
    weights = [p for p in net.parameters()]
    cache.double()  # already float64: nothing to do, the same tensors stay
    assert all(p is q for p, q in zip(net.parameters(), weights, strict=True))
    cache.float()
    assert all(p.dtype == torch.float32 for p in net.parameters())


def test_the_network_refuses_body_positions():
    basic = get_family("vt").load_puzzle("Basic")
    with pytest.raises(ValueError, match="use_box_centres=False.*SimulatorEffects"):
        NetworkEffects(basic, params=EffectParams(use_box_centres=False))
