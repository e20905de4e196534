r"""SSUP: "Sample, Simulate, Update" (Allen, Smith & Tenenbaum 2020, PNAS).

Our own implementation of the model of *Rapid trial-and-error learning with simulation
supports flexible tool use and physical reasoning* (PNAS 117(47):29302, 2020):

* **Sample.** Candidate actions come from an object-based prior
  (:class:`~puzzles.priors.ObjectPrior`, by default its ``"band"`` shape:
  Gaussian in ``x`` around a dynamic object, uniform in ``y``) with probability ``epsilon``, and
  otherwise from a learned policy :class:`GaussianMixturePolicy`: a softmax over the tools
  and, per tool, a 2-d
  Gaussian over the placement point with learnable mean and (diagonal) standard deviation.
  On a space the object prior cannot sample, the space's own prior is used
  (:meth:`~puzzles.actions.ActionSpace.default_prior`: PHYRE's ball space gives
  :class:`~puzzles.families.phyre.priors.BallObjectPrior`, others uniform actions), and the
  policy is one Gaussian over the action's continuous values (PHYRE: ``x, y, r``).
* **Simulate.** Each candidate is rolled out ``mental_samples`` times in a noisy mental simulator
  (:class:`~puzzles.noise.MentalSimulator`, SSUP's noise model) and its reward is the mean
  :func:`puzzles.score.score` of those rollouts (1 when solved, less the further the target
  stays from the goal).
* **Update.** After every simulated estimate, and after every failed real attempt, the policy
  takes a REINFORCE step ``theta += lr * w * A * F^-1 grad log pi(a)`` with a normalised
  advantage ``A = (r - b) / std`` and natural-gradient scaling ``F^-1`` (see
  :meth:`GaussianMixturePolicy.update`). For an imagined outcome the baseline ``b`` is the
  running mean of the episode's rewards so far; for a real outcome it is the simulator's
  estimate for that action (the prediction error: a failure the simulator predicted to succeed
  pushes the policy away, a near miss predicted as one barely moves it). ``std`` is the running
  standard deviation of the rewards. Real outcomes weigh ``w = real_weight`` times more than
  imagined ones.

The policy is initialised from the prior: ``num_prior_per_category`` prior samples per category
(tool) are simulated, each category's Gaussian is centred on its best sample, and the policy is
updated from all of them. Before each real attempt the agent keeps sampling and simulating; it
acts as soon as an estimate reaches ``act_threshold``, or, after ``max_sims_per_attempt``
noisy rollouts without one, with the best action imagined for this attempt.

Differences from the paper (all documented on :class:`SSUPConfig`): the reward is the project's
score (normalised distance to the goal, see :mod:`puzzles.score`); the real-outcome baseline is
the simulator's prediction (above); noisy rollouts are drawn from a
fixed pool of ``scene_pool`` noisy scenes (common random numbers: every candidate is judged on
scenes from the same small set, and each scene is built once); the update uses a natural
gradient for scale-free steps; and candidates at a failed real attempt are not simulated again
(``retry_radius``), since the real world is deterministic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from pik_kernel.agents.base import BaseAgent
from pik_kernel.agents.bo_config import CausalPIKConfig
from pik_kernel.agents.checks import check_choice, check_int, check_real
from pik_kernel.agents.mental import MentalConfig
from pik_kernel.configs import replace_sections
from puzzles.actions import ActionSpace
from puzzles.noise import NoiseParams
from puzzles.priors import MODES as PRIOR_MODES
from puzzles.priors import WEIGHTS as PRIOR_WEIGHTS
from puzzles.priors import ObjectPrior
from puzzles.puzzle import Puzzle
from puzzles.rollout import Rollout
from puzzles.score import mental_score, ssup_reward

__all__ = ["GaussianMixturePolicy", "PolicyConfig", "RunningStats", "SSUPAgent", "SSUPConfig",
           "SSUPDeliberation", "SamplingConfig", "causal_pik_first_rollouts",
           "matched_first_budget", "published_ssup", "reproduced_ssup"]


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
class SSUPConfig:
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
    def of(cls, **sections: Any) -> SSUPConfig:
        r"""The default config with sections changed, each given as a section or a mapping of
        its fields (see :func:`~pik_kernel.configs.replace_sections`)."""
        return replace_sections(cls(), sections)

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
          band and extent shapes (``docs/results.md``).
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
        published runs (``docs/results.md``, "SSUP as published"):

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
        ``docs/results.md`` ("Unsupport solves itself in imagination" and the sections before
        it).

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


class RunningStats:
    r"""Running mean and standard deviation (Welford) of the rewards seen: the baseline."""

    def __init__(self) -> None:
        self.n = 0
        self.mean = 0.0
        self._m2 = 0.0

    def add(self, x: float) -> None:
        """Include one reward."""
        self.n += 1
        d = x - self.mean
        self.mean += d / self.n
        self._m2 += d * (x - self.mean)

    @property
    def std(self) -> float:
        """Population standard deviation (0 with fewer than two rewards)."""
        return math.sqrt(self._m2 / self.n) if self.n > 1 else 0.0

    def advantage(self, r: float, min_std: float, clip: float) -> float:
        """``(r - mean) / max(std, min_std)``, clipped to ``[-clip, clip]`` (0 if empty)."""
        if self.n == 0:
            return 0.0
        return float(np.clip((r - self.mean) / max(self.std, min_std), -clip, clip))


class GaussianMixturePolicy:
    r"""SSUP's policy: a softmax over categories (tools) and, per category, a diagonal
    Gaussian over the action's continuous values (the placement point).

    ``pi(k, v) = softmax(logits)[k] * N(v; mean[k], diag(std[k]^2))``.

    Args:
        categories: the category names (one component each).
        means: ``K x c`` initial means (world units).
        stds: ``K x c`` initial standard deviations, or one number for all.
        bounds: upper bounds of the continuous values (means are kept inside
            ``[lower, bounds]``).
        min_std: lower bound of the standard deviations (one number, or one per value).
        max_std: upper bound of the standard deviations (one number, or one per value).
        lower: lower bounds of the continuous values (default 0).
    """

    def __init__(self, categories: list[Any], means: np.ndarray, stds: np.ndarray | float,
                 bounds: Any, min_std: Any = 5.0, max_std: Any = 150.0,
                 lower: Any = 0.0):
        self.categories = list(categories)
        k = len(self.categories)
        self.means = np.array(means, dtype=float).reshape(k, -1)
        c = self.means.shape[1]
        self.stds = np.broadcast_to(np.asarray(stds, dtype=float), (k, c)).copy()
        self.logits = np.zeros(k)
        self.upper = np.broadcast_to(np.asarray(bounds, dtype=float), (c,)).copy()
        self.lower = np.broadcast_to(np.asarray(lower, dtype=float), (c,)).copy()
        self.min_std = np.broadcast_to(np.asarray(min_std, dtype=float), (c,)).copy()
        self.max_std = np.broadcast_to(np.asarray(max_std, dtype=float), (c,)).copy()
        self.stds = np.clip(self.stds, self.min_std, self.max_std)

    @property
    def probs(self) -> np.ndarray:
        """Category probabilities ``softmax(logits)``."""
        z = np.exp(self.logits - self.logits.max())
        return z / z.sum()

    def log_prob(self, k: int, values: np.ndarray) -> float:
        """``log pi(k, values)``."""
        z = (np.asarray(values, dtype=float) - self.means[k]) / self.stds[k]
        return float(np.log(self.probs[k]) - 0.5 * z @ z - 0.5 * len(z) * np.log(2 * np.pi)
                     - np.log(self.stds[k]).sum())

    def sample_category(self, rng: np.random.Generator) -> int:
        return int(rng.choice(len(self.categories), p=self.probs))

    def sample_points(self, k: int, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n x c`` continuous values drawn from component ``k``'s Gaussian."""
        return self.means[k] + self.stds[k] * rng.standard_normal((n, self.means.shape[1]))

    def update(self, k: int, values: np.ndarray, advantage: float, lr: float) -> None:
        r"""One REINFORCE step on ``log pi(k, values)`` scaled by ``lr * advantage``.

        Natural-gradient (Fisher-preconditioned) form, so steps do not depend on the units:

        * mean of component ``k``: ``mu += s * (a - mu)`` with ``s = lr * advantage`` clipped
          to ``[-1, 1]`` (a positive advantage pulls the mean toward ``a``, never past it; a
          negative one pushes it away);
        * log standard deviation of that component, per axis:
          ``log sd += s / 2 * (min(z^2, 9) - 1)`` with ``z = (a - mu) / sd`` (before the mean
          step): a rewarded point far from the mean widens the Gaussian, a rewarded point near
          it narrows it, and the opposite for a negative advantage;
        * logits: ``logits += lr * advantage * (onehot(k) - softmax(logits))``.

        Means are then kept inside the bounds and standard deviations in
        ``[min_std, max_std]``.
        """
        if advantage == 0 or lr == 0:
            return
        a = np.asarray(values, dtype=float)
        step = float(np.clip(lr * advantage, -1.0, 1.0))
        z2 = np.minimum(((a - self.means[k]) / self.stds[k]) ** 2, 9.0)
        self.means[k] = np.clip(self.means[k] + step * (a - self.means[k]), self.lower,
                                self.upper)
        self.stds[k] = np.clip(self.stds[k] * np.exp(0.5 * step * (z2 - 1.0)), self.min_std,
                               self.max_std)
        onehot = np.zeros(len(self.categories))
        onehot[k] = 1.0
        self.logits += lr * advantage * (onehot - self.probs)


