"""The bridge to the real PHYRE. Runs PHYRE only where ``PIK_PHYRE_PYTHON`` names an
interpreter that has it (CI has none); the set-up errors are always tested."""

import csv
import math
import os
import shutil
import sys

import numpy as np
import pytest

from puzzles.families.phyre.bridge import (
    ENV_VAR,
    PhyreUnavailable,
    PhyreWorkerError,
    RealPhyre,
)
from puzzles.families.vt.library import reference_dir
from puzzles.rollout import Status

TASK = "00000:000"
SOLVING = (0.847103, 0.607800, 0.498283)  # dev.csv's first solving row of 00000:000
FAILING = (0.567544, 0.207711, 0.643246)  # and its first failing one


def _assert_says_how(message: str) -> None:
    assert "pip install phyre==0.2.2" in message
    assert f"export {ENV_VAR}=" in message
    assert "\n" not in message


def test_no_interpreter_configured(monkeypatch):
    monkeypatch.delenv(ENV_VAR, raising=False)
    with pytest.raises(PhyreUnavailable, match=f"{ENV_VAR} is not set") as err:
        RealPhyre()
    _assert_says_how(str(err.value))
    assert issubclass(PhyreUnavailable, RuntimeError)


def test_missing_interpreter(monkeypatch, tmp_path):
    missing = str(tmp_path / "no-such-python")
    with pytest.raises(PhyreUnavailable, match="does not exist") as err:
        RealPhyre(python=missing)
    assert missing in str(err.value)
    _assert_says_how(str(err.value))
    monkeypatch.setenv(ENV_VAR, missing)
    with pytest.raises(PhyreUnavailable, match=f"{ENV_VAR}.*does not exist"):
        RealPhyre()


def test_interpreter_without_phyre():
    # The project's own interpreter runs the worker but has no phyre.
    with pytest.raises(PhyreUnavailable, match="cannot import phyre") as err:
        RealPhyre(python=sys.executable)
    _assert_says_how(str(err.value))


@pytest.mark.skipif(shutil.which("false") is None, reason="no `false` command")
def test_interpreter_that_cannot_run_the_worker():
    with pytest.raises(PhyreUnavailable, match="could not run the PHYRE worker"):
        RealPhyre(python=shutil.which("false"))


def test_bad_stride():
    with pytest.raises(ValueError, match="stride"):
        RealPhyre(python="python", stride=0)


@pytest.fixture(scope="module")
def real():
    if not os.environ.get(ENV_VAR):
        pytest.skip(f"{ENV_VAR} is not set: no real PHYRE to test against")
    with RealPhyre() as r:
        yield r


def test_dev_rows_are_the_first_ones():
    ref = reference_dir()
    path = ref / "phyre-outcomes" / "dev.csv" if ref else None
    if path is None or not path.exists():
        pytest.skip("reference data (phyre-outcomes/dev.csv) not available")
    with open(path, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["task"] == TASK]
    first = {s: next(r for r in rows if r["status"] == s) for s in ("1", "0")}
    assert tuple(float(first["1"][k]) for k in "xyr") == SOLVING
    assert tuple(float(first["0"][k]) for k in "xyr") == FAILING


def test_statuses(real):
    solved, failed = real.simulate_many(TASK, [SOLVING, FAILING])
    assert solved["status"] == Status.SOLVED and failed["status"] == Status.UNSOLVED
    assert solved["names"] == ["green4", "blue5", "ball"]
    assert solved["ball"] == (216, 154, 17)  # (int(255 x), int(255 y), round(2 + 30 r))
    # stride 1: one frame a step; solved at the step the 3 s of touching are complete
    assert len(solved["steps"]) == 922 and solved["steps"][0] == 1
    assert len(failed["steps"]) == 1000
    assert solved["positions"].shape == (922, 3, 2) and solved["angles"].shape == (922, 3)
    assert ((0 <= solved["angles"]) & (solved["angles"] < 2 * math.pi)).all()
    # after one step of 1/60 s the balls have fallen g / 60^2 = 58.8 / 3600 px
    assert solved["positions"][0, 0] == pytest.approx([89.6, 58.7 - 58.8 / 3600], abs=1e-4)


