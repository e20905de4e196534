r"""Results records of earlier formats, read as today's.

A record's ``format`` says how its ``config`` (the overrides its run was made with) and its
``settings`` (the agent's whole config, :func:`~pik_kernel.bench.registry.agent_settings`) are
written:

- ``pik-bench/1`` (or no ``format``): Causal-PIK's default effect model was the simulator, and
  configs were flat (``{"num_candidates": 64}``) or, later, in sections.
- ``pik-bench/2``: the learned network by default; configs in sections, but with names since
  changed (SSUP's ``n_sims``, ``action_threshold``, ``first_action_threshold``,
  ``n_init_per_category``) and options since removed.
- ``pik-bench/3`` (:data:`RECORD_FORMAT`): section names only, in today's vocabulary.

:func:`migrate_record` turns a record of any of them into one of today's: each field under its
section and today's name; options that were removed dropped where they hold the value that
turned them off (a record that used one keeps it, and its agent is then refused with the
field named, not silently run otherwise); and in ``settings`` the options that did not exist
yet when the record was written set to the value that reproduces what the agent did then (a
``pik-bench/1`` Causal-PIK's effects: the simulator's). Every other field of the record is
kept as it is. :func:`~pik_kernel.bench.store.read_results` applies it, so an old record
replays from its ``settings``.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from typing import Any

__all__ = ["RECORD_FORMAT", "migrate_config", "migrate_record"]

RECORD_FORMAT = "pik-bench/3"
"""The format today's runner writes."""

FIRST_FORMAT = "pik-bench/1"
"""The format of a record that names none."""

BO_AGENTS = frozenset({"causal-pik", "causal-pik-fast", "causal-pik-oracle", "rbf",
                       "causal-pik-paper", "causal-pik-paper-reading", "rbf-paper"})
"""Registry keys of the agents configured by a ``CausalPIKConfig``."""

SSUP_AGENTS = frozenset({"ssup", "ssup-published", "ssup-reproduction"})
"""Registry keys of the agents configured by an ``SSUPConfig``."""


def _sections(spec: dict[str, tuple[str, ...]]) -> dict[str, str]:
    return {name: f"{section}.{name}" for section, names in spec.items() for name in names}


BO_FLAT = {**_sections({
    "candidates": ("num_prior", "prior_samples", "num_candidates", "prior_candidates",
                   "prior", "refresh"),
    "deliberation": ("num_top", "mental_samples", "mental_rounds", "first_mental_rounds",
                     "learn_from_mental", "act_threshold", "beta", "simulate",
                     "act_on_imagined"),
    "gp": ("kernel_variant", "jitter", "robust_min_noise", "torch_threads", "refit",
           "gradients"),
    "mental": ("noise", "settle", "counterfactual", "scene_pool", "substep_factor"),
}), "candidate_snap": "candidates.snap", "snap": "candidates.snap",
    "refresh_candidates": "candidates.refresh",
    "effect_model": "effects.model", "effect_noise": "effects.noise",
    "effect_params": "effects.params", "effect_options": "effects.options"}
"""Causal-PIK's flat field names (configs before sections) and where each is today."""

SSUP_FLAT = {**_sections({
    "sampling": ("epsilon", "prior_mode", "prior_sigma", "snap", "retry_radius",
                 "max_policy_tries", "prior_weights", "prior_keep_choice", "prior_reach"),
    "deliberation": ("max_sims_per_attempt", "first_max_sims", "reward"),
    "policy": ("learning_rate", "real_weight", "advantage_clip", "min_reward_std", "init_std",
               "min_std", "max_std", "other_tools"),
    "mental": ("noise", "settle", "counterfactual", "scene_pool", "substep_factor"),
}), "n_init_per_tool": "sampling.num_prior_per_category",
    "n_init_per_category": "sampling.num_prior_per_category",
    "n_sims": "deliberation.mental_samples", "action_threshold": "deliberation.act_threshold",
    "first_action_threshold": "deliberation.first_act_threshold"}
"""SSUP's flat field names and where each is today."""

SSUP_RENAMED = {"sampling.n_init_per_category": "sampling.num_prior_per_category",
                "deliberation.n_sims": "deliberation.mental_samples",
                "deliberation.action_threshold": "deliberation.act_threshold",
                "deliberation.first_action_threshold": "deliberation.first_act_threshold"}
"""SSUP's fields renamed within their sections (one name per knob across both agents)."""

_REMOVED = object()  # any value: the option has no effect at all any more

BO_RETIRED: dict[str, Any] = {
    "candidates.refresh": False, "gp.refit": "round", "mental.counterfactual": False,
    # options removed before sections existed, at the values every archive holds
    "choose_by": "mental", "confirm_top": 0, "confirm_samples": _REMOVED, "effect_jobs": 1,
    "local_candidates": 0, "local_centres": _REMOVED, "local_sigma": _REMOVED,
    "warm_start": True}
"""Causal-PIK's removed options and the value that turned each off (dropped at it)."""

SSUP_RETIRED: dict[str, Any] = {"sampling.prior_reach": None, "mental.counterfactual": False}
"""SSUP's removed options and the value that turned each off."""

NESTED_RETIRED: dict[str, dict[str, Any]] = {"candidates.prior": {"reach": None}}
"""Removed fields of a field's own dataclass (the object prior's ``reach``), by the field."""

VELOCITY_ONLY = ("spin_scale", "min_rotation")
"""Effect-definition fields without effect when ``state`` is ``"velocity"`` (dropped then)."""