@dataclass
class _Candidate:
    action: Any
    reward: float
    from_prior: bool


class SSUPAgent(BaseAgent):
    r"""The SSUP agent (see the module docstring and :class:`SSUPConfig`).

    Args:
        config: the parameters (defaults: :class:`SSUPConfig`).

    Attributes:
        name: ``"ssup"``.
        config: the parameters.
    """

    name = "ssup"

    def __init__(self, config: SSUPConfig | None = None):
        self.config = SSUPConfig() if config is None else config
        if not isinstance(self.config, SSUPConfig):
            raise ValueError(f"config must be an SSUPConfig, got {self.config!r}")
        s = self.config.sampling
        self.prior = ObjectPrior(sigma=s.prior_sigma, mode=s.prior_mode, snap=s.snap,
                                 weights=s.prior_weights, keep_choice=s.prior_keep_choice)

    def __repr__(self) -> str:
        return f"SSUPAgent({self.config!r})"

    def begin(self, puzzle: Puzzle, seed: int, notes: list[str]) -> _Run:
        r"""Start an episode: sample, simulate, update before each attempt; learn from each
        outcome. ``Attempt.decision_time`` of the first attempt includes the initialisation;
        ``notes`` get one line per attempt."""
        return _Run(self, puzzle, seed, notes)


