r"""Causal-PIK (Parés-Morlans et al., ICML 2025): Bayesian optimisation over actions with a GP
whose kernel compares actions by their causal effects, and the RBF-kernel ablation.

Both agents share one loop (the paper's Algorithm 1); only the GP differs. The numbers are
:class:`~pik_kernel.agents.bo_config.CausalPIKConfig`.

1. **Prior.** ``num_prior`` actions are drawn from the action prior (SSUP's object prior
   for tool placements) and scored (:func:`puzzles.score.score`) in the noisy mental
   simulator (:class:`puzzles.noise.MentalSimulator`, ``prior_samples`` noisy rollouts each,
   mean score). They are not attempts; they are the GP's first training data.
2. **Candidates.** ``num_candidates`` actions are drawn from a scrambled Sobol sequence over the
   puzzle's action space, and ``prior_candidates`` from the prior; illegal ones are snapped to
   a legal one nearby or dropped
   (:meth:`~pik_kernel.action_space.TensorActionSpace.sobol_candidates`). The set is drawn once
   per episode, so the effects of the candidates are computed once (the dominant cost) and
   every later decision only looks them up.
3. **Per attempt.** For up to ``rounds(attempt)`` rounds: fit the GP to all data
   (``fit_gpytorch_mll``; BoTorch's default outcome standardisation), evaluate
   ``UpperConfidenceBound(model, beta)`` on the candidates neither tried nor simulated yet,
   simulate the ``num_top`` best in the noisy mental simulator (``mental_samples`` rollouts
   each, on common noise samples), and with ``learn_from_mental`` add the estimates to the
   data; stop early once an estimate reaches ``act_threshold``. Execute the best mean simulated
   score. The real score joins the data (replacing imagined ones of the same action); for
   Causal-PIK the executed action's effects are taken from its real rollout.

The Causal-PIK GP is ``SingleTaskGP(X, Y, covar_module=ScaleKernel(PhysicsInformedKernel(E)))``
with no input transform (the kernel looks only at effects). Its effect model ``E`` comes from
the effects registry (``EffectsConfig.model``; by default ``"learned"``, the frozen dynamics
network of the puzzle's family, :class:`~pik_kernel.effects.network.NetworkEffects`;
``"simulator"``, one fixed noisy scene, is the oracle), cached per action row. The
ablation is BoTorch's ``MixedSingleTaskGP`` over the unit encoding, its categorical columns
(the tool) given by the action space.

Numerical trouble never aborts a run. A failed fit or posterior (linear-algebra errors,
``NotPSDError``, ``NanError``, ``ModelFittingError``, non-finite acquisition values) is retried
once with ``cholesky_jitter(jitter)`` and a noise floor ``robust_min_noise``; if that fails too,
the attempt falls back to the best-scoring (in mental simulation) untried prior action. Every
such event is logged in :attr:`~pik_kernel.episode.Episode.notes`.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import torch
from botorch.acquisition import UpperConfidenceBound
from botorch.models import MixedSingleTaskGP, SingleTaskGP
from botorch.models.model import Model
from gpytorch.kernels import ScaleKernel
from gpytorch.likelihoods import GaussianLikelihood
from torch import Tensor

from pik_kernel.action_space import TensorActionSpace
from pik_kernel.agents.base import BaseAgent
from pik_kernel.agents.bo_config import CausalPIKConfig
from pik_kernel.effects import CachedEffects, make_effect_model
from pik_kernel.gp import NUMERICAL_ERRORS, fit_model, robust_retry
from pik_kernel.kernels import PhysicsInformedKernel
from puzzles.noise import MentalSimulator
from puzzles.puzzle import Puzzle
from puzzles.rollout import Rollout
from puzzles.score import mental_score

__all__ = ["BOAgent", "CausalPIKAgent", "CausalPIKConfig", "NumericalTrouble", "RBFBOAgent",
           "fast_causal_pik", "paper_causal_pik", "paper_rbf", "paper_reading_causal_pik"]

def _round_index(attempt: int, round_: int) -> int:
    """A distinct index per (attempt, round) of mental simulation, for fresh noise seeds."""
    return attempt if round_ == 0 else 1_000 * attempt + round_


class NumericalTrouble(ValueError):
    """The GP produced non-finite values."""


@dataclass
class _State:
    """What one episode knows."""

    puzzle: Puzzle
    space: TensorActionSpace
    mental: MentalSimulator
    effects: CachedEffects | None
    prior: Any
    train_X: Tensor
    train_Y: Tensor
    prior_actions: list[Any] = field(default_factory=list)
    prior_scores: list[float] = field(default_factory=list)
    tried: set[Any] = field(default_factory=set)
    imagined: dict[Any, float] = field(default_factory=dict)  # action: latest mental score
    rows: list[tuple[Any, bool]] = field(default_factory=list)  # per row: action, real?
    cand_actions: list[Any] = field(default_factory=list)
    cand_X: Tensor | None = None
    mental_calls: int = 0
    rounds: int = 0  # rounds of mental simulation so far
    hyper: dict[str, Tensor] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    seed: int = 0

    def tick(self, phase: str, start: float) -> float:
        now = time.perf_counter()
        self.timings[phase] = self.timings.get(phase, 0.0) + now - start
        return now


class BOAgent(BaseAgent):
    r"""The shared Bayesian-optimisation loop; subclasses provide :meth:`make_model`.

    Args:
        config: The loop's numbers (default :class:`CausalPIKConfig`).
    """

    name = "bo"
    uses_effects = False

    def __init__(self, config: CausalPIKConfig | None = None) -> None:
        self.config = config if config is not None else CausalPIKConfig()
        if not isinstance(self.config, CausalPIKConfig):
            raise ValueError(f"config must be a CausalPIKConfig, got {self.config!r}")

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.config!r})"

    # ---------------------------------------------------------------- the model
    def make_model(self, train_X: Tensor, train_Y: Tensor, effects: CachedEffects | None,
                   likelihood: GaussianLikelihood | None = None,
                   space: TensorActionSpace | None = None) -> Model:
        r"""A GP on ``n x d`` encoded actions and ``n x 1`` scores.

        Args:
            train_X: ``n x d`` encoded actions.
            train_Y: ``n x 1`` scores.
            effects: The episode's effect model (``None`` unless :attr:`uses_effects`).
            likelihood: A likelihood to use instead of the model's default (robust retry).
            space: The episode's action space (its categorical columns).
        """
        raise NotImplementedError

    def _fit(self, state: _State, robust: bool) -> Model:
        gp = self.config.gp
        model = fit_model(lambda X, Y, likelihood: self.make_model(X, Y, state.effects,
                                                                   likelihood, state.space),
                          state.train_X, state.train_Y, robust=robust, jitter=gp.jitter,
                          min_noise=gp.robust_min_noise, warm_state=state.hyper,
                          closed_form=gp.gradients == "closed-form")
        if not robust:
            state.hyper = {k: v.detach().clone() for k, v in model.named_parameters()}
        return model

    def _acquisition(self, state: _State, robust: bool, attempt: int) -> Tensor:
        r"""UCB values of the ``m`` candidates (``m``), fitting the model first."""
        with robust_retry(robust, self.config.gp.jitter):
            t = time.perf_counter()
            model = self._fit(state, robust)
            t = state.tick("fit", t)
            acq = UpperConfidenceBound(model, beta=self.config.deliberation.beta)
            with torch.no_grad():
                values = acq(state.cand_X.unsqueeze(-2))
            state.tick("ucb", t)
        if not torch.isfinite(values).all():
            raise NumericalTrouble("non-finite acquisition values")
        return values

    # ---------------------------------------------------------------- mental simulation
    def _mental_score(self, state: _State, action: Any, seeds: list[int]) -> float:
        t = time.perf_counter()
        state.mental_calls += len(seeds)
        value = mental_score(state.puzzle, state.mental, action, seeds)
        state.imagined[action] = value
        state.tick("mental", t)
        return value

    def _fallback(self, state: _State, rng: np.random.Generator) -> Any:
        r"""The best untried prior action by mental score (drawing more prior actions if all
        were tried)."""
        c = self.config.candidates
        while True:
            best = [(s, i) for i, (a, s) in enumerate(zip(state.prior_actions,
                                                          state.prior_scores, strict=True))
                    if a not in state.tried]
            if best:
                return state.prior_actions[max(best)[1]]
            for a in state.prior.sample_many(state.puzzle, c.num_prior, rng):
                state.prior_actions.append(a)
                state.prior_scores.append(self._mental_score(
                    state, a, list(range(c.prior_samples))))

    def _new_candidates(self, state: _State, seed: int, rng: np.random.Generator,
                        skip: int = 0) -> None:
        c = self.config.candidates
        actions, X = state.space.sobol_candidates(c.num_candidates, seed=seed, snap=c.snap,
                                                  skip=skip)
        if c.prior_candidates:
            extra = state.prior.sample_batch(state.puzzle, c.prior_candidates, rng)
            actions = actions + extra
            X = torch.cat([X, state.space.encode(extra)])
        state.cand_actions, state.cand_X = actions, X
        if state.effects is not None and len(actions):
            t = time.perf_counter()
            state.effects.prefetch(X)  # the candidates' effects, ahead of use
            state.tick("effects", t)

    def _decide_by_ucb(self, state: _State, attempt: int, rng: np.random.Generator,
                       notes: list[str]) -> Any:
        r"""Plain BO: the untried candidate of highest UCB (a random one before any data or
        when both fits fail)."""
        keep = [i for i, a in enumerate(state.cand_actions) if a not in state.tried]
        if not keep:
            notes.append(f"attempt {attempt}: every candidate tried; new Sobol points")
            self._new_candidates(state, state.seed + attempt, rng,
                                 skip=attempt * self.config.candidates.num_candidates)
            keep = [i for i, a in enumerate(state.cand_actions) if a not in state.tried]
        top = self._top_by_ucb(state, keep, attempt, rng, notes) if len(state.rows) else None
        return top[0] if top else state.cand_actions[keep[int(rng.integers(len(keep)))]]

    def _best_imagined(self, state: _State) -> tuple[float, Any] | None:
        r"""The untried action of highest mental score so far (``None``: none)."""
        untried = [(s, a) for a, s in state.imagined.items() if a not in state.tried]
        return max(untried, key=lambda sa: sa[0]) if untried else None

    def _decide(self, state: _State, attempt: int, rng: np.random.Generator,
                notes: list[str]) -> Any:
        c = self.config.deliberation
        if not c.simulate:
            return self._decide_by_ucb(state, attempt, rng, notes)
        best = self._best_imagined(state) if c.act_on_imagined else None
        if best is not None and best[0] >= c.act_threshold:
            notes.append(f"attempt {attempt}: imagined solution {best[1]} ({best[0]:.3f})")
            return best[1]
        simulated: set[Any] = set()
        for round_ in range(c.rounds(attempt)):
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
            simulated.update(top)
            i = int(np.argmax(scores))  # ties: the higher UCB
            if best is None or scores[i] > best[0]:
                best = (scores[i], top[i])
            if c.learn_from_mental:
                self._add_data(state, top, scores)
            if best[0] >= c.act_threshold:
                break
        return best[1]

    def _round_seeds(self, state: _State, attempt: int, round_: int) -> list[int]:
        r"""The noise samples of one round of mental simulation: the next ``mental_samples``
        of the episode's ``scene_pool`` in turn, or (no pool) fresh ones per round."""
        n, pool = self.config.deliberation.mental_samples, self.config.mental.scene_pool
        if pool:
            start, state.rounds = state.rounds * n, state.rounds + 1
            return [10_000 + (start + j) % pool for j in range(n)]
        return [10_000 + _round_index(attempt, round_) * n + j for j in range(n)]

    def _top_by_ucb(self, state: _State, keep: list[int], attempt: int,
                    rng: np.random.Generator, notes: list[str]) -> list[Any] | None:
        r"""The ``num_top`` candidates among ``keep`` with the highest UCB (fitting the GP,
        with the robust retry); ``None`` if both fits failed."""
        for robust in (False, True):
            try:
                values = self._acquisition(state, robust, attempt)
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
        ranked = np.lexsort((rng.random(len(keep)), -ucb))[:self.config.deliberation.num_top]
        return [state.cand_actions[keep[i]] for i in ranked]

    @staticmethod
    def _add_data(state: _State, actions: list[Any], scores: list[float],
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
    @contextlib.contextmanager
    def context(self, seed: int) -> Iterator[None]:
        r"""Torch's generator forked and seeded with ``seed`` (the caller's is untouched), and
        ``GPConfig.torch_threads`` threads, for the whole episode."""
        threads = torch.get_num_threads()
        try:
            if self.config.gp.torch_threads is not None:
                torch.set_num_threads(self.config.gp.torch_threads)
            with torch.random.fork_rng():
                torch.manual_seed(seed)
                yield
        finally:
            torch.set_num_threads(threads)

    def begin(self, puzzle: Puzzle, seed: int, notes: list[str]) -> _Deliberation:
        r"""Score the prior's actions mentally and draw the candidates (and their effects)."""
        c = self.config
        rng = np.random.default_rng(seed)
        space = TensorActionSpace(puzzle)
        effects = None
        if self.uses_effects:
            effects = CachedEffects(make_effect_model(
                c.effects.model, puzzle, space, params=c.effects.params, seed=seed,
                **c.effects.factory_options()))
        prior = c.candidates.prior
        if not prior.fits(puzzle.action_space):
            prior = puzzle.action_space.default_prior()
            notes.append(f"{type(c.candidates.prior).__name__} cannot sample "
                         f"{puzzle.action_space!r}; its own prior {type(prior).__name__}")
        state = _State(puzzle, space, c.mental.simulator(puzzle, seed), effects, prior,
                       torch.zeros(0, space.dim, dtype=space.dtype),
                       torch.zeros(0, 1, dtype=space.dtype), seed=seed)
        cc = c.candidates
        actions = prior.sample_many(puzzle, cc.num_prior, rng) if c.deliberation.simulate else []
        scores = [self._mental_score(state, a, list(range(cc.prior_samples))) for a in actions]
        state.prior_actions, state.prior_scores = list(actions), list(scores)
        self._add_data(state, list(actions), scores)
        self._new_candidates(state, seed, rng)
        best = f"best mental score {max(scores):.3f}" if scores else "not imagined"
        notes.append(f"prior: {len(actions)} actions, {best}; "
                     f"candidates: {len(state.cand_actions)} legal of {cc.num_candidates} "
                     "Sobol points" + (f" + {cc.prior_candidates} from the prior"
                                       if cc.prior_candidates else ""))
        return _Deliberation(self, state, rng, notes)


class _Deliberation:
    """One episode of the loop: decide by rounds of GP + mental simulation, learn outcomes."""

    def __init__(self, agent: BOAgent, state: _State, rng: np.random.Generator,
                 notes: list[str]) -> None:
        self.agent, self.state, self.rng, self.notes = agent, state, rng, notes

    def decide(self, attempt: int) -> Any:
        s = self.state
        action = self.agent._decide(s, attempt, self.rng, self.notes)
        imagined = s.imagined.get(action)
        self.notes.append(f"attempt {attempt}: " + ", ".join(
            f"{k} {v:.3f} s" for k, v in s.timings.items()))
        if imagined is not None:
            self.notes.append(f"attempt {attempt}: imagined score {imagined:.3f}")
        s.timings.clear()
        s.tried.add(action)
        return action

    def observe(self, attempt: int, action: Any, rollout: Rollout | None,
                value: float | None) -> None:
        if rollout is None:  # invalid: not an attempt, and never chosen again (tried)
            return
        s = self.state
        if s.effects is not None:
            s.effects.override(s.space.encode_one(action),
                               s.effects.model.effects_of_rollout(rollout))
        self.agent._add_data(s, [action], [value], real=True)

    def finish(self) -> None:
        s = self.state
        self.notes.append(f"mental rollouts: {s.mental_calls}" + (
            _effects_note(s.effects.model) if s.effects else ""))


def _effects_note(model: Any) -> str:
    if hasattr(model, "simulations"):
        return f"; effect simulations: {model.simulations}"
    return f"; effect predictions: {getattr(model, 'predictions', 0)}"


class CausalPIKAgent(BOAgent):
    r"""Causal-PIK: the loop with ``SingleTaskGP`` on ``ScaleKernel(PhysicsInformedKernel)``.

    Args:
        config: The loop's numbers (default :class:`CausalPIKConfig`).
    """

    name = "causal-pik"
    uses_effects = True

    def make_model(self, train_X: Tensor, train_Y: Tensor, effects: CachedEffects | None,
                   likelihood: GaussianLikelihood | None = None,
                   space: TensorActionSpace | None = None) -> Model:
        if effects is None:
            raise ValueError("Causal-PIK needs an effect model")
        kernel = ScaleKernel(PhysicsInformedKernel(effects,
                                                   variant=self.config.gp.kernel_variant))
        return SingleTaskGP(train_X, train_Y, likelihood=likelihood, covar_module=kernel,
                            input_transform=None)


class RBFBOAgent(BOAgent):
    r"""The RBF-kernel ablation: the loop with BoTorch's ``MixedSingleTaskGP`` (RBF over the
    continuous columns of the encoding, a categorical kernel over the categorical ones, e.g.
    the tool).

    Args:
        config: The loop's numbers (default :class:`CausalPIKConfig`; the kernel and effect
            sections are unused).
    """

    name = "rbf-bo"
    uses_effects = False

    def make_model(self, train_X: Tensor, train_Y: Tensor, effects: CachedEffects | None,
                   likelihood: GaussianLikelihood | None = None,
                   space: TensorActionSpace | None = None) -> Model:
        if space is None:
            raise ValueError("the RBF ablation needs the action space (its categorical columns)")
        cat_dims = space.cat_dims
        if not cat_dims:
            return SingleTaskGP(train_X, train_Y, likelihood=likelihood)
        return MixedSingleTaskGP(train_X, train_Y, cat_dims=cat_dims, likelihood=likelihood)


def paper_causal_pik(config: CausalPIKConfig | None = None) -> CausalPIKAgent:
    r"""Causal-PIK with the paper's loop (:meth:`CausalPIKConfig.paper`) unless ``config``."""
    return CausalPIKAgent(config if config is not None else CausalPIKConfig.paper())


def paper_reading_causal_pik(config: CausalPIKConfig | None = None) -> CausalPIKAgent:
    r"""Causal-PIK with our reading of the paper's loop (:meth:`CausalPIKConfig.paper_reading`)
    unless ``config``."""
    return CausalPIKAgent(config if config is not None else CausalPIKConfig.paper_reading())


def fast_causal_pik(config: CausalPIKConfig | None = None) -> CausalPIKAgent:
    r"""Causal-PIK with the cheaper settings of :meth:`CausalPIKConfig.fast` unless
    ``config``."""
    return CausalPIKAgent(config if config is not None else CausalPIKConfig.fast())


def paper_rbf(config: CausalPIKConfig | None = None) -> RBFBOAgent:
    r"""The RBF ablation with the paper's loop (:meth:`CausalPIKConfig.paper`) unless
    ``config``."""
    return RBFBOAgent(config if config is not None else CausalPIKConfig.paper())


def oracle_causal_pik(config: CausalPIKConfig | None = None) -> CausalPIKAgent:
    r"""Causal-PIK whose effects come from the simulator (one fixed noisy scene) instead of the
    dynamics network: the oracle row. ``config``'s effect model is replaced."""
    c = config if config is not None else CausalPIKConfig()
    return CausalPIKAgent(replace(c, effects=replace(c.effects, model="simulator")))
