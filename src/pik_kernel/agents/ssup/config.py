r"""SSUP's configuration: where candidates come from, how long each decision imagines, the
policy's updates, and mental simulation (the section shared with Causal-PIK).

:class:`SSUPConfig` is frozen and nested (:class:`SamplingConfig`, :class:`SSUPDeliberation`,
:class:`PolicyConfig`, :class:`~pik_kernel.agents.mental.MentalConfig`); a field is set through
its section (:meth:`SSUPConfig.of`). The first attempt's default budget is derived from
Causal-PIK's (:func:`matched_first_budget`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

from pik_kernel.agents.bo_config import CausalPIKConfig
from pik_kernel.agents.checks import check_choice, check_int, check_real
from pik_kernel.agents.mental import MentalConfig
from pik_kernel.configs import Sectioned, replace_sections
from puzzles.noise import NoiseParams
from puzzles.priors import MODES as PRIOR_MODES
from puzzles.priors import WEIGHTS as PRIOR_WEIGHTS

__all__ = ["REWARDS", "VT_TOOLS", "PolicyConfig", "SSUPConfig", "SSUPDeliberation",
           "SamplingConfig", "causal_pik_first_rollouts", "matched_first_budget"]


@dataclass(frozen=True)
class SamplingConfig:
    r"""Where SSUP's candidates come from.

    Attributes:
        num_prior_per_category: prior samples per category (tool) simulated to initialise the
            policy (the paper initialises with a few per tool); Causal-PIK's ``num_prior``
            counts its initial prior actions in all.
        epsilon: probability that a candidate comes from the prior instead of the policy
            (epsilon-greedy exploration).
        prior_mode: shape of :class:`~puzzles.priors.ObjectPrior` (tool
            placements; another space uses its own prior and ignores this and
            ``prior_sigma``): ``"band"``
            (Gaussian in ``x`` around a dynamic object, uniform in ``y``: the shape the
            reference SSUP runs imply), ``"gaussian"`` (isotropic) or ``"extent"``.
        prior_sigma: standard deviation (px) of the prior's Gaussian: about an object's
            half-width.
        snap: an illegal draw moves to a legal action within this distance (the action
            space's rule) instead of being redrawn; 0 redraws.
        retry_radius: candidates of the same category within this distance (px, across the
            continuous values in pixels: :meth:`~puzzles.actions.ActionSpace.pixel_size`) of
            a failed real attempt are redrawn, not simulated: the real world is deterministic,
            so such a placement is already known to fail. 0 disables it.
        max_policy_tries: draws of a legal action from the policy before falling back to the
            prior.
        prior_weights: how the prior picks its object: ``"uniform"`` or ``"area"`` (in
            proportion to the object's area; :class:`~puzzles.priors.ObjectPrior`).
        prior_keep_choice: an illegal prior draw redraws only its position, around the same
            object, on the same side, with the same tool (``ObjectPrior.keep_choice``).
    """

    num_prior_per_category: int = 3
    epsilon: float = 0.3
    prior_mode: str = "band"
    prior_sigma: float = 25.0
    snap: float = 0.0
    retry_radius: float = 10.0
    max_policy_tries: int = 50
    prior_weights: str = "uniform"
    prior_keep_choice: bool = False

    def __post_init__(self) -> None:
        check_choice("SSUPConfig.prior_weights", self.prior_weights, PRIOR_WEIGHTS)
        check_int("SSUPConfig.num_prior_per_category", self.num_prior_per_category, low=0)
        check_int("SSUPConfig.max_policy_tries", self.max_policy_tries)
        check_real("SSUPConfig.epsilon", self.epsilon, 0, 1)
        check_choice("SSUPConfig.prior_mode", self.prior_mode, PRIOR_MODES)
        check_real("SSUPConfig.prior_sigma", self.prior_sigma, strict=True)
        check_real("SSUPConfig.snap", self.snap)
        check_real("SSUPConfig.retry_radius", self.retry_radius)


REWARDS = ("score", "published")

VT_TOOLS = 3
"""Categories (tools) of a Virtual Tools level: the level kind :func:`matched_first_budget`
matches Causal-PIK's budget on."""


def causal_pik_first_rollouts(config: CausalPIKConfig) -> int:
    r"""Noisy mental rollouts Causal-PIK with ``config`` runs before its first attempt if no
    round stops early: its prior actions' (``num_prior * prior_samples``) and its first
    attempt's rounds' (``rounds(1) * num_top * mental_samples``)."""
    c, d = config.candidates, config.deliberation
    return c.num_prior * c.prior_samples + d.rounds(1) * d.num_top * d.mental_samples


def matched_first_budget(causal_pik: CausalPIKConfig | None = None,
                         sampling: SamplingConfig | None = None,
                         mental_samples: int | None = None, categories: int = VT_TOOLS) -> int:
    r"""SSUP's first-attempt budget (``first_max_sims``) that, with its initialisation, gives
    it the imagination Causal-PIK has before its first attempt:
    :func:`causal_pik_first_rollouts` less SSUP's initial rollouts
    (``num_prior_per_category * categories * mental_samples``).

    Args:
        causal_pik: Causal-PIK's config (default: its defaults).
        sampling: SSUP's sampling section (default: its defaults).
        mental_samples: SSUP's rollouts per estimate (default: its default).
        categories: categories of the action space (a Virtual Tools level's tools).

    Raises:
        ValueError: SSUP's initialisation alone exceeds Causal-PIK's budget.
    """
    causal_pik = CausalPIKConfig() if causal_pik is None else causal_pik
    sampling = SamplingConfig() if sampling is None else sampling
    if mental_samples is None:
        mental_samples = SSUPDeliberation.mental_samples  # the field's default
    initial = sampling.num_prior_per_category * categories * mental_samples
    budget = causal_pik_first_rollouts(causal_pik) - initial
    if budget < mental_samples:
        raise ValueError(f"SSUP's {initial} initial rollouts leave no first-attempt budget "
                         f"within Causal-PIK's {causal_pik_first_rollouts(causal_pik)}")
    return budget


@dataclass(frozen=True)
class SSUPDeliberation:
    r"""How long SSUP imagines before each attempt.

    Attributes:
        mental_samples: noisy rollouts per candidate; its reward is their mean score.
        act_threshold: act as soon as a candidate's estimate reaches this (the score is 1
            when solved, at most 0.9 otherwise): roughly "half the noisy rollouts solve and the
            others come close".
        max_sims_per_attempt: noisy rollouts allowed per attempt (initialisation excluded)
            before acting with the best candidate of this attempt.
        first_max_sims: ``max_sims_per_attempt`` for the first attempt only (``None``: the
            same): the first attempt weighs most in AUCCESS. The default gives SSUP the
            imagination budget the default Causal-PIK has before its first attempt on a
            Virtual Tools level, less SSUP's own initial rollouts
            (:func:`matched_first_budget`).
        first_act_threshold: ``act_threshold`` for the first attempt only (``None``: the
            same).
        reward: what an estimate and a real outcome are worth: ``"score"`` (the project's
            :func:`puzzles.score.score`, the mean over the rollouts) or ``"published"``
            (SSUP's own, :func:`puzzles.score.ssup_reward`: one minus the mean closest
            distance to the goal over the no-action one).
    """

    mental_samples: int = 4
    act_threshold: float = 0.6
    max_sims_per_attempt: int = 20
    first_max_sims: int | None = field(default_factory=matched_first_budget)
    first_act_threshold: float | None = None
    reward: str = "score"

    def __post_init__(self) -> None:
        n = check_int("SSUPConfig.mental_samples", self.mental_samples)
        check_int("SSUPConfig.max_sims_per_attempt", self.max_sims_per_attempt, low=n)
        check_int("SSUPConfig.first_max_sims", self.first_max_sims, low=n, allow_none=True)
        check_real("SSUPConfig.act_threshold", self.act_threshold, 0, 1)
        check_real("SSUPConfig.first_act_threshold", self.first_act_threshold, 0, 1,
                   allow_none=True)
        check_choice("SSUPConfig.reward", self.reward, REWARDS)

    def budget(self, first: bool) -> tuple[int, float]:
        r"""``(rollouts allowed, threshold)`` of an attempt (the first one's own if set)."""
        budget, threshold = self.max_sims_per_attempt, self.act_threshold
        if first and self.first_max_sims is not None:
            budget = self.first_max_sims
        if first and self.first_act_threshold is not None:
            threshold = self.first_act_threshold
        return budget, threshold


@dataclass(frozen=True)
class PolicyConfig:
    r"""SSUP's policy and its policy-gradient updates (:class:`GaussianMixturePolicy`).

    Attributes:
        learning_rate: step size in natural-gradient units (a step of 1 with advantage 1 moves
            a mean all the way to the sample); a mean step never exceeds the distance to the
            sample.
        real_weight: weight of a real outcome's update relative to an imagined one: SSUP
            learns from "thoughts and actions" and trusts what it saw more.
        advantage_clip: bound on the normalised advantage ``|A|``.
        min_reward_std: floor of the reward standard deviation that normalises advantages, so
            that the first, near-identical rewards do not give huge advantages.
        init_std: initial standard deviation of every component (px), about one
            object's size.
        min_std: smallest standard deviation (px): about the resolution at which a placement
            matters.
        max_std: largest standard deviation (px).
        other_tools: after a failed attempt, imagine the same placement with each other
            category (tool) as well, ``mental_samples`` rollouts each, learn from those
            estimates, and keep them as candidates for the next attempt: a failure with one
            tool says something about the others at that spot.

    The spreads are pixels of the scene, converted to the action space's units by its
    :meth:`~puzzles.actions.ActionSpace.pixel_size` (Virtual Tools' values are pixels; PHYRE's
    are unit values, 255 px for the centre and 30 px for the radius), and no spread exceeds
    its value's range (PHYRE's radius: 30 px).
    """

    learning_rate: float = 0.25
    real_weight: float = 3.0
    advantage_clip: float = 3.0
    min_reward_std: float = 0.05
    init_std: float = 50.0
    min_std: float = 5.0
    max_std: float = 150.0
    other_tools: bool = False

    def __post_init__(self) -> None:
        for name in ("learning_rate", "real_weight", "advantage_clip", "min_reward_std",
                     "init_std", "min_std", "max_std"):
            check_real(f"SSUPConfig.{name}", getattr(self, name), strict=True)
        check_real("SSUPConfig.min_std", self.min_std, high=self.max_std)
        if not self.min_std <= self.init_std <= self.max_std:
            raise ValueError(f"SSUPConfig.init_std must be in [min_std, max_std] = "
                             f"[{self.min_std}, {self.max_std}], got {self.init_std!r}")


def _ssup_mental() -> MentalConfig:
    return MentalConfig(scene_pool=12)


@dataclass(frozen=True)
class SSUPConfig(Sectioned):
    r"""Every parameter of :class:`SSUPAgent`, in sections; a field is set through its section
    (``SSUPConfig.of(deliberation={"mental_samples": 2}, mental={"settle": None})``).

    The noise defaults are the reference code's (``noisifyWorld`` of k-r-allen/tool-games:
    position 5 px, collision direction 0.2 rad, collision elasticity 0.2, gravity, friction,
    density and elasticity 0.1) with the position noise halved, as for Causal-PIK.

    Attributes:
        sampling: where candidates come from (:class:`SamplingConfig`).
        deliberation: how long each decision imagines (:class:`SSUPDeliberation`).
        policy: the policy and its updates (:class:`PolicyConfig`).
        mental: mental simulation (:class:`~pik_kernel.agents.mental.MentalConfig`); SSUP
            draws each estimate's ``mental_samples`` distinct noisy scenes at random from a pool of
            ``scene_pool`` (12: each scene built once, and candidates compared on common
            scenes).
    """

    sampling: SamplingConfig = field(default_factory=SamplingConfig)
    deliberation: SSUPDeliberation = field(default_factory=SSUPDeliberation)
    policy: PolicyConfig = field(default_factory=PolicyConfig)
    mental: MentalConfig = field(default_factory=_ssup_mental)

    @classmethod
    def published(cls, **sections: Any) -> SSUPConfig:
        r"""SSUP as Allen, Smith & Tenenbaum (2020) describe it, as far as the paper says.

        Each setting, and where it comes from ("main text": PNAS 117(47):29302, section
        "Sample, Simulate, Update Model"; the SI Appendix's values were not available):

        - **noise**: collisions only, direction 0.2 rad and elasticity 0.2, no position,
          gravity or property noise. Main text: "uncertainty about outcomes is driven only by
          noise in those collisions". The two sizes are *inferred*: the defaults of the
          authors' ``noisifyWorld`` (k-r-allen/tool-games).
        - **mental_samples = 4** rollouts per estimate. Main text: "nsims, set here at 4".
        - **5 proposals per attempt** (``max_sims_per_attempt = 20`` = 5 x 4), the first
          attempt included (``first_max_sims = None``). Main text: "more than T different
          action proposals without acting (set here at 5)".
        - **reward** ``"published"``: 1 - mean closest distance / the no-action one
          (:func:`puzzles.score.ssup_reward`). Main text.
        - **fresh noise** for every rollout (a pool of 10,000 samples). Main text (stochastic
          simulations); the pool is *ours*.
        - **prior** ``"above-below"``: x over the object's widened extent, y under or over it.
          Main text: "an x-coordinate in an area that extends slightly beyond the width of the
          object and a y-coordinate either above or below that object"; the uniform
          distributions and the 25 px jitter are *inferred*. Chosen on seeds 0-9 against the
          band and extent shapes (``docs/results-history.md``).
        - **num_prior_per_category = 3**: *inferred* (reimplementations of the SI's algorithm).
        - **epsilon 0.3, the natural-gradient REINFORCE step (learning rate 0.25), the
          running-mean baseline, real outcomes weighing 3**: *ours*; the main text says only
          "a simple policy gradient algorithm (Williams, 1992)" and that proposals come "from
          the prior ϵ% of the time", without a value.
        - **act_threshold 0.9** on the published reward: *ours* (main text: "some
          threshold"); 0.7-0.95 gave the same first attempts on seeds 0-9.
        - **settle** (still rollouts stopped): *ours*, for speed (1 outcome in 960 changes).

        Not reproduced: the SI's update after a failed attempt (reimplementations simulate
        the same position with the two other tools and update on all three), and the SI's
        exact prior spreads and learning rule.

        Args:
            sections: sections to change from that configuration (as for :meth:`of`).
        """
        noise = NoiseParams(position_static=0.0, position_moving=0.0, gravity=0.0,
                            density=0.0, friction=0.0, elasticity=0.0)
        published = cls.of(
            sampling={"num_prior_per_category": 3, "prior_mode": "above-below"},
            deliberation={"mental_samples": 4, "max_sims_per_attempt": 20,
                          "first_max_sims": None, "reward": "published", "act_threshold": 0.9},
            mental={"noise": noise, "scene_pool": 10_000})
        return replace_sections(published, sections)

    @classmethod
    def reproduction(cls, **sections: Any) -> SSUPConfig:
        r""":meth:`published` with four *inferred* choices that bring it closer to the
        published runs (``docs/results-history.md``, "SSUP as published"):

        - ``prior_weights="area"``: the prior picks its object in proportion to its area;
          inferred from where the published first attempts lie (over Unsupport's balls,
          near Prevention's blocker, under Bridge's and Table_A's spans).
        - ``prior_keep_choice=True``: an illegal prior draw redraws only its position around
          the same object and side, so the narrow free space under a span is proposed as
          often as the air over it; inferred from the same first attempts (Bridge: median
          ``y`` 48 px, under spans at 110 px).
        - ``other_tools=True``: a failed placement is imagined with the other tools too,
          learned from and kept as a candidate; as reimplementations of the SI's algorithm
          do.
        - collision direction noise **0.1 rad** instead of ``noisifyWorld``'s default 0.2:
          at 0.2 rad every imagined Unsupport topples its stack of supports and solves
          itself with no action, so every proposal gets the full reward, while the published
          first attempts there fail most of the time.

        Each was chosen on seeds 0-9 and reported on others; the measurements are in
        ``docs/results-history.md`` ("Unsupport solves itself in imagination" and the sections
        before it).

        Args:
            sections: sections to change from that configuration (as for :meth:`of`).
        """
        noise = replace(cls.published().mental.noise, collision_direction=0.1)
        reproduction = cls.published(
            sampling={"prior_weights": "area", "prior_keep_choice": True},
            policy={"other_tools": True}, mental={"noise": noise})
        return replace_sections(reproduction, sections)

    def __post_init__(self) -> None:
        pool, n = self.mental.scene_pool, self.deliberation.mental_samples
        if pool is None or pool < n:
            raise ValueError(f"SSUPConfig.scene_pool must be an integer >= mental_samples "
                             f"({n}), got {pool!r}")
