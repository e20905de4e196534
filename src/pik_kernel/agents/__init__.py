"""Agents that try to solve a puzzle in a few attempts (see :mod:`pik_kernel.agents.base`)."""

from pik_kernel.agents.base import Agent, Attempt, BaseAgent, Episode, Stopwatch
from pik_kernel.agents.bo_config import (
    CandidateConfig,
    CausalPIKConfig,
    DeliberationConfig,
    EffectsConfig,
    GPConfig,
)
from pik_kernel.agents.causal_pik import BOAgent, CausalPIKAgent, RBFBOAgent
from pik_kernel.agents.mental import MentalConfig, mental_noise
from pik_kernel.agents.random_agent import RandomAgent
from pik_kernel.agents.ssup import (
    PolicyConfig,
    SamplingConfig,
    SSUPAgent,
    SSUPConfig,
    SSUPDeliberation,
)

__all__ = [
    "Agent",
    "Attempt",
    "BOAgent",
    "BaseAgent",
    "CandidateConfig",
    "CausalPIKAgent",
    "CausalPIKConfig",
    "DeliberationConfig",
    "EffectsConfig",
    "Episode",
    "GPConfig",
    "MentalConfig",
    "PolicyConfig",
    "RBFBOAgent",
    "RandomAgent",
    "SSUPAgent",
    "SSUPConfig",
    "SSUPDeliberation",
    "SamplingConfig",
    "Stopwatch",
    "mental_noise",
]
