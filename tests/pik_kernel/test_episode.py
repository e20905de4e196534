"""The one episode runner (pik_kernel.episode): argument checks for every agent, invalid
actions, the invalid limit, progress callbacks, and the episode records."""

from __future__ import annotations

import pytest

import pik_kernel.episode as episode_module
import puzzles.puzzle
from pik_kernel.agents import BaseAgent, CausalPIKAgent, RandomAgent, RBFBOAgent, SSUPAgent
from pik_kernel.episode import Attempt, Episode, check_max_attempts, check_seed, run_episode
from puzzles import Action
from puzzles.families.vt.library import load_puzzle

FAR = Action("obj1", 500.0, 500.0)  # falls to the floor far from Basic's ball: a failure
INSIDE_LEDGE = Action("obj1", 100.0, 215.0)  # overlaps the ball: an illegal placement
NO_SUCH_TOOL = Action("obj9", 300.0, 300.0)  # the action space rejects it


@pytest.fixture(scope="module")
def basic():
    return load_puzzle("Basic")


class Scripted(BaseAgent):
    """Proposes ``script`` in turn (the last one forever) and records what it is told."""

    name = "scripted"

    def __init__(self, script):
        self.script = list(script)
        self.decided: list[int] = []
        self.observed: list[tuple] = []

    def begin(self, puzzle, seed, notes):
        return self

    def decide(self, attempt):
        self.decided.append(attempt)
        return self.script[min(len(self.decided), len(self.script)) - 1]

    def observe(self, attempt, action, rollout, value):
        self.observed.append((attempt, action, rollout is None, value))


AGENTS = [RandomAgent, SSUPAgent, CausalPIKAgent, RBFBOAgent]


@pytest.mark.parametrize("make", AGENTS, ids=lambda a: a.name)
@pytest.mark.parametrize("bad", [{"max_attempts": 0}, {"max_attempts": 2.5},
                                 {"max_attempts": True}, {"seed": -1}, {"seed": 1.0}])
def test_bad_episode_arguments_raise_for_every_agent(basic, make, bad):
    agent = make()
    kwargs = {"max_attempts": 1, "seed": 0, **bad}
    with pytest.raises(ValueError, match=next(iter(bad))) as err:
        agent.solve(basic, **kwargs)
    assert "\n" not in str(err.value)


def test_causal_pik_refuses_no_attempts(basic):
    with pytest.raises(ValueError, match="max_attempts must be a positive integer, got 0"):
        CausalPIKAgent().solve(basic, max_attempts=0)


@pytest.mark.parametrize("make", AGENTS, ids=lambda a: a.name)
def test_a_puzzle_name_is_not_a_puzzle(make):
    with pytest.raises(TypeError, match=r"puzzles.Puzzle, got str; load it first") as err:
        make().solve("Basic", max_attempts=1)
    assert "\n" not in str(err.value)
    with pytest.raises(TypeError, match="got NoneType$"):
        make().solve(None, max_attempts=1)


def test_checks_return_plain_ints():
    import numpy as np

    assert type(check_max_attempts(np.int64(3))) is int and check_max_attempts(3) == 3
    assert type(check_seed(np.int32(0))) is int


def test_invalid_actions_are_neither_counted_nor_simulated(basic, monkeypatch):
    assert not basic.is_legal(INSIDE_LEDGE)
    simulated, scored = [], []
    monkeypatch.setattr(puzzles.puzzle, "simulate",
                        lambda sim, t, a, *r, _f=puzzles.puzzle.simulate, **k:
                        simulated.append(a) or _f(sim, t, a, *r, **k))
    monkeypatch.setattr(episode_module, "score",
                        lambda puzzle, rollout, _f=episode_module.score:
                        scored.append(rollout.action) or _f(puzzle, rollout))
    agent = Scripted([NO_SUCH_TOOL, INSIDE_LEDGE, FAR])
    ep = run_episode(agent, basic, max_attempts=2, seed=0)
    assert [a.action for a in ep.attempts] == [FAR, FAR]  # only the valid ones are attempts
    assert [a for a in simulated if a is not None] == scored == [FAR, FAR]  # (None: baseline)
    assert agent.decided == [1, 1, 1, 2]  # an invalid action does not use up the attempt
    # the agent is told: no rollout and no score for the invalid ones
    assert agent.observed[:2] == [(1, NO_SUCH_TOOL, True, None), (1, INSIDE_LEDGE, True, None)]
    assert [o[2] for o in agent.observed[2:]] == [False, False]
    assert sum("is invalid; not counted" in n for n in ep.notes) == 2
    assert all(a.score == 0.0 and not a.solved for a in ep.attempts)


def test_too_many_invalid_actions_end_the_episode(basic):
    agent = Scripted([INSIDE_LEDGE])
    ep = run_episode(agent, basic, max_attempts=3, seed=0, max_invalid=4)
    assert ep.attempts == [] and not ep.solved and ep.attempts_to_solve is None
    assert len(agent.decided) == 5  # the fifth invalid action is one too many
    assert ep.notes[-1] == "too many invalid actions; giving up"
    default = Scripted([NO_SUCH_TOOL])
    run_episode(default, basic, max_attempts=2)
    assert len(default.decided) == 10 * 2 + 1  # default limit: 10 per attempt


def test_on_attempt_is_called_with_each_record(basic):
    seen: list[Attempt] = []
    ep = Scripted([INSIDE_LEDGE, FAR]).solve(basic, max_attempts=3, seed=0,
                                             on_attempt=seen.append)
    assert seen == ep.attempts and len(seen) == 3
    assert all(a.decision_time >= 0 for a in seen)
    rand: list[Attempt] = []
    ep = RandomAgent().solve(basic, 4, 1, on_attempt=rand.append)
    assert rand == ep.attempts


def test_episode_records_in_both_formats():
    new = {"agent": "a", "puzzle": "Basic", "seed": 2, "max_attempts": 5, "attempts": [
        {"action": {"tool": "obj1", "x": 98.2, "y": 548.7}, "solved": False, "score": 0.1,
         "decision_time": 0.5}], "notes": ["n"]}
    old = {"agent": "a", "puzzle": "Basic", "seed": 2, "max_attempts": 5, "attempts": [
        {"tool": "obj1", "x": 98.2, "y": 548.7, "solved": False, "score": 0.1,
         "decision_time": 0.5}]}
    a, b = Episode.from_dict(new), Episode.from_dict(old)
    assert a.attempts == b.attempts == [Attempt({"tool": "obj1", "x": 98.2, "y": 548.7},
                                                False, 0.1, 0.5)]
    assert (a.notes, b.notes) == (["n"], [])
    assert (b.agent, b.puzzle, b.seed, b.max_attempts) == ("a", "Basic", 2, 5)
    live = Episode("a", "Basic", 2, 5, [Attempt(Action("obj1", 98.2, 548.7), False, 0.1, 0.5)],
                   ["n"])
    d = live.to_dict()
    assert d["attempts"][0]["action"] == {"tool": "obj1", "x": 98.2, "y": 548.7}
    assert "tool" not in d["attempts"][0]
    assert (d["solved"], d["attempts_to_solve"]) == (False, None)
    assert Episode.from_dict(d) == a


def test_episode_stops_at_the_first_success(basic):
    solved = Episode("a", "Basic", 0, 3, [Attempt(FAR, False, 0.2, 0.1),
                                          Attempt(FAR, True, 1.0, 0.1)])
    assert solved.solved and solved.attempts_to_solve == 2