BO_BORN: dict[str, Any] = {
    "candidates.snap": 0.0, "candidates.prior_candidates": 0,
    "deliberation.first_mental_rounds": None, "deliberation.mental_rounds": 1,
    "deliberation.learn_from_mental": False, "deliberation.act_threshold": math.inf,
    "deliberation.simulate": True, "deliberation.act_on_imagined": False,
    "gp.gradients": "autograd", "effects.options": {}, "mental.settle": None,
    "mental.scene_pool": None, "mental.substep_factor": 1}
"""Causal-PIK's options added after the first records, each with the value that does what the
agent did before it existed (no early stop, no snapping, no settling, ...)."""

SSUP_BORN: dict[str, Any] = {
    "deliberation.first_max_sims": None, "deliberation.first_act_threshold": None,
    "deliberation.reward": "score", "sampling.prior_weights": "uniform",
    "sampling.prior_keep_choice": False, "policy.other_tools": False, "mental.settle": None,
    "mental.substep_factor": 1}
"""SSUP's options added after the first records, with their values of before."""

NESTED_BORN: dict[str, dict[str, Any]] = {"effects.params": {"counterfactual": False}}
"""Fields added to a field's own dataclass, by the field: a stored effect definition was then
whole (not fields over the family's), and its effects were absolute."""

KINDS = {"bo": (BO_FLAT, {}, BO_RETIRED, BO_BORN), "ssup": (SSUP_FLAT, SSUP_RENAMED,
                                                            SSUP_RETIRED, SSUP_BORN)}


def config_kind(agent_key: Any) -> str | None:
    r"""``"bo"`` or ``"ssup"``: which config the registry agent ``agent_key`` takes (``None``:
    another, left as it is)."""
    return "bo" if agent_key in BO_AGENTS else "ssup" if agent_key in SSUP_AGENTS else None


def _dotted(values: Mapping[str, Any], flat: Mapping[str, str],
            sections: set[str]) -> dict[str, Any]:
    r"""``{"section.field": value}`` of a config given flat, in sections, or mixed; a name
    neither a section nor a known flat name is kept as it is (the agent refuses it)."""
    out: dict[str, Any] = {}
    for key, value in values.items():
        if key in sections and isinstance(value, Mapping):
            out.update({f"{key}.{name}": v for name, v in value.items()})
        else:
            out[flat.get(key, key)] = value
    return out


def _retire(values: dict[str, Any], retired: Mapping[str, Any]) -> dict[str, Any]:
    def off(key: str, value: Any) -> bool:
        return key in retired and (retired[key] is _REMOVED or retired[key] == value)

    out = {k: v for k, v in values.items() if not off(k, v)}
    for key, fields in NESTED_RETIRED.items():
        if isinstance(out.get(key), Mapping):
            out[key] = {k: v for k, v in out[key].items() if fields.get(k, _REMOVED) != v}
    params = out.get("effects.params")
    if isinstance(params, Mapping) and params.get("state") == "velocity":
        out["effects.params"] = {k: v for k, v in params.items()
                                 if k not in (*VELOCITY_ONLY, "state")}
    return out


def _nest(values: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in values.items():
        section, dot, name = key.partition(".")
        if dot:
            out.setdefault(section, {})[name] = value
        else:
            out[key] = value
    return out


def migrate_config(values: Mapping[str, Any] | None, kind: str | None,
                   born: Mapping[str, Any] | None = None) -> dict[str, Any] | None:
    r"""A config (overrides or settings) of an earlier format in today's sections and names.

    Args:
        values: the config as a record holds it (``None`` stays ``None``).
        kind: :func:`config_kind` of the record's agent (``None``: returned unchanged).
        born: values of options the config may predate, set where it lacks them
            (settings only: overrides hold only what was changed).

    Returns:
        A new dict: ``{section: {field: value}}`` (and any name it does not know, as given).
    """
    if values is None or kind is None:
        return copy.deepcopy(dict(values)) if values is not None else None
    flat, renamed, retired, _ = KINDS[kind]
    sections = {dotted.partition(".")[0] for dotted in flat.values()}
    dotted = _dotted(copy.deepcopy(dict(values)), flat, sections)
    dotted = {renamed.get(k, k): v for k, v in dotted.items()}
    dotted = _retire(dotted, retired)
    if born is not None:
        for key, value in born.items():
            dotted.setdefault(key, copy.deepcopy(value))
        for key, fields in NESTED_BORN.items():
            if isinstance(dotted.get(key), Mapping):
                dotted[key] = {**fields, **dotted[key]}
    return _nest(dotted)


def migrate_record(record: Mapping[str, Any]) -> dict[str, Any]:
    r"""A results record of any earlier format as one of :data:`RECORD_FORMAT`.

    Its ``config`` and ``settings`` are rewritten in today's sections and names (see the
    module docstring); a ``pik-bench/1`` Causal-PIK or RBF record's settings get the
    simulator's effects, its default then. Every other field is kept as it is (the attempts
    included). A record of today's format is returned as a copy, unchanged.

    Args:
        record: a results record (``agent_key`` says which config it holds).

    Returns:
        The record as a new dict, ``format`` :data:`RECORD_FORMAT`.
    """
    out = dict(record)
    fmt = record.get("format", FIRST_FORMAT)
    if fmt == RECORD_FORMAT:
        return out
    kind = config_kind(record.get("agent_key"))
    born = dict(KINDS[kind][3]) if kind is not None else {}
    if kind == "bo" and fmt == FIRST_FORMAT:
        born["effects.model"] = "simulator"
    if "config" in record:
        out["config"] = migrate_config(record["config"], kind)
    if "settings" in record:
        out["settings"] = migrate_config(record["settings"], kind, born)
    out["format"] = RECORD_FORMAT
    return out
