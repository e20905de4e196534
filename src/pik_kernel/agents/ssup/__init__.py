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

from pik_kernel.agents.ssup.agent import SSUPAgent, published_ssup, reproduced_ssup
from pik_kernel.agents.ssup.config import (
    PolicyConfig,
    SamplingConfig,
    SSUPConfig,
    SSUPDeliberation,
    causal_pik_first_rollouts,
    matched_first_budget,
)
from pik_kernel.agents.ssup.policy import GaussianMixturePolicy, RunningStats

__all__ = ["GaussianMixturePolicy", "PolicyConfig", "RunningStats", "SSUPAgent", "SSUPConfig",
           "SSUPDeliberation", "SamplingConfig", "causal_pik_first_rollouts",
           "matched_first_budget", "published_ssup", "reproduced_ssup"]
