r"""SSUP: "Sample, Simulate, Update" (Allen, Smith & Tenenbaum 2020, PNAS).

Our own implementation of the model of *Rapid trial-and-error learning with simulation
supports flexible tool use and physical reasoning* (PNAS 117(47):29302, 2020):

* **Sample.** Candidate actions come from an object-based prior
  (:class:`~puzzles.families.vt.priors.ObjectPrior`, by default its ``"band"`` shape:
  Gaussian in ``x`` around a dynamic object, uniform in ``y``) with probability ``epsilon``, and
  otherwise from a learned policy :class:`GaussianMixturePolicy`: a softmax over the tools
  and, per tool, a 2-d
  Gaussian over the placement point with learnable mean and (diagonal) standard deviation.
* **Simulate.** Each candidate is rolled out ``n_sims`` times in a noisy mental simulator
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

The policy is initialised from the prior: ``n_init_per_tool`` prior samples per tool are
simulated, each tool's Gaussian is centred on its best sample, and the policy is updated from
all of them. Before each real attempt the agent keeps sampling and simulating; it acts as soon as
an estimate reaches ``action_threshold``, or, after ``max_sims_per_attempt`` noisy rollouts
without one, with the best action imagined for this attempt.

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
from dataclasses import dataclass, field, fields

import numpy as np

from pik_kernel.agents.base import Attempt, Episode, Stopwatch, mental_noise
from pik_kernel.agents.random_agent import check_max_attempts, check_seed
from puzzles import Action, Puzzle
from puzzles.families.vt.placement import snap_vertical
from puzzles.families.vt.priors import MODES as PRIOR_MODES
from puzzles.families.vt.priors import ObjectPrior
from puzzles.noise import MentalSimulator, NoiseParams
from puzzles.rollout import SettleRule
from puzzles.score import mental_score, score

__all__ = ["GaussianMixturePolicy", "RunningStats", "SSUPAgent", "SSUPConfig"]


def _bad(name: str, rule: str, value: object) -> ValueError:
    return ValueError(f"SSUPConfig.{name} must be {rule}, got {value!r}")


def _is_int(v: object) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


def _is_real(v: object) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) \
        and math.isfinite(v)


@dataclass(frozen=True)
class SSUPConfig:
    r"""Every parameter of :class:`SSUPAgent`, with the value chosen and why.

    Paper values below are from Allen, Smith & Tenenbaum (2020) and its supplement as we recall
    them (the stored copies of the paper could not be searched for its Methods section, so they
    are marked "paper, recalled"); the noise defaults are the reference code's
    (``noisifyWorld`` in k-r-allen/tool-games, ``environment/pyGameWorld/noisyWorld.py``:
    position 5 px, collision direction 0.2 rad, collision elasticity 0.2, gravity, friction,
    density and elasticity 0.1) with the position noise halved (``noise``). The rest are our
    choices, sized for the evaluation budget of 25 runs x 20 levels x 10 attempts on 2 cores in
    well under an hour. A noisy rollout costs about 6-40 ms here (mean ~20 ms, mostly the
    collision noise on every contact), so a deliberation of ``max_sims_per_attempt = 20``
    rollouts costs ~0.2-2 s.

    Measured on the 20 original levels, 4 seeds each (mean AUCCESS over levels; the published
    SSUP runs score 57.8, uniformly random legal actions 12.3): these defaults (then with 5 px
    position noise and no ``first_max_sims``) 45.5; the
    isotropic 50 px prior instead of the band 36.3; ``action_threshold`` 0.5 or 0.7: 44.3,
    45.1; ``epsilon`` 0.15: 45.3; ``max_sims_per_attempt`` 32: 46.0 (for ~1.2x the time). With
    4 seeds the standard error of such a mean is about 4 points, so only the prior matters.

    Attributes:
        n_init_per_tool: prior samples per tool simulated to initialise the policy. The paper
            initialises the policy with a few prior samples per tool (paper, recalled: 3); 3 x 3
            tools x ``n_sims`` = 36 rollouts, paid once, in the first decision.
        n_sims: noisy rollouts per candidate; the candidate's reward is their mean score. The
            paper estimates each candidate from a handful of noisy simulations (paper,
            recalled: 4). 4 keeps a deliberation affordable while a single lucky noisy rollout
            (score 1 among near-misses) rarely lifts a bad candidate over the threshold.
        action_threshold: act as soon as a candidate's estimate reaches this (the score is 1
            when solved, at most 0.9 otherwise). The paper's fitted threshold is a reward
            around 0.5-0.6; 0.6 here requires roughly "half the noisy rollouts solve and the
            others come close", or consistent near misses.
        max_sims_per_attempt: noisy rollouts allowed per attempt (initialisation excluded)
            before acting with the best candidate of this attempt. SSUP acts after a bounded
            number of imagined samples without one above threshold (a fitted parameter in the
            paper, of the order of a few samples); 20 = 5 candidates of ``n_sims`` rollouts,
            which is ~0.2-2 s per decision here.
        first_max_sims: ``max_sims_per_attempt`` for the first attempt only (``None``: the
            same). The first attempt weighs most in AUCCESS, and Causal-PIK may imagine up to
            309 rollouts before it (9 prior estimates and 20 rounds of 5 candidates x 3); 273
            gives SSUP the same cap (36 initial rollouts + 273) for a comparison at equal
            thinking budgets. SSUP still acts as soon as an estimate passes
            ``action_threshold``.
        first_action_threshold: ``action_threshold`` for the first attempt only (``None``: the
            same).
        epsilon: probability that a candidate comes from the prior instead of the policy
            (SSUP's epsilon-greedy exploration). 0.3 keeps one candidate in three exploring
            while the policy concentrates.
        learning_rate: policy-gradient step size (natural-gradient units: a step of 1 with
            advantage 1 moves a mean all the way to the sample). 0.25 moves a mean a quarter of
            the way to a sample one standard deviation above the baseline; advantages are
            clipped at ``advantage_clip``, and a mean step never exceeds the distance to the
            sample.
        real_weight: weight of a real outcome's update relative to an imagined one. SSUP
            learns from both "thoughts and actions" and trusts what it saw more; 3 lets a
            failed real attempt push the policy away from an action the simulator liked (its
            advantage is the prediction error ``real - estimate``, normalised).
        advantage_clip: bound on the normalised advantage ``|A|``. 3 standard deviations.
        min_reward_std: floor of the reward standard deviation used to normalise advantages,
            so that the first, near-identical rewards do not give huge advantages. 0.05 is a
            twentieth of the score's range.
        init_std: initial standard deviation (px) of every tool's Gaussian, equal to the prior's
            spread (50 px, about one object's size).
        min_std: smallest standard deviation (px) of a policy Gaussian. 5 px: about the
            resolution at which a placement matters in a 600 px world.
        max_std: largest standard deviation (px). 150 px, a quarter of the world.
        prior_mode: shape of :class:`~puzzles.families.vt.priors.ObjectPrior`: ``"band"``
            (Gaussian in ``x`` around a dynamic object, uniform in ``y``), the shape implied by the
            reference SSUP runs (see :mod:`puzzles.families.vt.priors`), or ``"gaussian"``
            (isotropic).
        prior_sigma: standard deviation (px) of the prior's Gaussian. 25 px for the band: about
            an object's half-width (the reference runs on Basic keep ``x`` within ~35 px of the
            ball); prior samples solve about as often with 10-25 px and less often with more.
        snap: an illegal draw (from the prior or the policy) is moved vertically onto the
            nearest surface within this many px
            (:func:`~puzzles.families.vt.placement.snap_vertical`) instead of being
            redrawn; 0 redraws.
        noise: the mental simulator's noise (:class:`~puzzles.noise.NoiseParams`): the
            reference code's with the position noise halved, as for Causal-PIK
            (:func:`~pik_kernel.agents.base.mental_noise`; 45.2 against 41.6 with 5 px, both
            without ``first_max_sims``).
        settle: when a rollout may stop early because its bodies are still (as
            :attr:`~pik_kernel.agents.causal_pik.CausalPIKConfig.settle`); ``None`` runs every
            rollout to the time limit.
        counterfactual: imagine only worlds where doing nothing fails, and score rollouts
            against their own world's no-action rollout (as
            :attr:`~pik_kernel.agents.causal_pik.CausalPIKConfig.counterfactual`).
        scene_pool: number of noisy scenes the rollouts are drawn from; each estimate uses
            ``n_sims`` distinct scenes of the pool, chosen at random. A scene is built once
            (building one costs up to ~150 ms on the tower levels), and comparing candidates on
            common scenes reduces the variance of their differences. 12 gives C(12, 4) = 495
            different sets of scenes.
        retry_radius: candidates of the same tool within this distance (px) of a failed real
            attempt are redrawn, not simulated: the real world is deterministic, so the agent
            already knows such a placement fails. 10 px (two ``min_std``). 0 disables it.
        max_policy_tries: draws of a legal point from the policy before falling back to the
            prior. 50.
    """

    n_init_per_tool: int = 3
    n_sims: int = 4
    action_threshold: float = 0.6
    max_sims_per_attempt: int = 20
    first_max_sims: int | None = 273
    first_action_threshold: float | None = None
    epsilon: float = 0.3
    learning_rate: float = 0.25
    real_weight: float = 3.0
    advantage_clip: float = 3.0
    min_reward_std: float = 0.05
    init_std: float = 50.0
    min_std: float = 5.0
    max_std: float = 150.0
    prior_mode: str = "band"
    prior_sigma: float = 25.0
    snap: float = 0.0
    noise: NoiseParams = field(default_factory=mental_noise)
    settle: SettleRule | None = field(default_factory=SettleRule)
    counterfactual: bool = False
    scene_pool: int = 12
    retry_radius: float = 10.0
    max_policy_tries: int = 50

    def __post_init__(self) -> None:
        positive_ints = ("n_sims", "max_sims_per_attempt", "scene_pool", "max_policy_tries")
        for name in positive_ints:
            v = getattr(self, name)
            if not _is_int(v) or v < 1:
                raise _bad(name, "a positive integer", v)
        if not _is_int(self.n_init_per_tool) or self.n_init_per_tool < 0:
            raise _bad("n_init_per_tool", "a non-negative integer", self.n_init_per_tool)
        if self.n_sims > self.scene_pool:
            raise _bad("scene_pool", f">= n_sims ({self.n_sims})", self.scene_pool)
        if self.max_sims_per_attempt < self.n_sims:
            raise _bad("max_sims_per_attempt", f">= n_sims ({self.n_sims})",
                       self.max_sims_per_attempt)
        if self.first_max_sims is not None and (
                not _is_int(self.first_max_sims) or self.first_max_sims < self.n_sims):
            raise _bad("first_max_sims", f"None or an integer >= n_sims ({self.n_sims})",
                       self.first_max_sims)
        for name in ("action_threshold", "epsilon", "first_action_threshold"):
            v = getattr(self, name)
            if v is None and name == "first_action_threshold":
                continue
            if not _is_real(v) or not 0 <= v <= 1:
                raise _bad(name, "a number in [0, 1]", v)
        for name in ("learning_rate", "real_weight", "advantage_clip", "min_reward_std",
                     "init_std", "min_std", "max_std", "prior_sigma"):
            v = getattr(self, name)
            if not _is_real(v) or v <= 0:
                raise _bad(name, "a positive finite number", v)
        if not _is_real(self.retry_radius) or self.retry_radius < 0:
            raise _bad("retry_radius", "a non-negative finite number", self.retry_radius)
        if self.min_std > self.max_std:
            raise _bad("min_std", f"<= max_std ({self.max_std})", self.min_std)
        if not self.min_std <= self.init_std <= self.max_std:
            raise _bad("init_std", f"in [min_std, max_std] = [{self.min_std}, {self.max_std}]",
                       self.init_std)
        if not _is_real(self.snap) or self.snap < 0:
            raise _bad("snap", "a non-negative finite number", self.snap)
        if self.prior_mode not in PRIOR_MODES:
            raise _bad("prior_mode", f"one of {PRIOR_MODES}", self.prior_mode)
        if not isinstance(self.noise, NoiseParams):
            raise _bad("noise", "a NoiseParams", self.noise)
        object.__setattr__(self, "settle", SettleRule.coerce(self.settle, "SSUPConfig.settle"))
        for f in fields(self):  # store plain Python numbers
            v = getattr(self, f.name)
            if isinstance(v, np.integer):
                object.__setattr__(self, f.name, int(v))
            elif isinstance(v, np.floating):
                object.__setattr__(self, f.name, float(v))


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
    r"""SSUP's policy: a softmax over tools and, per tool, a diagonal 2-d Gaussian position.

    ``pi(tool, x) = softmax(logits)[tool] * N(x; mean[tool], diag(std[tool]^2))``.

    Args:
        tools: the tool names (one component each).
        means: ``K x 2`` initial means (px).
        stds: ``K x 2`` initial standard deviations (px), or one number for all.
        bounds: ``(width, height)``: means are kept inside ``[0, width] x [0, height]``.
        min_std: lower bound of the standard deviations (px).
        max_std: upper bound of the standard deviations (px).
    """

    def __init__(self, tools: list[str], means: np.ndarray, stds: np.ndarray | float,
                 bounds: tuple[float, float], min_std: float = 5.0, max_std: float = 150.0):
        self.tools = list(tools)
        k = len(self.tools)
        self.means = np.array(means, dtype=float).reshape(k, 2)
        self.stds = np.broadcast_to(np.asarray(stds, dtype=float), (k, 2)).copy()
        self.logits = np.zeros(k)
        self.bounds = (float(bounds[0]), float(bounds[1]))
        self.min_std, self.max_std = float(min_std), float(max_std)
        self.stds = np.clip(self.stds, self.min_std, self.max_std)

    @property
    def probs(self) -> np.ndarray:
        """Tool probabilities ``softmax(logits)``."""
        z = np.exp(self.logits - self.logits.max())
        return z / z.sum()

    def index(self, tool: str) -> int:
        return self.tools.index(tool)

    def log_prob(self, action: Action) -> float:
        """``log pi(action)``."""
        k = self.index(action.tool)
        z = (np.array([action.x, action.y]) - self.means[k]) / self.stds[k]
        return float(np.log(self.probs[k]) - 0.5 * z @ z - np.log(2 * np.pi)
                     - np.log(self.stds[k]).sum())

    def sample_tool(self, rng: np.random.Generator) -> str:
        return self.tools[int(rng.choice(len(self.tools), p=self.probs))]

    def sample_points(self, tool: str, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n x 2`` placement points drawn from the tool's Gaussian."""
        k = self.index(tool)
        return self.means[k] + self.stds[k] * rng.standard_normal((n, 2))

    def update(self, action: Action, advantage: float, lr: float) -> None:
        r"""One REINFORCE step on ``log pi(action)`` scaled by ``lr * advantage``.

        Natural-gradient (Fisher-preconditioned) form, so steps do not depend on the units:

        * mean of the action's tool: ``mu += s * (a - mu)`` with ``s = lr * advantage`` clipped
          to ``[-1, 1]`` (a positive advantage pulls the mean toward ``a``, never past it; a
          negative one pushes it away);
        * log standard deviation of that tool, per axis:
          ``log sd += s / 2 * (min(z^2, 9) - 1)`` with ``z = (a - mu) / sd`` (before the mean
          step): a rewarded point far from the mean widens the Gaussian, a rewarded point near
          it narrows it, and the opposite for a negative advantage;
        * tool logits: ``logits += lr * advantage * (onehot(tool) - softmax(logits))``.

        Means are then kept inside the world and standard deviations in ``[min_std, max_std]``.
        """
        if advantage == 0 or lr == 0:
            return
        k = self.index(action.tool)
        a = np.array([action.x, action.y], dtype=float)
        step = float(np.clip(lr * advantage, -1.0, 1.0))
        z2 = np.minimum(((a - self.means[k]) / self.stds[k]) ** 2, 9.0)
        self.means[k] = np.clip(self.means[k] + step * (a - self.means[k]), 0.0, self.bounds)
        self.stds[k] = np.clip(self.stds[k] * np.exp(0.5 * step * (z2 - 1.0)), self.min_std,
                               self.max_std)
        onehot = np.zeros(len(self.tools))
        onehot[k] = 1.0
        self.logits += lr * advantage * (onehot - self.probs)


