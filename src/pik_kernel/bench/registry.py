r"""The agent registry: agents by name, built with JSON config overrides.

:data:`AGENTS` maps a name to a ``"module:attribute"`` string or any callable returning an agent;
the import happens only when the agent is used. Config overrides (JSON) are applied to the
agent's dataclass ``config`` or passed as keyword arguments (:func:`build_agent`).
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from pik_kernel.bench.errors import BenchmarkError
from pik_kernel.configs import UnknownFieldError, replace_sections
from puzzles.suggest import did_you_mean

AGENTS: dict[str, str | Callable[..., Any]] = {
    "random": "pik_kernel.agents.random_agent:RandomAgent",
    "ssup": "pik_kernel.agents.ssup:SSUPAgent",
    "ssup-published": "pik_kernel.agents.ssup:published_ssup",
    "ssup-reproduction": "pik_kernel.agents.ssup:reproduced_ssup",
    "causal-pik": "pik_kernel.agents.causal_pik:CausalPIKAgent",
    "causal-pik-fast": "pik_kernel.agents.causal_pik:fast_causal_pik",
    "causal-pik-oracle": "pik_kernel.agents.causal_pik:oracle_causal_pik",
    "rbf": "pik_kernel.agents.causal_pik:RBFBOAgent",
    "causal-pik-paper": "pik_kernel.agents.causal_pik:paper_causal_pik",
    "causal-pik-paper-reading": "pik_kernel.agents.causal_pik:paper_reading_causal_pik",
    "rbf-paper": "pik_kernel.agents.causal_pik:paper_rbf",
}


def agent_factory(name: str) -> Callable[..., Any]:
    r"""The factory (usually a class) registered under ``name`` in :data:`AGENTS`.

    Args:
        name: a registry name, e.g. ``"causal-pik"``.

    Returns:
        A callable taking the config overrides as keyword arguments and returning an agent.

    Raises:
        BenchmarkError: unknown name, or the agent's code is not importable (yet).
    """
    if name not in AGENTS:
        raise BenchmarkError(f"unknown agent {name!r}{did_you_mean(name, AGENTS)}; agents are: "
                             f"{', '.join(AGENTS)}")
    spec = AGENTS[name]
    if callable(spec):
        return spec
    try:
        module, _, attr = spec.partition(":")
        return getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as err:
        raise BenchmarkError(f"agent {name!r} ({spec}) is not available: {err!r}") from err


def parse_config(config: str | Mapping[str, Any] | None) -> dict[str, Any]:
    r"""Agent config overrides from a mapping, a JSON object string, or a JSON file path.

    Args:
        config: ``None``, a dict, ``'{"deliberation": {"num_top": 3}}'``, or a path
            (optionally ``@path``).

    Returns:
        A plain dict (empty for ``None``).

    Raises:
        BenchmarkError: not JSON, or not a JSON object.
    """
    if config is None:
        return {}
    if isinstance(config, Mapping):
        return dict(config)
    text = config.strip()
    path = Path(text[1:] if text.startswith("@") else text)
    if text.startswith("@") or (not text.startswith("{") and path.is_file()):
        try:
            text = path.read_text()
        except OSError as err:
            raise BenchmarkError(f"cannot read agent config file {str(path)!r}: {err}") from err
    try:
        value = json.loads(text)
    except json.JSONDecodeError as err:
        raise BenchmarkError(f"agent config is not valid JSON ({err}): {config!r}") from err
    if not isinstance(value, dict):
        raise BenchmarkError(f"agent config must be a JSON object, got {config!r}")
    return value


def build_agent(factory: Callable[..., Any], overrides: Mapping[str, Any] | None = None) -> Any:
    r"""Build an agent from its factory and JSON-style config overrides.

    Overrides that name keyword parameters of the factory are passed as such. Otherwise, if the
    factory takes a dataclass ``config`` (as the project's agents do), the overrides are applied
    to the default agent's config section by section
    (:func:`~pik_kernel.configs.replace_sections`; ``{"config": {...}}`` also works) and the
    agent is built with ``config=``.

    Args:
        factory: a class or callable returning an agent.
        overrides: e.g. ``{"candidates": {"num_candidates": 200}}``.

    Returns:
        The agent.

    Raises:
        BenchmarkError: an override the agent does not have, or a value it rejects.
    """
    overrides = dict(overrides or {})
    where = getattr(factory, "__name__", repr(factory))
    try:
        if not overrides:
            return factory()
        try:
            params = inspect.signature(factory).parameters
        except (TypeError, ValueError):
            params = {}
        takes_kwargs = any(p.kind is p.VAR_KEYWORD for p in params.values())
        if "config" in params and not (set(overrides) <= set(params) - {"config"}):
            if set(overrides) == {"config"} and isinstance(overrides["config"], dict):
                overrides = overrides["config"]
            base = getattr(factory(), "config", None)
            if dataclasses.is_dataclass(base):
                try:
                    config = replace_sections(base, overrides, where)
                except UnknownFieldError as err:
                    raise BenchmarkError(str(err)) from None
                return factory(config=config)
        if not takes_kwargs and not set(overrides) <= set(params):
            unknown = sorted(set(overrides) - set(params))
            given = ", ".join(f"{u}{did_you_mean(u, params)}" for u in unknown)
            raise BenchmarkError(f"{where} has no parameter(s) {given}; "
                                 f"parameters are: {', '.join(params) or 'none'}")
        return factory(**overrides)
    except BenchmarkError:
        raise
    except (TypeError, ValueError) as err:
        raise BenchmarkError(f"{where} rejects config {overrides}: {err}") from err


def make_agent(name: str, config: str | Mapping[str, Any] | None = None) -> Any:
    r"""Build the agent registered under ``name`` with config overrides (see :func:`build_agent`).

    Args:
        name: a registry name, e.g. ``"causal-pik"``.
        config: overrides as for :func:`parse_config` (a dict, a JSON string or a JSON file).

    Returns:
        The agent.

    Raises:
        BenchmarkError: unknown agent, bad config, or the agent rejects the overrides.
    """
    return build_agent(agent_factory(name), parse_config(config))


def agent_settings(agent: Any) -> Any:
    r"""The agent's effective configuration as plain data.

    Args:
        agent: any agent.

    Returns:
        ``dataclasses.asdict`` of its dataclass ``config``, or ``None`` if it has none.
    """
    cfg = getattr(agent, "config", None)
    if dataclasses.is_dataclass(cfg) and not isinstance(cfg, type):
        return dataclasses.asdict(cfg)
    return None