class _Run:
    """The state of one SSUP episode."""

    def __init__(self, agent: SSUPAgent, puzzle: Puzzle, seed: int,
                 notes: list[str] | None = None):
        self.agent, self.cfg = agent, agent.config
        self.puzzle, self.seed = puzzle, seed
        self.space: ActionSpace = puzzle.action_space
        self.notes = [] if notes is None else notes
        self.prior = agent.prior
        if not agent.prior.fits(self.space):  # the space's own prior (PHYRE's ball prior)
            self.prior = self.space.default_prior()
            self.notes.append(f"prior: {type(self.prior).__name__} ("
                              f"{type(agent.prior).__name__} cannot sample {self.space!r})")
        # SSUP's spreads and distances are pixels; the space's values may not be
        self.pixel = self.space.pixel_size()
        ss = np.random.SeedSequence([seed, 0x55BB])
        agent_ss, sim_ss = ss.spawn(2)
        self.rng = np.random.default_rng(agent_ss)
        self.sim = self.cfg.mental.simulator(
            puzzle, int(sim_ss.generate_state(1, np.uint64)[0] >> 1))
        self.stats = RunningStats()
        self.failed: list[Any] = []
        self.n_rollouts = 0
        self.policy: GaussianMixturePolicy | None = None
        self.pool: list[_Candidate] | None = None
        self.chosen: tuple[_Candidate, str] | None = None
        self.before = 0  # rollouts before the current decision (the first includes the init)

    # ---- Simulate ---------------------------------------------------------------------------
    def estimate(self, action: Any) -> float:
        """Mean score of ``mental_samples`` noisy rollouts on distinct scenes of the pool."""
        n = self.cfg.deliberation.mental_samples
        scenes = self.rng.choice(self.cfg.mental.scene_pool, size=n, replace=False)
        self.n_rollouts += n
        if self.cfg.deliberation.reward == "published":
            return ssup_reward(self.puzzle, [self.sim.run(action, seed=int(s), record=True)
                                             for s in scenes])
        return mental_score(self.puzzle, self.sim, action, [int(s) for s in scenes])

    # ---- Update -----------------------------------------------------------------------------
    def learn(self, action: Any, reward: float, weight: float = 1.0,
              expected: float | None = None) -> None:
        """Policy-gradient step with the normalised advantage, then add to the baseline.

        The baseline is the running mean of the rewards, or ``expected`` if given (a real
        outcome is compared with what the simulator predicted for that action).
        """
        p = self.cfg.policy
        if expected is None:
            adv = self.stats.advantage(reward, p.min_reward_std, p.advantage_clip)
        else:
            adv = float(np.clip((reward - expected) / max(self.stats.std, p.min_reward_std),
                                -p.advantage_clip, p.advantage_clip))
        if self.policy is not None:
            self.policy.update(*self.space.split(action), adv, p.learning_rate * weight)
        self.stats.add(reward)

    # ---- Sample -----------------------------------------------------------------------------
    def near_failure(self, action: Any) -> bool:
        r = self.cfg.sampling.retry_radius
        if r <= 0:
            return False
        k, v = self.space.split(action)
        for f in self.failed:
            kf, vf = self.space.split(f)
            if kf == k and math.hypot(*((vf - v) / self.pixel)) <= r:
                return True
        return False

    def from_policy(self) -> Any | None:
        pol, space, s = self.policy, self.space, self.cfg.sampling
        tries = 0
        while tries < s.max_policy_tries:
            k = pol.sample_category(self.rng)
            n = min(8, s.max_policy_tries - tries)
            tries += n
            pts = pol.sample_points(k, n, self.rng)
            cands = [space.join(k, p) for p in pts[space.inside(pts)]]
            if not cands:
                continue
            for a in space.snap(cands, s.snap):
                if a is not None and not self.near_failure(a) and space.is_legal(a):
                    return a
        return None

    def from_prior(self, category: Any = None) -> Any:
        a = self.prior.sample(self.puzzle, self.rng, True, category)
        for _ in range(20):
            if not self.near_failure(a):
                break
            a = self.prior.sample(self.puzzle, self.rng, True, category)
        return a

    def candidate(self) -> _Candidate:
        """Sample (prior with probability epsilon, else policy), then simulate."""
        action = None
        use_prior = self.rng.random() < self.cfg.sampling.epsilon
        if not use_prior:
            action = self.from_policy()
        if action is None:
            use_prior, action = True, self.from_prior()
        return _Candidate(action, self.estimate(action), use_prior)

    # ---- the episode --------------------------------------------------------------------------
    def initialise(self) -> list[_Candidate]:
        """Simulate ``num_prior_per_category`` prior samples per category; centre the policy on
        each category's best and update it from all of them."""
        cfg, space = self.cfg, self.space
        cats = space.categories
        cands = [_Candidate(a, self.estimate(a), True) for cat in cats
                 for a in (self.from_prior(cat)
                           for _ in range(cfg.sampling.num_prior_per_category))]
        means = []
        for k in range(len(cats)):
            mine = [c for c in cands if space.split(c.action)[0] == k]
            if mine:
                means.append(space.split(max(mine, key=lambda c: c.reward).action)[1])
            else:
                means.append(self.prior.centres(self.puzzle).mean(axis=0))
        p, px = cfg.policy, self.pixel
        # pixels to the space's units; no spread wider than its value's range (a radius)
        max_std = np.minimum(p.max_std * px, space.upper - space.lower)
        self.policy = GaussianMixturePolicy(cats, np.array(means), p.init_std * px, space.upper,
                                            np.minimum(p.min_std * px, max_std), max_std,
                                            space.lower)
        if cands:  # baseline from the whole initial batch, then one step per sample
            for c in cands:
                self.stats.add(c.reward)
            for c in cands:
                adv = self.stats.advantage(c.reward, p.min_reward_std, p.advantage_clip)
                self.policy.update(*space.split(c.action), adv, p.learning_rate)
        return cands

    def deliberate(self, pool: list[_Candidate], first: bool = False) -> tuple[_Candidate, str]:
        """Imagine until an estimate reaches the threshold or the budget is spent (the first
        attempt's own budget and threshold when ``first``)."""
        budget, threshold = self.cfg.deliberation.budget(first)
        n = self.cfg.deliberation.mental_samples
        pool = [c for c in pool if not self.near_failure(c.action)]
        best = max(pool, key=lambda c: c.reward, default=None)
        if best is not None and best.reward >= threshold:
            return best, "threshold"
        sims = 0
        while sims + n <= budget:
            c = self.candidate()
            sims += n
            self.learn(c.action, c.reward)
            if best is None or c.reward > best.reward:
                best = c
            if c.reward >= threshold:
                return c, "threshold"
        return best, "best"

    def decide(self, attempt: int) -> Any:
        if self.pool is None:
            self.pool = self.initialise()
        self.chosen = self.deliberate(self.pool, first=attempt == 1)
        self.pool = []
        return self.chosen[0].action

    def observe(self, attempt: int, action: Any, rollout: Rollout | None,
                value: float | None) -> None:
        chosen, why = self.chosen
        if rollout is None:
            self.failed.append(action)  # never proposed again
            return
        self.notes.append(
            f"attempt {attempt}: {self.n_rollouts - self.before} noisy rollouts, acted on {why} "
            f"(estimate {chosen.reward:.3f}, {'prior' if chosen.from_prior else 'policy'}), "
            f"real score {value:.3f}")
        self.before = self.n_rollouts
        if rollout.solved:
            return
        self.failed.append(action)
        if self.cfg.deliberation.reward == "published":
            value = ssup_reward(self.puzzle, [rollout])
        self.learn(action, value, self.cfg.policy.real_weight, expected=chosen.reward)
        if self.cfg.policy.other_tools:
            self.pool = (self.pool or []) + self.other_tools(action)

    def other_tools(self, action: Any) -> list[_Candidate]:
        """Imagine a failed placement with every other category and learn from each."""
        k, values = self.space.split(action)
        out = []
        for j in range(len(self.space.categories)):
            other = self.space.join(j, values)
            if j != k and self.space.is_legal(other) and not self.near_failure(other):
                out.append(_Candidate(other, self.estimate(other), False))
                self.learn(other, out[-1].reward)
        return out


def published_ssup(config: SSUPConfig | None = None) -> SSUPAgent:
    r"""SSUP as published (:meth:`SSUPConfig.published`) unless ``config``."""
    return SSUPAgent(config if config is not None else SSUPConfig.published())


def reproduced_ssup(config: SSUPConfig | None = None) -> SSUPAgent:
    r"""SSUP as published with the inferred choices (:meth:`SSUPConfig.reproduction`) unless
    ``config``."""
    return SSUPAgent(config if config is not None else SSUPConfig.reproduction())
