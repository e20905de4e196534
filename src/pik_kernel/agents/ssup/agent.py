r"""The SSUP agent: one episode of sampling, simulating and updating
(:class:`SSUPAgent`; see :mod:`pik_kernel.agents.ssup` for the model), and its presets."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pik_kernel.agents.base import BaseAgent
from pik_kernel.agents.ssup.config import SSUPConfig
from pik_kernel.agents.ssup.policy import GaussianMixturePolicy, RunningStats
from puzzles.actions import ActionSpace
from puzzles.priors import ObjectPrior
from puzzles.puzzle import Puzzle
from puzzles.rollout import Rollout
from puzzles.score import mental_score, ssup_reward

__all__ = ["SSUPAgent", "published_ssup", "reproduced_ssup"]


@dataclass
class _Candidate:
    action: Any
    reward: float
    from_prior: bool


class SSUPAgent(BaseAgent):
    r"""The SSUP agent (the model: :mod:`pik_kernel.agents.ssup`; its parameters:
    :class:`~pik_kernel.agents.ssup.config.SSUPConfig`).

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