@dataclass
class _Candidate:
    action: Action
    reward: float
    from_prior: bool


class SSUPAgent:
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
        self.prior = ObjectPrior(sigma=self.config.prior_sigma, mode=self.config.prior_mode,
                                 snap=self.config.snap)

    def __repr__(self) -> str:
        return f"SSUPAgent({self.config!r})"

    def solve(self, puzzle: Puzzle, max_attempts: int = 10, seed: int = 0) -> Episode:
        r"""Attempt a puzzle: sample, simulate, update; act; learn from the outcome.

        Args:
            puzzle: the puzzle.
            max_attempts: at most this many real attempts (``puzzle.run`` calls); the episode
                stops at the first success.
            seed: the episode's seed: the same seed gives the same episode (actions, noise).

        Returns:
            The episode. ``Attempt.score`` is :func:`puzzles.score.score` of the real rollout;
            ``decision_time`` is the time spent imagining before the attempt (the first one
            includes the initialisation). ``Episode.notes`` has one line per attempt.

        Raises:
            ValueError: a bad ``max_attempts`` or ``seed``.
        """
        max_attempts, seed = check_max_attempts(max_attempts), check_seed(seed)
        return _Run(self, puzzle, max_attempts, seed).episode()


class _Run:
    """The state of one SSUP episode."""

    def __init__(self, agent: SSUPAgent, puzzle: Puzzle, max_attempts: int, seed: int):
        self.agent, self.cfg, self.prior = agent, agent.config, agent.prior
        self.puzzle, self.max_attempts, self.seed = puzzle, max_attempts, seed
        ss = np.random.SeedSequence([seed, 0x55BB])
        agent_ss, sim_ss = ss.spawn(2)
        self.rng = np.random.default_rng(agent_ss)
        self.sim = MentalSimulator(puzzle, self.cfg.noise,
                                   seed=int(sim_ss.generate_state(1, np.uint64)[0] >> 1),
                                   condition_on_baseline=self.cfg.counterfactual,
                                   settle=self.cfg.settle)
        self.stats = RunningStats()
        self.failed: list[Action] = []
        self.n_rollouts = 0
        self.policy: GaussianMixturePolicy | None = None

    # ---- Simulate ---------------------------------------------------------------------------
    def estimate(self, action: Action) -> float:
        """Mean score of ``n_sims`` noisy rollouts on distinct scenes of the pool."""
        scenes = self.rng.choice(self.cfg.scene_pool, size=self.cfg.n_sims, replace=False)
        self.n_rollouts += self.cfg.n_sims
        return mental_score(self.puzzle, self.sim, action, [int(s) for s in scenes],
                            self.cfg.counterfactual)

    # ---- Update -----------------------------------------------------------------------------
    def learn(self, action: Action, reward: float, weight: float = 1.0,
              expected: float | None = None) -> None:
        """Policy-gradient step with the normalised advantage, then add to the baseline.

        The baseline is the running mean of the rewards, or ``expected`` if given (a real
        outcome is compared with what the simulator predicted for that action).
        """
        cfg = self.cfg
        if expected is None:
            adv = self.stats.advantage(reward, cfg.min_reward_std, cfg.advantage_clip)
        else:
            adv = float(np.clip((reward - expected) / max(self.stats.std, cfg.min_reward_std),
                                -cfg.advantage_clip, cfg.advantage_clip))
        if self.policy is not None:
            self.policy.update(action, adv, self.cfg.learning_rate * weight)
        self.stats.add(reward)

    # ---- Sample -----------------------------------------------------------------------------
    def near_failure(self, action: Action) -> bool:
        r = self.cfg.retry_radius
        return r > 0 and any(f.tool == action.tool and math.hypot(f.x - action.x, f.y - action.y)
                             <= r for f in self.failed)

    def from_policy(self) -> Action | None:
        pol, puzzle = self.policy, self.puzzle
        tries = 0
        while tries < self.cfg.max_policy_tries:
            tool = pol.sample_tool(self.rng)
            n = min(8, self.cfg.max_policy_tries - tries)
            tries += n
            pts = pol.sample_points(tool, n, self.rng)
            inside = (pts[:, 0] > 0) & (pts[:, 0] < puzzle.width) & (pts[:, 1] > 0) & \
                (pts[:, 1] < puzzle.height)
            cands = [Action(tool, float(x), float(y)) for x, y in pts[inside]]
            if not cands:
                continue
            for a in snap_vertical(puzzle, cands, max_shift=self.cfg.snap):
                if a is not None and not self.near_failure(a) and puzzle.is_legal(a):
                    return a
        return None

    def from_prior(self, tool: str | None = None) -> Action:
        a = self.prior.sample(self.puzzle, self.rng, tool=tool)
        for _ in range(20):
            if not self.near_failure(a):
                break
            a = self.prior.sample(self.puzzle, self.rng, tool=tool)
        return a

    def candidate(self) -> _Candidate:
        """Sample (prior with probability epsilon, else policy), then simulate."""
        action = None
        use_prior = self.rng.random() < self.cfg.epsilon
        if not use_prior:
            action = self.from_policy()
        if action is None:
            use_prior, action = True, self.from_prior()
        return _Candidate(action, self.estimate(action), use_prior)

    # ---- the episode --------------------------------------------------------------------------
    def initialise(self) -> list[_Candidate]:
        """Simulate ``n_init_per_tool`` prior samples per tool; centre and update the policy."""
        cfg, puzzle = self.cfg, self.puzzle
        cands = [_Candidate(a, self.estimate(a), True) for tool in puzzle.tool_names
                 for a in (self.from_prior(tool) for _ in range(cfg.n_init_per_tool))]
        means = []
        for tool in puzzle.tool_names:
            mine = [c for c in cands if c.action.tool == tool]
            if mine:
                best = max(mine, key=lambda c: c.reward)
                means.append((best.action.x, best.action.y))
            else:
                means.append(tuple(self.prior.centres(puzzle).mean(axis=0)))
        self.policy = GaussianMixturePolicy(puzzle.tool_names, np.array(means), cfg.init_std,
                                            (puzzle.width, puzzle.height), cfg.min_std,
                                            cfg.max_std)
        if cands:  # baseline from the whole initial batch, then one step per sample
            for c in cands:
                self.stats.add(c.reward)
            for c in cands:
                adv = self.stats.advantage(c.reward, cfg.min_reward_std, cfg.advantage_clip)
                self.policy.update(c.action, adv, cfg.learning_rate)
        return cands

    def deliberate(self, pool: list[_Candidate], first: bool = False) -> tuple[_Candidate, str]:
        """Imagine until an estimate reaches the threshold or the budget is spent (the first
        attempt's own budget and threshold when ``first``)."""
        cfg = self.cfg
        budget, threshold = cfg.max_sims_per_attempt, cfg.action_threshold
        if first:
            budget = cfg.first_max_sims if cfg.first_max_sims is not None else budget
            threshold = cfg.first_action_threshold if cfg.first_action_threshold is not None \
                else threshold
        pool = [c for c in pool if not self.near_failure(c.action)]
        best = max(pool, key=lambda c: c.reward, default=None)
        if best is not None and best.reward >= threshold:
            return best, "threshold"
        sims = 0
        while sims + cfg.n_sims <= budget:
            c = self.candidate()
            sims += cfg.n_sims
            self.learn(c.action, c.reward)
            if best is None or c.reward > best.reward:
                best = c
            if c.reward >= threshold:
                return c, "threshold"
        return best, "best"

    def episode(self) -> Episode:
        puzzle, cfg = self.puzzle, self.cfg
        ep = Episode(self.agent.name, puzzle.name, self.seed, self.max_attempts)
        watch = Stopwatch()
        pool = self.initialise()
        before = 0  # the first attempt's count includes the initialisation
        for i in range(1, self.max_attempts + 1):
            chosen, why = self.deliberate(pool, first=i == 1)
            pool = []
            decision_time = watch.lap()
            a = chosen.action
            rollout = puzzle.run(a)
            real = score(puzzle, rollout)
            ep.attempts.append(Attempt(a.tool, a.x, a.y, rollout.solved, real, decision_time))
            ep.notes.append(
                f"attempt {i}: {self.n_rollouts - before} noisy rollouts, acted on {why} "
                f"(estimate {chosen.reward:.3f}, {'prior' if chosen.from_prior else 'policy'}), "
                f"real score {real:.3f}")
            watch.lap()  # the real run is not decision time
            before = self.n_rollouts
            if rollout.solved:
                break
            self.failed.append(a)
            self.learn(a, real, cfg.real_weight, expected=chosen.reward)
        return ep
