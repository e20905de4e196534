r"""The configuration of the Bayesian-optimisation loop shared by Causal-PIK and the RBF ablation.

:class:`CausalPIKConfig` is frozen and nested: where candidates come from
(:class:`CandidateConfig`), how each attempt is deliberated (:class:`DeliberationConfig`), the GP
(:class:`GPConfig`), the effect model (:class:`EffectsConfig`) and mental simulation
(:class:`~pik_kernel.agents.mental.MentalConfig`, shared with SSUP). A field is set through its
section: ``CausalPIKConfig.of(candidates={"num_candidates": 64}, mental={"settle": None})``. The
results behind each default are in ``docs/results-history.md`` ("How the defaults were
chosen"); the archived configurations in ``docs/results/MANIFEST.json``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Literal

from pik_kernel.agents.checks import check_choice, check_int, check_real
from pik_kernel.agents.mental import MentalConfig
from pik_kernel.configs import Sectioned, replace_sections
from pik_kernel.effects import EffectParams
from puzzles.actions import UniformPrior
from puzzles.noise import NoiseParams
from puzzles.priors import ObjectPrior

__all__ = ["CandidateConfig", "CausalPIKConfig", "DeliberationConfig", "EffectsConfig",
           "GPConfig"]


def _default_prior() -> ObjectPrior:
    return ObjectPrior(sigma=5.0, mode="extent", snap=60.0)


def _scene_noise_only() -> NoiseParams:
    return replace(NoiseParams(), collision_direction=0.0, collision_elasticity=0.0)


@dataclass(frozen=True)
class CandidateConfig:
    r"""The GP's first data and the candidate actions the acquisition ranks.

    Attributes:
        num_prior: initial actions drawn from ``prior`` and scored mentally (not attempts):
            the GP's first training data.
        prior_samples: noisy mental rollouts per initial action (its score is their mean).
        num_candidates: points of a scrambled Sobol sequence over the whole action space,
            drawn once per episode.
        snap: illegal Sobol points move to a legal action within this distance (the action
            space's rule: onto the nearest surface for tool placements) instead of being
            dropped; 0 drops them.
        prior_candidates: candidates drawn from ``prior`` in addition to the Sobol points, so
            that the acquisition also sees many actions where the prior says useful ones are.
        prior: the action prior (SSUP's :class:`~puzzles.priors.ObjectPrior` for
            tool placements, or :class:`~puzzles.actions.UniformPrior`); on a space it cannot
            sample, the space's own :meth:`~puzzles.actions.ActionSpace.default_prior` is used
            (PHYRE's ball: :class:`~puzzles.families.phyre.priors.BallObjectPrior`).
    """

    num_prior: int = 9
    prior_samples: int = 1
    num_candidates: int = 250
    snap: float = 60.0
    prior_candidates: int = 250
    prior: ObjectPrior | UniformPrior = field(default_factory=_default_prior)

    def __post_init__(self) -> None:
        for name in ("num_prior", "prior_samples", "num_candidates"):
            check_int(f"CandidateConfig.{name}", getattr(self, name))
        check_int("CandidateConfig.prior_candidates", self.prior_candidates, low=0)

        check_real("CandidateConfig.snap", self.snap)


@dataclass(frozen=True)
class DeliberationConfig:
    r"""How the next attempt is chosen: rounds of "fit, rank by UCB, imagine the best".

    Attributes:
        num_top: candidates with the highest UCB simulated mentally per round.
        mental_samples: noisy mental rollouts per simulated candidate (common noise samples
            across the candidates of a round).
        mental_rounds: rounds per attempt; the attempt executes the best mean simulated score
            of all its rounds. 1 is the paper's loop.
        first_mental_rounds: ``mental_rounds`` for the first attempt (``None``: the same), or a
            sequence of them for the first attempts in turn (``(10, 3)``). The first attempt
            weighs most in AUCCESS and its decision already pays for the candidates' effects.
        learn_from_mental: add every mental estimate (action, mean simulated score) to the GP's
            data, as the initial actions are (False: only real outcomes are added).
        act_threshold: stop the rounds as soon as a simulated mean score reaches this (0.99:
            "solved in every simulation"); ``inf`` never stops early.
        beta: UCB exploration weight, ``mean + sqrt(beta) * std`` (BoTorch's convention).
        simulate: imagine at all. ``False`` is plain Bayesian optimisation on real outcomes:
            no prior actions are scored, the first attempt is a uniformly random candidate and
            each later one the untried candidate of highest UCB; the other fields but
            ``beta`` are then unused.
        act_on_imagined: every untried action already imagined (the prior's included) stays
            eligible: an attempt's rounds start from the best of them, and one whose mean
            imagined score reaches ``act_threshold`` is executed at once, without new rounds.
            ``False``: an attempt executes the best of its own rounds.
    """

    num_top: int = 5
    mental_samples: int = 3
    mental_rounds: int = 1
    first_mental_rounds: int | tuple[int, ...] | None = 20
    learn_from_mental: bool = True
    act_threshold: float = 0.99
    beta: float = 2.0
    simulate: bool = True
    act_on_imagined: bool = False

    def __post_init__(self) -> None:
        for name in ("simulate", "act_on_imagined"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"DeliberationConfig.{name} must be True or False, "
                                 f"got {getattr(self, name)!r}")
        for name in ("num_top", "mental_samples", "mental_rounds"):
            check_int(f"DeliberationConfig.{name}", getattr(self, name))
        first = self.first_mental_rounds
        if isinstance(first, list):
            object.__setattr__(self, "first_mental_rounds", tuple(first))
        if not all(isinstance(r, int) and not isinstance(r, bool) and r >= 1
                   for r in self._first_rounds()):
            raise ValueError(f"DeliberationConfig.first_mental_rounds must be None, an integer "
                             f">= 1 or a sequence of them, got {first!r}")
        check_real("DeliberationConfig.beta", self.beta)
        check_real("DeliberationConfig.act_threshold", self.act_threshold, low=-math.inf,
                   finite=False)

    def _first_rounds(self) -> tuple:
        first = self.first_mental_rounds
        return first if isinstance(first, tuple) else () if first is None else (first,)

    def rounds(self, attempt: int) -> int:
        r"""Rounds of mental simulation before ``attempt`` (1-based): ``first_mental_rounds``
        in turn, then ``mental_rounds``."""
        schedule = self._first_rounds()
        return schedule[attempt - 1] if attempt <= len(schedule) else self.mental_rounds


@dataclass(frozen=True)
class GPConfig:
    r"""The Gaussian process and its numerical safety net.

    Attributes:
        kernel_variant: ``"psd"`` or ``"paper"`` (see
            :class:`~pik_kernel.kernels.PhysicsInformedKernel`).
        jitter: Cholesky jitter of the robust retry after a failed fit.
        robust_min_noise: lower bound of the (standardised) noise variance in that retry.
        torch_threads: torch intra-op threads during an episode (restored after); ``None``
            leaves torch's setting. The GP's matrices are tiny, so thread synchronisation costs
            more than it saves: 1.
        gradients: how a fit gets the marginal likelihood's gradient: ``"autograd"`` (torch's
            autograd on the dense loss, bitwise BoTorch's values) or ``"closed-form"``
            (:mod:`pik_kernel.analytic_mll`, for the Causal-PIK GP; the same values to
            rounding, in less time, so the L-BFGS-B steps can differ in the last digits).
            Models it does not cover use autograd.
    """

    kernel_variant: Literal["psd", "paper"] = "psd"
    jitter: float = 1e-3
    robust_min_noise: float = 1e-2
    torch_threads: int | None = 1
    gradients: Literal["autograd", "closed-form"] = "autograd"

    def __post_init__(self) -> None:
        check_choice("GPConfig.kernel_variant", self.kernel_variant, ("psd", "paper"))
        check_real("GPConfig.jitter", self.jitter, strict=True)
        check_real("GPConfig.robust_min_noise", self.robust_min_noise, strict=True)
        check_int("GPConfig.torch_threads", self.torch_threads, allow_none=True)
        check_choice("GPConfig.gradients", self.gradients, ("autograd", "closed-form"))


@dataclass(frozen=True)
class EffectsConfig:
    r"""The effect model the Causal-PIK kernel compares actions by.

    Attributes:
        model: the registered effect model: ``"learned"`` (default: the frozen dynamics
            network, :class:`~pik_kernel.effects.network.NetworkEffects`) or ``"simulator"``
            (each candidate simulated in one fixed noisy scene: the oracle).
        noise: with ``"simulator"``, the noise of that scene (``None``: the exact simulator);
            default SSUP's scene noise with collision noise off, so that a run costs the same
            as an exact one. Unused by the network.
        params: the effect definition (threshold, window, horizon, scale, counterfactual,
            ...): ``None``, the puzzle's family's
            (:func:`~pik_kernel.effects.simulator.family_params`); a dict, fields set over
            that; or a whole :class:`~pik_kernel.effects.simulator.EffectParams`.
        options: further keyword arguments of the model's factory (e.g. a learned model's
            checkpoint); ``noise`` is passed to the simulator only.
    """

    model: str = "learned"
    noise: NoiseParams | None = field(default_factory=_scene_noise_only)
    params: EffectParams | dict[str, Any] | None = None
    options: dict[str, Any] = field(default_factory=dict)

    def factory_options(self) -> dict[str, Any]:
        r"""The keyword arguments of :func:`~pik_kernel.effects.make_effect_model` beyond the
        puzzle, space, params and seed."""
        return {**({"noise": self.noise} if self.model == "simulator" else {}), **self.options}


@dataclass(frozen=True)
class CausalPIKConfig(Sectioned):
    r"""Every number of the Bayesian-optimisation loop (shared by Causal-PIK and RBF-BO).

    The defaults depart from the paper's loop (:meth:`paper`) where the paper leaves room: half
    the candidates come from the object prior and are snapped onto surfaces, every mental
    estimate joins the GP's data, the first attempt deliberates for up to 20 rounds, and mental
    rollouts stop once their bodies are still (``docs/results-history.md`` has the measurements).

    Attributes:
        candidates: initial data and candidates (:class:`CandidateConfig`).
        deliberation: the rounds before each attempt (:class:`DeliberationConfig`).
        gp: the GP (:class:`GPConfig`).
        effects: the effect model (:class:`EffectsConfig`, Causal-PIK only).
        mental: mental simulation (:class:`~pik_kernel.agents.mental.MentalConfig`).
    """

    candidates: CandidateConfig = field(default_factory=CandidateConfig)
    deliberation: DeliberationConfig = field(default_factory=DeliberationConfig)
    gp: GPConfig = field(default_factory=GPConfig)
    effects: EffectsConfig = field(default_factory=EffectsConfig)
    mental: MentalConfig = field(default_factory=MentalConfig)

    @classmethod
    def paper(cls, **sections: Any) -> CausalPIKConfig:
        r"""The paper's loop: 500 Sobol candidates with illegal ones dropped, the isotropic
        50 px object prior, SSUP's mental noise run to the time limit, one round per attempt,
        and only real outcomes added to the GP.

        Args:
            sections: sections to change from that configuration (as for :meth:`of`).
        """
        paper = replace_sections(cls(), {
            "candidates": {"num_candidates": 500, "prior_candidates": 0, "snap": 0.0,
                           "prior": ObjectPrior()},
            "deliberation": {"learn_from_mental": False, "first_mental_rounds": None,
                             "act_threshold": math.inf},
            "mental": {"noise": NoiseParams(), "settle": None}})
        return replace_sections(paper, sections)

    @classmethod
    def paper_reading(cls, **sections: Any) -> CausalPIKConfig:
        r"""Our reading of what the paper's loop must have done to reach its published score:
        :meth:`paper` where the paper states a number (its 500 Sobol candidates with illegal
        ones dropped, the isotropic object prior, SSUP's mental noise, the 5 best candidates
        simulated),
        with the defaults' deliberation where its text is silent: every mental estimate joins
        the GP's data, the first attempt deliberates for up to 20 rounds and stops at a
        candidate that solved in all its imagined worlds, and settled rollouts stop. The
        evidence is the ablation ladder in ``docs/results-history.md``.

        Args:
            sections: sections to change from that configuration (as for :meth:`of`).
        """
        defaults = cls()
        reading = cls.paper(
            deliberation={"learn_from_mental": True,
                          "first_mental_rounds": defaults.deliberation.first_mental_rounds,
                          "act_threshold": defaults.deliberation.act_threshold},
            mental={"settle": defaults.mental.settle})
        return replace_sections(reading, sections)

    @classmethod
    def fast(cls, **sections: Any) -> CausalPIKConfig:
        r"""The defaults with two cheaper options: imagined physics in steps twice as long
        (``mental.substep_factor=2``) and the GP fits' closed-form gradients
        (``gp.gradients="closed-form"``). The agent then imagines a coarser world than the
        real one, and its fits part from autograd's in the last digits, so its actions are
        not the defaults' (``docs/results-history.md`` compares the two).

        Args:
            sections: sections to change from that configuration (as for :meth:`of`).
        """
        fast = cls.of(mental={"substep_factor": 2}, gp={"gradients": "closed-form"})
        return replace_sections(fast, sections)

    def __post_init__(self) -> None:
        pool = self.mental.scene_pool
        if pool is not None and pool < self.deliberation.mental_samples:
            raise ValueError(f"MentalConfig.scene_pool must be None or >= mental_samples "
                             f"({self.deliberation.mental_samples}), got {pool!r}")