def test_batch_is_the_singles(real):
    batch = real.simulate_many(TASK, [SOLVING, FAILING], stride=60)
    for action, res in zip([SOLVING, FAILING], batch):
        one = real.simulate(TASK, action, stride=60)
        assert one["status"] == res["status"]
        np.testing.assert_array_equal(one["positions"], res["positions"])
    assert len(batch[0]["steps"]) == 16  # dev.csv's n_frames at stride 60
    assert batch[0]["positions"][-1, 0] == pytest.approx([79.96, 7.53], abs=0.01)


def test_illegal(real):
    outside, occluding = real.simulate_many(TASK, [(0.5, 0.01, 0.5), (0.35, 0.23, 0.0)])
    assert outside["status"] == Status.ILLEGAL and outside["reason"] == "outside"
    assert outside["ball"] is None and outside["positions"].shape == (0, 3, 2)
    # a 2 px ball on the green ball's centre
    assert occluding["status"] == Status.ILLEGAL and occluding["reason"] == "occludes"
    rollout = real.rollout(TASK, (0.5, 0.01, 0.5))
    assert rollout.status == Status.ILLEGAL and rollout.names == [] and rollout.placed is None


def test_rollout(real):
    solved, failed = real.rollouts(TASK, [SOLVING, FAILING])
    for r, steps in ((solved, 922), (failed, 1000)):
        assert r.names == ["green4", "blue5", "ball"] and r.placed == "ball"
        assert r.times.shape == (steps + 1,) and r.times[0] == 0.0
        assert r.times[1] == pytest.approx(1 / 60) and r.times[-1] == pytest.approx(steps / 60)
        assert r.positions.shape == (steps + 1, 3, 2)
        assert r.angles.shape == (steps + 1, 3) and (r.angles[0] == 0).all()
        assert r.velocities.shape == r.positions.shape and r.boxes.shape == (steps + 1, 3, 4)
    assert solved.solved and solved.time == pytest.approx(922 / 60)
    assert not failed.solved and failed.time == pytest.approx(1000 / 60)
    # t = 0: the scene's centroids and PHYRE's quantized ball (float32 features)
    np.testing.assert_allclose(solved.positions[0], [[89.6, 58.7], [192.0, 66.7], [216, 154]],
                               atol=1e-4)
    # the ball falls freely at first: v = g t
    assert solved.velocities[30, 2, 1] == pytest.approx(-58.8 * solved.times[30], rel=0.02)
    only = real.rollout(TASK, SOLVING, names=["ball"])
    np.testing.assert_array_equal(only.track("ball"), solved.track("ball"))
    with pytest.raises(KeyError, match="black0"):
        real.rollout(TASK, SOLVING, names=["black0"])  # walls are not featurized


def test_static_objects_are_featurized(real):
    objects = real.objects("00007:008")
    assert [o.name for o in objects] == ["green4", "purple5", "black6", "black7", "black8",
                                         "black9"]
    assert [o.dynamic for o in objects] == [True] + [False] * 5
    assert real.dynamic_names("00007:008") == ["green4", "ball"]


def test_worker_errors(real):
    with pytest.raises(PhyreWorkerError, match="00099:000"):
        real.simulate("00099:000", SOLVING)
    with pytest.raises(ValueError, match="3 numbers"):
        real.simulate(TASK, (0.5, 0.5))
    assert real.simulate(TASK, SOLVING, frames=False)["status"] == Status.SOLVED  # still alive


def test_worker_crash_names_task_and_action():
    if not os.environ.get(ENV_VAR):
        pytest.skip(f"{ENV_VAR} is not set: no real PHYRE to test against")
    r = RealPhyre()
    try:
        r.simulate(TASK, FAILING, frames=False)
        r._proc.kill()
        r._proc.wait()
        with pytest.raises(PhyreWorkerError, match=r"died while simulating task 00000:000 "
                                                   r"action \[0\.567544"):
            r.simulate(TASK, FAILING)
        with pytest.raises(PhyreWorkerError, match="closed"):
            r.simulate(TASK, FAILING)
    finally:
        r.close()
