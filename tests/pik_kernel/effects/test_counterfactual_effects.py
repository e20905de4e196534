"""Counterfactual effects (motion relative to the no-action rollout), the family's effect
definition, and the PHYRE loop's knobs (imagined solutions acted on, local candidates)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pik_kernel.agents.bo_config import CandidateConfig, CausalPIKConfig, DeliberationConfig
from pik_kernel.agents.causal_pik import oracle_causal_pik
from pik_kernel.effects import (
    EffectParams,
    SimulatorEffects,
    effects_from_rollout,
    family_params,
)
from pik_kernel.episode import run_episode
from puzzles import Rollout, Status
from puzzles.families import get_family

PHYRE = get_family("phyre")
TASK = "00004:063"  # its objects move whether or not the ball touches them


def _fake(c: np.ndarray, placed: bool = True) -> Rollout:
    T, n, _ = c.shape
    names = [f"o{i}" for i in range(n - 1)] + (["PLACED"] if placed else [])
    c = c if placed else c[:, :-1]
    return Rollout(None, Status.UNSOLVED, names=names, times=np.arange(T) * 0.1, positions=c,
                   angles=np.zeros(c.shape[:2]), velocities=np.zeros_like(c),
                   boxes=np.concatenate([c - 5.0, c + 5.0], -1),
                   placed="PLACED" if placed else None)


def test_a_world_that_moves_alike_with_and_without_the_action_has_no_effect():
    c = np.cumsum(np.ones((61, 3, 2)), axis=0)  # everything drifts 1 px per step
    params = EffectParams(counterfactual=True, min_change=1.0)
    assert torch.any(effects_from_rollout(_fake(c), ["o0", "o1"], EffectParams(min_change=1.0))
                     != 0)
    assert torch.all(effects_from_rollout(_fake(c), ["o0", "o1"], params,
                                          baseline=_fake(c, placed=False)) == 0)
    with pytest.raises(ValueError, match="need the no-action rollout"):
        effects_from_rollout(_fake(c), ["o0"], params)


def test_phyre_effects_are_counterfactual_and_vt_keep_the_class_defaults():
    phyre, vt = PHYRE.load_puzzle(TASK), get_family("vt").load_puzzle("Basic")
    p = family_params(phyre)
    assert p.counterfactual and p.threshold == pytest.approx(100 * 256 / 600)
    assert family_params(vt) == EffectParams()
    assert family_params(phyre, {"min_change": 5.0}).min_change == 5.0
    assert family_params(phyre, {"min_change": 5.0}).counterfactual
    assert family_params(phyre, EffectParams()) == EffectParams()
    assert family_params(phyre.with_time_limit(6.0)).counterfactual  # the family is kept
    with pytest.raises(ValueError, match="family 'phyre'.*not all EffectParams fields"):
        family_params(phyre, {"treshold": 1.0})


def test_counterfactual_effects_separate_actions_that_change_nothing():
    puzzle = PHYRE.load_puzzle(TASK)
    rng = np.random.default_rng(0)
    actions = [puzzle.action_space.sample_legal(rng) for _ in range(40)]
    absolute = SimulatorEffects(puzzle, params=EffectParams()).effects_of(actions)
    counter = SimulatorEffects(puzzle).effects_of(actions)  # the family's definition
    moved = lambda e: (np.abs(e).sum(axis=(1, 2)) > 0).mean()  # noqa: E731
    assert moved(absolute) > 0.9  # the objects move whatever the ball does
    assert moved(counter) < moved(absolute)
    # A real rollout is measured against the real no-action rollout.
    model = SimulatorEffects(puzzle)
    real = model.effects_of_rollout(puzzle.run(actions[0])).numpy()
    assert np.array_equal(real, model.effects_of([actions[0]])[0])


def test_an_imagined_solution_is_executed_at_once():
    puzzle = PHYRE.load_puzzle("00008:029")
    cfg = CausalPIKConfig(deliberation=DeliberationConfig(act_on_imagined=True),
                          candidates=CandidateConfig(num_candidates=32, prior_candidates=32))
    ep = run_episode(oracle_causal_pik(cfg), puzzle, max_attempts=3, seed=0)
    assert any("own prior BallObjectPrior" in n for n in ep.notes)
    imagined = [n for n in ep.notes if "imagined solution" in n]
    assert imagined and imagined[0].startswith("attempt 1:")


def test_phyre_scores_by_the_hold_objective_and_vt_by_the_paper():
    from dataclasses import replace as dc_replace

    from puzzles.score import OBJECTIVES, hold_score, objective_of, paper_score, score

    phyre, basic = PHYRE.load_puzzle(TASK), get_family("vt").load_puzzle("Basic")
    assert objective_of(phyre) == "hold" and objective_of(basic) == "paper"
    r = basic.run(("obj1", 90, 400))
    assert score(basic, r) == paper_score(basic, r)
    rng = np.random.default_rng(2)
    unsolved = next(x for x in (phyre.run(phyre.action_space.sample_legal(rng))
                                for _ in range(50)) if not x.solved)
    assert score(phyre, unsolved) == hold_score(phyre, unsolved)
    # Holding longer scores more, and the hold counts half: a reached goal held 2.9 of 3 s.
    never = dc_replace(unsolved, goal_held=0.0)
    touched = dc_replace(unsolved, goal_held=2.9)
    brief = dc_replace(unsolved, goal_held=0.1)
    assert hold_score(phyre, touched) > hold_score(phyre, brief) > hold_score(phyre, never)
    assert hold_score(phyre, touched) - hold_score(phyre, never) == pytest.approx(
        0.9 * 0.5 * 2.9 / 3.0)
    assert hold_score(phyre, never) == pytest.approx(0.5 * paper_score(phyre, never))
    assert set(OBJECTIVES) == {"paper", "hold"}


def test_an_unknown_objective_is_named():
    from puzzles.families.phyre import PhyreFamily
    from puzzles.score import score

    class Odd(PhyreFamily):
        objective = "vibes"

    puzzle = Odd().load_puzzle(TASK)
    with pytest.raises(ValueError, match="unknown objective 'vibes'; objectives are"):
        score(puzzle, puzzle.run(None))
