r"""Causal-PIK (Parés-Morlans et al., ICML 2025): Bayesian optimisation over actions with a GP
whose kernel compares actions by their causal effects, and the RBF-kernel ablation.

Both agents share one loop (the paper's Algorithm 1); only the GP differs.

1. **Prior.** ``num_prior`` actions are drawn from SSUP's object-based prior
   (:class:`~puzzles.families.vt.priors.ObjectPrior`) and scored
   (:func:`puzzles.score.score`) in the noisy mental simulator
   (:class:`puzzles.noise.MentalSimulator`, ``prior_samples`` noisy rollouts each, mean
   score). They are not attempts; they are the GP's first training data.
2. **Candidates.** ``num_candidates`` actions are drawn from a scrambled Sobol sequence, and
   ``prior_candidates`` from the object prior; illegal ones are snapped onto the nearest
   surface or dropped (:meth:`~pik_kernel.action_space.VTActionSpace.sobol_candidates`). By
   default the set is drawn once per episode, so the effects of the candidates are simulated
   once (the dominant cost) and every later decision only looks them up; with
   ``refresh_candidates`` a fresh set is drawn for every attempt.
3. **Per attempt.** Fit the GP to all data (``fit_gpytorch_mll``; botorch's default outcome
   standardisation), evaluate ``UpperConfidenceBound(model, beta)`` on the candidates not yet
   executed, simulate the ``num_top`` best in the noisy mental simulator (``mental_samples``
   rollouts each, on common noise samples) and execute the one with the best mean simulated
   score in the real puzzle. The real score is added to the training data (with
   ``learn_from_mental`` the mental estimates are too, and a real outcome replaces the
   imagined one of the same action); for Causal-PIK the executed action's effects are taken
   from its real rollout
   (:meth:`~pik_kernel.effects.CachedEffects.override`). Stop when solved or out of attempts.

The Causal-PIK GP is ``SingleTaskGP(X, Y, covar_module=ScaleKernel(PhysicsInformedKernel(E)))``
with no input transform (the kernel looks only at effects). Its effect model ``E`` is
:class:`~pik_kernel.effects.SimulatorEffects` (memoised by
:class:`~pik_kernel.effects.CachedEffects`): by default the candidates' effects come from one
fixed noisy scene of the mental simulator (SSUP's perceptual and property noise, collision noise
off so that a run costs the same as an exact one), an oracle stand-in for the paper's learned
effect predictor. The ablation is botorch's ``MixedSingleTaskGP(X, Y, cat_dims=[2])``: an RBF
kernel over the normalised position combined with a categorical kernel over the tool.

Numerical trouble never aborts a run. A failed fit or posterior (linear-algebra errors,
``NotPSDError``, ``NanError``, ``ModelFittingError``, non-finite acquisition values) is retried
once with ``cholesky_jitter(jitter)`` and a noise floor ``robust_min_noise``; if that fails too,
the attempt falls back to the best-scoring (in mental simulation) untried prior action. Every
such event is logged in :attr:`~pik_kernel.agents.base.Episode.notes`.

Decision time (:attr:`~pik_kernel.agents.base.Attempt.decision_time`) is everything the agent
does before an attempt (prior, candidate effects, fitting, acquisition, mental simulation); the
real rollout itself is not counted.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
import torch
from botorch.acquisition import UpperConfidenceBound
from botorch.models import MixedSingleTaskGP, SingleTaskGP
from botorch.models.model import Model
from gpytorch.kernels import ScaleKernel
from gpytorch.likelihoods import GaussianLikelihood
from torch import Tensor

from pik_kernel.action_space import ActionSpace, VTActionSpace
from pik_kernel.agents.base import Attempt, Episode, Stopwatch, mental_noise
from pik_kernel.effects import CachedEffects, EffectParams, SimulatorEffects, make_effect_model
from pik_kernel.gp import NUMERICAL_ERRORS, fit_model, robust_retry
from pik_kernel.gp import quiet as _quiet
from pik_kernel.kernels import PhysicsInformedKernel
from puzzles import Action, Puzzle
from puzzles.families.vt.priors import ObjectPrior
from puzzles.noise import MentalSimulator, NoiseParams
from puzzles.rollout import SettleRule
from puzzles.score import mental_score, score

__all__ = ["BOAgent", "CausalPIKAgent", "CausalPIKConfig", "NumericalTrouble", "RBFBOAgent",
           "paper_causal_pik", "paper_rbf"]

def _default_prior() -> ObjectPrior:
    return ObjectPrior(sigma=5.0, mode="extent", snap=60.0)


def _scene_noise_only() -> NoiseParams:
    return replace(NoiseParams(), collision_direction=0.0, collision_elasticity=0.0)


def _round_index(attempt: int, round_: int) -> int:
    """A distinct index per (attempt, round) of mental simulation, for fresh noise seeds."""
    return attempt if round_ == 0 else 1_000 * attempt + round_


class NumericalTrouble(ValueError):
    """The GP produced non-finite values."""


@dataclass
class CausalPIKConfig:
    r"""Every number of the Bayesian-optimisation loop (shared by Causal-PIK and RBF-BO).

    The defaults depart from the paper's loop (:meth:`paper`) where the paper leaves room, each
    measured in ``docs/results.md``:

    * the 500 raw candidates are 250 Sobol points (whole space) and 250 draws of the object
      prior, instead of 500 Sobol points: on the hard levels (Bridge, SeeSaw, Launch_B, Table_B)
      none or one of 500 Sobol points solves the puzzle;
    * illegal candidates and prior draws are snapped onto the nearest surface
      (``candidate_snap``, ``ObjectPrior.snap``) instead of being dropped, and the prior spans
      each object's width (``ObjectPrior(mode="extent")``), as the reference SSUP runs do;
    * every mental estimate joins the GP's data (``learn_from_mental``), as the 9 initial
      mental estimates do in the paper, instead of only real outcomes;
    * the first attempt, which weighs most in AUCCESS, thinks for up to 20 rounds of "fit,
      rank, simulate the 5 best" (``first_mental_rounds``), stopping as soon as a candidate
      solved in all its simulations (``act_threshold = 0.99``); later attempts take one.
      Over 25 runs per level: 48.3 with one round, 58.2 with up to 4 and 65.2 with up to 10;
      over 50 runs per level 64.2 with up to 10 and 70.1 with up to 20 (docs/results.md);
    * mental rollouts stop once every body is still (``settle``), 1.43x faster.

    Attributes:
        num_prior: Initial actions drawn from the object prior (scored mentally, not attempts).
        prior_samples: Noisy mental rollouts per initial action (its score is their mean).
        num_candidates: Sobol points drawn per candidate set (illegal ones are dropped).
        refresh_candidates: Draw a fresh candidate set for every attempt (each costs
            ``num_candidates`` effect simulations for Causal-PIK) instead of once per episode.
        candidate_snap: Illegal Sobol points are moved vertically onto the nearest surface
            within this many px (:meth:`~pik_kernel.action_space.ActionSpace.snap`) instead
            of being dropped; 0 drops them.
        prior_candidates: Candidates drawn from the object prior (``prior``) in addition to
            the Sobol points, with each candidate set: the acquisition's raw samples then
            concentrate where the prior says useful placements are, while the Sobol points
            keep the whole space covered. 0 draws none.
        local_candidates: Candidates added before every attempt around the best actions so
            far (botorch's "sample around best"): Gaussian perturbations of the position (sd
            ``local_sigma`` px, same tool) of the ``local_centres`` best-scoring training
            actions, snapped like the Sobol points, illegal ones dropped. They join the pool
            for the rest of the episode. 0 adds none.
        local_centres: How many of the best training actions local candidates surround.
        local_sigma: Standard deviation (px) of the local perturbations.
        num_top: Candidates with the highest UCB that are simulated mentally.
        mental_samples: Noisy mental rollouts per top candidate (common noise samples across
            candidates; fresh samples for every attempt).
        confirm_top: After the ``num_top`` candidates are simulated, this many of the best
            get ``confirm_samples`` more noisy rollouts (fresh samples) and their mean score is
            taken over all of them: screening many candidates with one or two rollouts, then
            checking the promising ones, spends the same budget on more candidates. 0: no
            second look.
        confirm_samples: Extra rollouts per confirmed candidate.
        mental_rounds: Rounds of "fit, rank by UCB, simulate the ``num_top`` best not yet
            simulated" per attempt; the attempt executes the best mean simulated score of all
            rounds. 1 is the paper's loop.
        first_mental_rounds: ``mental_rounds`` for the first attempt only (``None``: the same),
            or a sequence of them for the first attempts in turn (``(10, 3)``: 10 rounds for
            the first attempt, 3 for the second, ``mental_rounds`` after). The first attempt
            weighs most in AUCCESS and its decision already pays for the candidates' effects,
            so thinking longer there costs little of the median decision time.
        learn_from_mental: Add every mental estimate (action, mean simulated score) to the
            GP's training data, as the prior's initial points are, so later rounds and
            attempts learn from imagined outcomes too (False: only real outcomes are added).
        act_threshold: Stop the rounds as soon as a simulated mean score reaches this (the
            score is 1 when solved, so 0.99 means "solved in every simulation"): SSUP's "act
            once a simulation looks good enough". ``inf`` never stops early.
        choose_by: How the attempt is chosen among the candidates simulated for it: the best
            mean simulated score (``"mental"``, the paper's rule), or, with
            ``learn_from_mental``, the highest GP posterior mean once their estimates are in
            the data (``"posterior"``: an estimate is then weighed against real outcomes of
            actions with similar effects).
        beta: UCB exploration weight: ``mean + sqrt(beta) * std`` (botorch's convention).
        kernel_variant: ``"psd"`` or ``"paper"`` (see :class:`PhysicsInformedKernel`).
        noise: Noise of the mental simulator: SSUP's with the position noise halved
            (:func:`~pik_kernel.agents.base.mental_noise`); the paper's loop keeps SSUP's.
        settle: Stop a mental rollout's physics once every body has been still for a while
            (:class:`~puzzles.rollout.SettleRule`; ``None``: run to the time limit, as the
            paper's loop does). Collision noise keeps resting contacts from ever sleeping, so
            without it most imagined failures run the full 20 s; the rule made mental
            rollouts 1.43x faster and changed 1 outcome of 960 (``benchmarks/settle_rule.py``).
        counterfactual: Imagine only worlds where doing nothing fails, as it does in the real
            one, and score each mental rollout against the no-action rollout of its own noisy
            world (:func:`puzzles.score.imagined_score`; ``condition_on_baseline`` of
            :class:`~puzzles.noise.MentalSimulator`). Without it the noise alone solves about
            half of Unsupport's, Unbox's and Prevention_A's imagined worlds, where any action
            "solves". Off by default: over 25 runs per level (5 px position noise) it scored
            57.5 against 54.9 (bootstrap CIs overlap) for a longer decision, and it loses
            Unsupport (docs/results.md).
        scene_pool: The rounds of mental simulation draw their noisy worlds from a pool of
            this many per episode, ``mental_samples`` at a time in turn (15: five rounds
            before one repeats), so a world is built (and, with ``counterfactual``, checked
            against its no-action rollout) once instead of once per round. ``None`` (the
            default): fresh worlds every round; with ``counterfactual`` a pool of 15 scored
            52.4 against 55.3 for fresh worlds (8 runs per level).
        effect_noise: Noise of the simulator that computes candidates' effects (one fixed
            noisy scene); ``None`` uses the exact simulator. Default: SSUP's scene noise with
            collision noise off.
        effect_params: The effect definition (threshold, window, horizon, scale, ...).
        prior: The object-based prior.
        jitter: Cholesky jitter of the robust retry.
        robust_min_noise: Lower bound of the (standardised) noise variance in the robust retry.
        effect_jobs: Processes that compute candidate effects (1: in process).
        torch_threads: Torch intra-op threads during :meth:`BOAgent.solve` (restored after);
            ``None`` leaves torch's setting. The GP's matrices are tiny (tens of points), and
            on a shared 2-core machine thread synchronisation made a 10 x 10 Cholesky cost
            milliseconds instead of microseconds, so the default is 1.
        warm_start: Start each fit from the previous attempt's fitted hyperparameters
            (fewer optimiser iterations; the robust retry always starts from the defaults).
    """

    num_prior: int = 9
    prior_samples: int = 1
    num_candidates: int = 250
    refresh_candidates: bool = False
    candidate_snap: float = 60.0
    prior_candidates: int = 250
    local_candidates: int = 0
    local_centres: int = 3
    local_sigma: float = 15.0
    num_top: int = 5
    mental_samples: int = 3
    confirm_top: int = 0
    confirm_samples: int = 2
    mental_rounds: int = 1
    first_mental_rounds: int | tuple[int, ...] | None = 20
    learn_from_mental: bool = True
    act_threshold: float = 0.99
    choose_by: Literal["mental", "posterior"] = "mental"
    beta: float = 2.0
    kernel_variant: Literal["psd", "paper"] = "psd"
    noise: NoiseParams = field(default_factory=mental_noise)
    settle: SettleRule | None = field(default_factory=SettleRule)
    counterfactual: bool = False
    scene_pool: int | None = None
    effect_noise: NoiseParams | None = field(default_factory=_scene_noise_only)
    effect_params: EffectParams = field(default_factory=EffectParams)
    prior: ObjectPrior = field(default_factory=_default_prior)
    jitter: float = 1e-3
    robust_min_noise: float = 1e-2
    effect_jobs: int = 1
    torch_threads: int | None = 1
    warm_start: bool = True

    @classmethod
    def paper(cls, **overrides) -> CausalPIKConfig:
        r"""The paper's loop as the issue states it: 500 Sobol candidates with illegal ones
        dropped, the isotropic 50 px object prior, SSUP's mental noise, and only real outcomes
        added to the GP.

        Args:
            overrides: Fields to change from that configuration.
        """
        base = dict(num_candidates=500, prior_candidates=0, candidate_snap=0.0,
                    prior=ObjectPrior(), noise=NoiseParams(), learn_from_mental=False,
                    first_mental_rounds=None, act_threshold=math.inf, settle=None)
        return cls(**{**base, **overrides})

    def _first_rounds(self) -> tuple:
        first = self.first_mental_rounds
        return first if isinstance(first, tuple) else () if first is None else (first,)

    def rounds(self, attempt: int) -> int:
        r"""Rounds of mental simulation before ``attempt`` (1-based): ``first_mental_rounds``
        in turn, then ``mental_rounds``."""
        schedule = self._first_rounds()
        return schedule[attempt - 1] if attempt <= len(schedule) else self.mental_rounds

    def __post_init__(self) -> None:
        for name in ("num_prior", "prior_samples", "num_candidates", "num_top",
                     "mental_samples", "effect_jobs", "local_centres", "mental_rounds",
                     "confirm_samples"):
            if getattr(self, name) < 1:
                raise ValueError(f"CausalPIKConfig.{name} must be >= 1")
        for name in ("candidate_snap", "prior_candidates", "local_candidates", "local_sigma",
                     "confirm_top"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"CausalPIKConfig.{name} must be finite and >= 0, got {value!r}")
        if self.scene_pool is not None and self.scene_pool < self.mental_samples:
            raise ValueError(f"CausalPIKConfig.scene_pool must be None or >= mental_samples "
                             f"({self.mental_samples}), got {self.scene_pool!r}")
        if isinstance(self.first_mental_rounds, (list, tuple)):
            self.first_mental_rounds = tuple(self.first_mental_rounds)
        if not all(isinstance(r, int) and not isinstance(r, bool) and r >= 1
                   for r in self._first_rounds()):
            raise ValueError(f"CausalPIKConfig.first_mental_rounds must be None, an integer "
                             f">= 1 or a sequence of them, got {self.first_mental_rounds!r}")
        self.settle = SettleRule.coerce(self.settle, "CausalPIKConfig.settle")
        if self.choose_by not in ("mental", "posterior"):
            raise ValueError(f"CausalPIKConfig.choose_by must be 'mental' or 'posterior', "
                             f"got {self.choose_by!r}")
        if not (self.beta >= 0 and math.isfinite(self.beta)):
            raise ValueError("CausalPIKConfig.beta must be finite and non-negative")


@dataclass
class _State:
    """What one episode knows."""

    puzzle: Puzzle
    space: ActionSpace
    mental: MentalSimulator
    effects: SimulatorEffects | None
    train_X: Tensor
    train_Y: Tensor
    prior_actions: list[Action]
    prior_scores: list[float]
    tried: set[Action] = field(default_factory=set)
    rows: list[tuple[Action, bool]] = field(default_factory=list)  # per row: action, real?
    cand_actions: list[Action] = field(default_factory=list)
    cand_X: Tensor | None = None
    mental_calls: int = 0
    rounds: int = 0  # rounds of mental simulation so far
    hyper: dict[str, Tensor] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)

    def tick(self, phase: str, start: float) -> float:
        now = time.perf_counter()
        self.timings[phase] = self.timings.get(phase, 0.0) + now - start
        return now


class BOAgent:
    r"""The shared Bayesian-optimisation loop; subclasses provide :meth:`make_model`.

    Args:
        config: The loop's numbers (default :class:`CausalPIKConfig`).
    """

    name = "bo"
    uses_effects = False

    def __init__(self, config: CausalPIKConfig | None = None) -> None:
        self.config = config if config is not None else CausalPIKConfig()

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.config!r})"

    # ---------------------------------------------------------------- the model
    def make_model(self, train_X: Tensor, train_Y: Tensor, effects: SimulatorEffects | None,
                   likelihood: GaussianLikelihood | None = None) -> Model:
        r"""A GP on ``n x d`` encoded actions and ``n x 1`` scores.

        Args:
            train_X: ``n x d`` encoded actions.
            train_Y: ``n x 1`` scores.
            effects: The episode's effect model (``None`` unless :attr:`uses_effects`).
            likelihood: A likelihood to use instead of the model's default (robust retry).
        """
        raise NotImplementedError

    def _fit(self, state: _State, robust: bool) -> Model:
        c = self.config
        model = fit_model(lambda X, Y, likelihood: self.make_model(X, Y, state.effects,
                                                                   likelihood),
                          state.train_X, state.train_Y, robust=robust, jitter=c.jitter,
                          min_noise=c.robust_min_noise,
                          warm_state=state.hyper if c.warm_start else None)
        if not robust:
            state.hyper = {k: v.detach().clone() for k, v in model.named_parameters()}
        return model

    def _acquisition(self, state: _State, robust: bool) -> Tensor:
        r"""UCB values of the ``m`` candidates (``m``), fitting the model first."""
        with robust_retry(robust, self.config.jitter):
            t = time.perf_counter()
            model = self._fit(state, robust)
            t = state.tick("fit", t)
            acq = UpperConfidenceBound(model, beta=self.config.beta)
            with torch.no_grad():
                values = acq(state.cand_X.unsqueeze(-2))
            state.tick("ucb", t)
        if not torch.isfinite(values).all():
            raise NumericalTrouble("non-finite acquisition values")
        return values

    # ---------------------------------------------------------------- mental simulation
    def _mental_score(self, state: _State, action: Action, seeds: list[int]) -> float:
        t = time.perf_counter()
        state.mental_calls += len(seeds)
        value = mental_score(state.puzzle, state.mental, action, seeds, self.config.counterfactual)
        state.tick("mental", t)
        return value

    def _fallback(self, state: _State, rng: np.random.Generator) -> Action:
        r"""The best untried prior action by mental score (drawing more prior actions if all
        were tried)."""
        c = self.config
        while True:
            best = [(s, i) for i, (a, s) in enumerate(zip(state.prior_actions,
                                                          state.prior_scores, strict=True))
                    if a not in state.tried]
            if best:
                return state.prior_actions[max(best)[1]]
            for a in c.prior.sample_many(state.puzzle, c.num_prior, rng):
                state.prior_actions.append(a)
                state.prior_scores.append(self._mental_score(
                    state, a, list(range(c.prior_samples))))

    def _new_candidates(self, state: _State, seed: int, round_: int,
                        rng: np.random.Generator) -> None:
        c = self.config
        skip = round_ * c.num_candidates if c.refresh_candidates else 0
        actions, X = state.space.sobol_candidates(c.num_candidates, seed=seed, skip=skip,
                                                  snap=c.candidate_snap)
        if c.prior_candidates:
            extra = c.prior.sample_batch(state.puzzle, c.prior_candidates, rng)
            actions = actions + extra
            X = torch.cat([X, state.space.encode(extra)])
        state.cand_actions, state.cand_X = [], X[:0]
        self._extend_candidates(state, actions, X)

    @staticmethod
    def _extend_candidates(state: _State, actions: list[Action], X: Tensor) -> None:
        r"""Add candidates to the pool, simulating their effects ahead of use."""
        if state.effects is not None and len(actions):
            t = time.perf_counter()
            state.effects.prefetch(X)
            state.tick("effects", t)
        state.cand_actions = state.cand_actions + actions
        state.cand_X = torch.cat([state.cand_X, X])

    def _add_local_candidates(self, state: _State, rng: np.random.Generator) -> None:
        r"""Add ``local_candidates`` perturbations of the best training actions to the pool."""
        c = self.config
        best = np.argsort(-state.train_Y.squeeze(-1).numpy(), kind="stable")[:c.local_centres]
        centres = [state.rows[i][0] for i in best]
        picks = rng.integers(len(centres), size=c.local_candidates)
        offsets = rng.normal(0.0, c.local_sigma, size=(c.local_candidates, 2))
        drawn = [Action(centres[k].tool, centres[k].x + dx, centres[k].y + dy)
                 for k, (dx, dy) in zip(picks, offsets, strict=True)]
        new = [a for a in state.space.snap(drawn, c.candidate_snap) if a is not None]
        if new:
            self._extend_candidates(state, new, state.space.encode(new))

    def _decide(self, state: _State, attempt: int, rng: np.random.Generator,
                notes: list[str]) -> Action:
        c = self.config
        if c.local_candidates:
            self._add_local_candidates(state, rng)
        best: tuple[float, Action] | None = None
        simulated: set[Action] = set()
        rounds = c.rounds(attempt)
        for round_ in range(rounds):
            keep = [i for i, a in enumerate(state.cand_actions)
                    if a not in state.tried and a not in simulated]
            if not keep:
                if best is None:
                    notes.append(f"attempt {attempt}: no untried candidate; prior fallback")
                    return self._fallback(state, rng)
                break
            top = self._top_by_ucb(state, keep, attempt, rng, notes)
            if top is None:
                if best is not None:
                    break
                action = self._fallback(state, rng)
                notes.append(f"attempt {attempt}: fallback to best prior action {action}")
                return action
            seeds = self._round_seeds(state, attempt, round_)
            scores = [self._mental_score(state, a, seeds) for a in top]
            if c.confirm_top:
                k = _round_index(attempt, round_)
                extra = [20_000 + k * c.confirm_samples + j for j in range(c.confirm_samples)]
                n0, n1 = c.mental_samples, c.confirm_samples
                for i in np.argsort(-np.asarray(scores), kind="stable")[:c.confirm_top]:
                    more = self._mental_score(state, top[i], extra)
                    scores[i] = (n0 * scores[i] + n1 * more) / (n0 + n1)
            simulated.update(top)
            i = int(np.argmax(scores))  # ties: the higher UCB
            if best is None or scores[i] > best[0]:
                best = (scores[i], top[i])
            if c.learn_from_mental:
                self._add_data(state, top, scores)
            if best[0] >= c.act_threshold:
                break
        if c.choose_by == "posterior" and c.learn_from_mental and len(simulated) > 1:
            chosen = self._best_posterior_mean(state, list(simulated))
            if chosen is not None:
                return chosen
        return best[1]

    def _round_seeds(self, state: _State, attempt: int, round_: int) -> list[int]:
        r"""The noise samples of one round of mental simulation: the next ``mental_samples``
        of the episode's ``scene_pool`` in turn, or (no pool) fresh ones per round."""
        c = self.config
        if c.scene_pool:
            start, state.rounds = state.rounds * c.mental_samples, state.rounds + 1
            return [10_000 + (start + j) % c.scene_pool for j in range(c.mental_samples)]
        return [10_000 + _round_index(attempt, round_) * c.mental_samples + j
                for j in range(c.mental_samples)]

    def _top_by_ucb(self, state: _State, keep: list[int], attempt: int,
                    rng: np.random.Generator, notes: list[str]) -> list[Action] | None:
        r"""The ``num_top`` candidates among ``keep`` with the highest UCB (fitting the GP,
        with the robust retry); ``None`` if both fits failed."""
        for robust in (False, True):
            try:
                values = self._acquisition(state, robust)
                break
            except NUMERICAL_ERRORS as err:
                stage = "robust retry" if robust else "fit"
                notes.append(f"attempt {attempt}: GP {stage} failed "
                             f"({type(err).__name__}: {str(err)[:120]})")
        else:
            return None
        # Highest UCB first; ties (e.g. every candidate whose effects are all zero looks the
        # same to the Causal-PIK kernel) are broken at random, not by Sobol order.
        ucb = np.round(values[keep].double().numpy(), 9)
        ranked = np.lexsort((rng.random(len(keep)), -ucb))[:self.config.num_top]
        return [state.cand_actions[keep[i]] for i in ranked]

    def _best_posterior_mean(self, state: _State, actions: list[Action]) -> Action | None:
        r"""The action with the highest GP posterior mean, on the data so far (mental estimates
        included) and the last fitted hyperparameters; ``None`` on numerical trouble."""
        t = time.perf_counter()
        try:
            with _quiet():
                model = self.make_model(state.train_X, state.train_Y, state.effects)
                if state.hyper:
                    model.load_state_dict(state.hyper, strict=False)
                model.eval()
                with torch.no_grad():
                    mean = model.posterior(state.space.encode(actions)).mean.squeeze(-1)
        except NUMERICAL_ERRORS:
            return None
        finally:
            state.tick("posterior", t)
        if not torch.isfinite(mean).all():
            return None
        return actions[int(torch.argmax(mean))]

    @staticmethod
    def _add_data(state: _State, actions: list[Action], scores: list[float],
                  real: bool = False) -> None:
        r"""Append training data; a real outcome replaces imagined ones of the same action."""
        if real:
            keep = [i for i, (a, r) in enumerate(state.rows) if r or a not in actions]
            if len(keep) < len(state.rows):
                state.rows = [state.rows[i] for i in keep]
                state.train_X, state.train_Y = state.train_X[keep], state.train_Y[keep]
        state.rows += [(a, real) for a in actions]
        state.train_X = torch.cat([state.train_X, state.space.encode(actions)])
        state.train_Y = torch.cat([state.train_Y,
                                   state.train_Y.new_tensor(scores).unsqueeze(-1)])

    # ---------------------------------------------------------------- the episode
    def solve(self, puzzle: Puzzle, max_attempts: int = 10, seed: int = 0) -> Episode:
        r"""Try to solve ``puzzle`` in at most ``max_attempts`` real attempts.

        Args:
            puzzle: The puzzle.
            max_attempts: Real attempts allowed.
            seed: Seeds the prior, the candidates, the mental simulator and torch (forked, so
                the caller's global torch generator is left untouched).

        Returns:
            The episode; it stops at the first success.
        """
        threads = torch.get_num_threads()
        try:
            if self.config.torch_threads is not None:
                torch.set_num_threads(self.config.torch_threads)
            with torch.random.fork_rng():
                torch.manual_seed(seed)
                return self._solve(puzzle, max_attempts, seed)
        finally:
            torch.set_num_threads(threads)

    def _solve(self, puzzle: Puzzle, max_attempts: int, seed: int) -> Episode:
        c = self.config
        episode = Episode(self.name, puzzle.name, seed, max_attempts)
        watch = Stopwatch()
        rng = np.random.default_rng(seed)
        space = VTActionSpace(puzzle)
        effects = None
        if self.uses_effects:
            effects = CachedEffects(make_effect_model(
                "simulator", puzzle, space, params=c.effect_params, seed=seed,
                noise=c.effect_noise, n_jobs=c.effect_jobs))
        mental = MentalSimulator(puzzle, c.noise, seed=seed, settle=c.settle,
                                 condition_on_baseline=c.counterfactual)
        state = _State(puzzle, space, mental, effects, torch.zeros(0, space.dim,
                       dtype=space.dtype), torch.zeros(0, 1, dtype=space.dtype), [], [])

        prior = c.prior.sample_many(puzzle, c.num_prior, rng)
        prior_scores = [self._mental_score(state, a, list(range(c.prior_samples)))
                        for a in prior]
        state.prior_actions, state.prior_scores = list(prior), list(prior_scores)
        self._add_data(state, list(prior), prior_scores)
        self._new_candidates(state, seed, 0, rng)
        episode.notes.append(f"prior: {len(prior)} actions, best mental score "
                             f"{max(prior_scores):.3f}; candidates: {len(state.cand_actions)} "
                             f"legal of {c.num_candidates} Sobol points"
                             + (f" + {c.prior_candidates} from the prior"
                                if c.prior_candidates else ""))

        illegal = 0
        while len(episode.attempts) < max_attempts:
            attempt = len(episode.attempts) + 1
            if c.refresh_candidates and attempt > 1:
                self._new_candidates(state, seed, attempt - 1, rng)
            action = self._decide(state, attempt, rng, episode.notes)
            decision_time = watch.lap()
            episode.notes.append(f"attempt {attempt}: {decision_time:.3f} s (" + ", ".join(
                f"{k} {v:.3f}" for k, v in state.timings.items()) + ")")
            state.timings.clear()
            state.tried.add(action)
            rollout = puzzle.run(action)
            if not rollout.legal:  # the fast legality check let it through; not an attempt
                illegal += 1
                episode.notes.append(f"attempt {attempt}: {action} is illegal; not counted")
                if illegal > 10 * max_attempts:
                    episode.notes.append("too many illegal actions; giving up")
                    break
                continue
            value = score(puzzle, rollout)
            x = space.encode_one(action)
            if effects is not None:
                effects.override(x, effects.model.effects_of_rollout(rollout))
            self._add_data(state, [action], [value], real=True)
            episode.attempts.append(Attempt(action.tool, action.x, action.y, rollout.solved,
                                            value, decision_time))
            watch.lap()  # the real rollout is not decision time
            if rollout.solved:
                break
        episode.notes.append(f"mental rollouts: {state.mental_calls}"
                             + (f"; effect simulations: {effects.model.simulations}"
                                if effects is not None else ""))
        return episode


class CausalPIKAgent(BOAgent):
    r"""Causal-PIK: the loop with ``SingleTaskGP`` on ``ScaleKernel(PhysicsInformedKernel)``.

    Args:
        config: The loop's numbers (default :class:`CausalPIKConfig`).
    """

    name = "causal-pik"
    uses_effects = True

    def make_model(self, train_X: Tensor, train_Y: Tensor, effects: SimulatorEffects | None,
                   likelihood: GaussianLikelihood | None = None) -> Model:
        if effects is None:
            raise ValueError("Causal-PIK needs an effect model")
        kernel = ScaleKernel(PhysicsInformedKernel(effects, variant=self.config.kernel_variant))
        return SingleTaskGP(train_X, train_Y, likelihood=likelihood, covar_module=kernel,
                            input_transform=None)


class RBFBOAgent(BOAgent):
    r"""The RBF-kernel ablation: the loop with botorch's ``MixedSingleTaskGP(cat_dims=[2])``
    (RBF over the normalised position, categorical kernel over the tool).

    Args:
        config: The loop's numbers (default :class:`CausalPIKConfig`; the kernel and effect
            fields are unused).
    """

    name = "rbf-bo"
    uses_effects = False

    def make_model(self, train_X: Tensor, train_Y: Tensor, effects: SimulatorEffects | None,
                   likelihood: GaussianLikelihood | None = None) -> Model:
        return MixedSingleTaskGP(train_X, train_Y, cat_dims=[2], likelihood=likelihood)


def paper_causal_pik(config: CausalPIKConfig | None = None) -> CausalPIKAgent:
    r"""Causal-PIK with the paper's loop (:meth:`CausalPIKConfig.paper`) unless ``config``."""
    return CausalPIKAgent(config if config is not None else CausalPIKConfig.paper())


def paper_rbf(config: CausalPIKConfig | None = None) -> RBFBOAgent:
    r"""The RBF ablation with the paper's loop (:meth:`CausalPIKConfig.paper`) unless
    ``config``."""
    return RBFBOAgent(config if config is not None else CausalPIKConfig.paper())


def main(argv: list[str] | None = None) -> None:
    r"""Run the agents on a few levels and print success and decision times.

    ``python -m pik_kernel.agents.causal_pik Basic Catapult Unbox --seeds 0 1 2`` (runpy's
    warning that the module is already imported by the package is harmless).
    """
    import argparse

    from puzzles.families.vt.library import load_puzzle

    parser = argparse.ArgumentParser(description="Causal-PIK and RBF-BO on a few levels.")
    parser.add_argument("levels", nargs="+")
    parser.add_argument("--agents", nargs="+", default=["causal-pik", "rbf-bo"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--attempts", type=int, default=10)
    args = parser.parse_args(argv)
    agents = {a.name: a for a in (CausalPIKAgent(), RBFBOAgent())}
    for level in args.levels:
        puzzle = load_puzzle(level)
        for name in args.agents:
            times, first, later, used = [], [], [], []
            for seed in args.seeds:
                ep = agents[name].solve(puzzle, args.attempts, seed)
                dts = [a.decision_time for a in ep.attempts]
                times += dts
                first += dts[:1]
                later += dts[1:]
                used.append(ep.attempts_to_solve)
            solved = sum(u is not None for u in used)
            later_txt = f"{np.median(later):.3f}" if later else "-"
            print(f"{level:14s} {name:11s} solved {solved}/{len(used)} attempts-to-solve {used}"
                  f" | median decision {np.median(times):.3f} s (n={len(times)}); "
                  f"first {np.median(first):.3f} s, later {later_txt} s", flush=True)


if __name__ == "__main__":
    main()
