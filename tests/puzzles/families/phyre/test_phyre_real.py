"""The ``phyre-real`` family: real attempts in the genuine PHYRE, imagination on our engine.

The tests marked ``needs_phyre`` run only where ``PIK_PHYRE_PYTHON`` names an interpreter with
PHYRE (CI has none); the others use a stand-in for the bridge and always run."""

import os
import pickle

import numpy as np
import pytest
from typer.testing import CliRunner

from pik_kernel.bench.cli import app
from pik_kernel.bench.registry import make_agent
from pik_kernel.episode import run_episode
from puzzles.families import FAMILIES, get_family
from puzzles.families.phyre import real as real_module
from puzzles.families.phyre.bridge import ENV_VAR, RealPhyre
from puzzles.families.phyre.real import RealPhyrePuzzle
from puzzles.rollout import ILLEGAL, Rollout
from puzzles.score import goal_distances, paper_score, score

TASK = "00000:000"
SOLVING = (0.847103, 0.607800, 0.498283)  # dev.csv's first solving row of 00000:000
needs_phyre = pytest.mark.skipif(not os.environ.get(ENV_VAR),
                                 reason=f"${ENV_VAR} names no PHYRE interpreter")


class EngineAsPhyre:
    """Stands in for RealPhyre: our engine's rollout as the bridge returns one (boxes zero,
    the action a tuple); counts the calls."""

    def __init__(self, puzzle, illegal=False):
        self.puzzle, self.illegal, self.calls = puzzle, illegal, 0

    def rollout(self, task_id, action):
        assert task_id == TASK
        self.calls += 1
        if self.illegal:
            return Rollout(tuple(action), ILLEGAL)
        r = self.puzzle.run(action)
        r.action, r.boxes = tuple(action), np.zeros_like(r.boxes)
        return r


def _pair(**kw):
    ours = get_family("phyre").load_puzzle(TASK)
    spec = ours.spec
    return ours, RealPhyrePuzzle(spec, physics=ours.physics, **kw)


def test_family_is_registered_with_phyres_tasks_splits_and_cap():
    assert FAMILIES["phyre-real"] == "puzzles.families.phyre.real:FAMILY" or \
        FAMILIES["phyre-real"] is real_module.FAMILY
    fam, base = get_family("phyre-real"), get_family("phyre")
    assert fam.name == "phyre-real" and fam.max_attempts == base.max_attempts == 100
    assert fam.splits == base.splits
    assert fam.puzzle_names("cross:0:test") == base.puzzle_names("cross:0:test")
    for name in (TASK, f"phyre-real:{TASK}", f"phyre:{TASK}"):
        puzzle = fam.load_puzzle(name)
        assert isinstance(puzzle, RealPhyrePuzzle) and puzzle.task_id == TASK
        assert puzzle.spec == base.load_puzzle(TASK).spec


def test_real_attempts_ask_phyre_and_get_our_engines_boxes():
    ours, _ = _pair()
    fake = EngineAsPhyre(ours)
    _, real = _pair(real=fake)
    action = (0.3, 0.3, 0.3)
    got, want = real.run(action), ours.run(action)
    assert fake.calls == 1 and got.action == ours.check_action(action)
    np.testing.assert_allclose(got.boxes, want.boxes, atol=1e-9)  # the recorder's computation
    assert score(real, got) == pytest.approx(paper_score(ours, want))  # real: paper's score
    assert not real.run(action, record=False).times.size and fake.calls == 2


def test_imagination_and_the_no_action_run_stay_on_our_engine():
    ours, real = _pair(real=EngineAsPhyre(None))  # any call to it would fail
    fake = real._real
    assert real.run(None).status == ours.baseline.status
    imagined = real.run((0.3, 0.3, 0.3), spec=ours.spec)
    np.testing.assert_allclose(imagined.positions, ours.run((0.3, 0.3, 0.3)).positions)
    real.run((0.3, 0.3, 0.3), on_build=lambda sim: None)
    short = real.with_time_limit(1.0)
    assert type(short).__name__ == "Puzzle" and len(short.run((0.3, 0.3, 0.3)).times) == 61
    assert fake.calls == 0


def test_phyres_invalid_flag_is_illegal_and_never_counted():
    ours, _ = _pair()
    fake = EngineAsPhyre(ours, illegal=True)
    _, real = _pair(real=fake)
    assert real.run((0.5, 0.5, 0.5)).status == ILLEGAL and fake.calls == 1
    assert real.run((1.5, 0.5, 0.5)).status == ILLEGAL and fake.calls == 1  # not sent
    episode = run_episode(make_agent("random"), real, max_attempts=3, seed=0, max_invalid=5)
    assert episode.attempts == [] and fake.calls == 7


def test_puzzle_pickles_without_its_worker():
    _, real = _pair(real=EngineAsPhyre(None))
    copy = pickle.loads(pickle.dumps(real))
    assert copy._real is None and copy.task_id == TASK


def test_backend_real_without_phyre_fails_in_one_line_saying_how(monkeypatch, tmp_path):
    monkeypatch.delenv(ENV_VAR, raising=False)
    monkeypatch.setattr(real_module, "_REAL", None)
    out = tmp_path / "r.jsonl"
    res = CliRunner().invoke(app, ["phyre", "--agent", "random", "--folds", "0",
                                   "--backend", "real", "--no-progress", "--out", str(out)])
    assert res.exit_code == 1
    message = res.output.strip()
    assert "\n" not in message and "pip install phyre==0.2.2" in message
    assert f"export {ENV_VAR}=" in message and not out.exists()
    bad = CliRunner().invoke(app, ["phyre", "--agent", "random", "--backend", "box2d"])
    assert bad.exit_code == 1 and "--backend must be ours or real" in bad.output


@needs_phyre
def test_random_episode_on_the_real_phyre_matches_the_bridge():
    puzzle = get_family("phyre-real").load_puzzle(TASK)
    episode = run_episode(make_agent("random"), puzzle, max_attempts=3, seed=0)
    assert 1 <= len(episode.attempts) <= 3
    with RealPhyre() as phyre:
        for a in episode.attempts:
            status = phyre.simulate(TASK, [a.action.x, a.action.y, a.action.r],
                                    frames=False)["status"]
            assert (status == "solved") == a.solved and status != ILLEGAL


@needs_phyre
def test_real_rollouts_score_as_our_engines_where_they_agree():
    ours, _ = _pair()
    real = get_family("phyre-real").load_puzzle(TASK)
    assert score(real, real.baseline) == score(ours, ours.baseline) == 0.0
    solved = real.run(SOLVING)
    assert solved.solved and score(real, solved) == 1.0
    assert solved.times[0] == 0.0 and np.allclose(np.diff(solved.times), 1 / 60)
    assert solved.names == ours.run(SOLVING).names and solved.boxes.shape[-1] == 4
    # a small ball dropped far from both objects: the two simulators agree on the scene
    action = (0.1, 0.9, 0.1)
    r, o = real.run(action), ours.run(action)
    assert r.status == o.status and len(r.times) == len(o.times)
    np.testing.assert_allclose(r.times, o.times, atol=1e-9)
    np.testing.assert_allclose(goal_distances(real, r), goal_distances(ours, o), atol=1.0)
    assert score(real, r) == pytest.approx(score(ours, o), abs=0.01)
    np.testing.assert_allclose(r.boxes[0], o.boxes[0], atol=0.01)  # PHYRE's float32
