#!/usr/bin/env bash
# The measurements behind docs/results.md (about 7 h on 2 cores), then the tables and plots.
# Rows other than the defaults pin what has changed since they were run (e.g. "mental": {"settle":
# null}). Configs are nested by section (docs/agents.md); flat ones still work, with a warning.
set -euo pipefail
cd "$(dirname "$0")/.."
.venv/bin/pik-bench vt --agent causal-pik --runs 100 --out results/vt-causal-pik.jsonl --no-progress
.venv/bin/pik-bench vt --agent causal-pik --label causal-pik-oracle --runs 50 --no-progress \
  --config '{"effects": {"model": "simulator"}}' --out results/vt-causal-pik-oracle.jsonl
# CausalPIKConfig.fast() (agent causal-pik-fast): coarser imagined physics and closed-form fits
.venv/bin/pik-bench vt --agent causal-pik --runs 100 --label causal-pik-fast --no-progress \
  --config '{"mental": {"substep_factor": 2}, "gp": {"gradients": "closed-form"}}' \
  --out results/vt-causal-pik-fast.jsonl
.venv/bin/pik-bench vt --agent random --runs 100 --out results/vt-random.jsonl --no-progress
# SSUP as published: reported on seeds 10-109 (its prior was chosen on seeds 0-9)
.venv/bin/pik-bench vt --agent ssup-published --runs 100 --seed 10 \
  --out results/vt-ssup-published.jsonl --no-progress
# ... and with the object picked by area and the other tools imagined after a failure
.venv/bin/pik-bench vt --agent ssup-published --runs 100 --seed 10 --no-progress \
  --label ssup-published-area-weights-other-tools \
  --config '{"sampling": {"prior_weights": "area"}, "policy": {"other_tools": true}}' \
  --out results/vt-ssup-published-area-weights-other-tools.jsonl
# ... and with an illegal prior draw keeping its object and side too
.venv/bin/pik-bench vt --agent ssup-published --runs 100 --seed 10 --no-progress \
  --label ssup-published-area-weights-other-tools-keep-choice \
  --config '{"sampling": {"prior_weights": "area", "prior_keep_choice": true}, "policy": {"other_tools": true}}' \
  --out results/vt-ssup-published-area-weights-other-tools-keep-choice.jsonl
# ... and with the collision direction noise at 0.1 rad: SSUPConfig.reproduction()
.venv/bin/pik-bench vt --agent ssup-published --runs 100 --seed 10 --no-progress \
  --label ssup-reproduction \
  --config '{"sampling": {"prior_weights": "area", "prior_keep_choice": true}, "policy": {"other_tools": true}, "mental": {"noise": {"collision_direction": 0.1}}}' \
  --out results/vt-ssup-reproduction.jsonl
.venv/bin/pik-bench vt --agent ssup --runs 100 --out results/vt-ssup.jsonl --no-progress
.venv/bin/pik-bench vt --agent rbf --runs 100 --out results/vt-rbf.jsonl --no-progress
# Causal-PIK rows made before the network became the default effect model pin the simulator's effects
.venv/bin/pik-bench vt --agent causal-pik-paper --runs 50 --out results/vt-causal-pik-paper.jsonl --no-progress \
  --config '{"effects": {"model": "simulator"}}'
.venv/bin/pik-bench vt --agent rbf-paper --runs 25 --out results/vt-rbf-paper.jsonl --no-progress
.venv/bin/pik-bench vt --agent causal-pik-paper --runs 25 --label causal-pik-paper-band \
  --no-progress --config '{"effects": {"model": "simulator"}, "candidates": {"prior": {"mode": "band", "sigma": 25}}}' \
  --out results/vt-causal-pik-paper-band.jsonl
# The archives of causal-pik-one-round, -5px and -first4 replay only at the commits they were made from
# (4cc8603, d0ef7c2, b88eeb5; docs/results/MANIFEST.json): these three commands are today's nearest.
.venv/bin/pik-bench vt --agent causal-pik --runs 50 --label causal-pik-one-round --no-progress \
  --config '{"effects": {"model": "simulator"}, "deliberation": {"first_mental_rounds": null, "act_threshold": Infinity}, "mental": {"settle": null, "noise": {"position_static": 5, "position_moving": 5}}}' \
  --out results/vt-causal-pik-one-round.jsonl
# The previous defaults: every rollout run to the time limit, a shorter first deliberation
# (up to 10 rounds, SSUP 124 rollouts; before that 4 rounds, SSUP 20 rollouts) ...
.venv/bin/pik-bench vt --agent causal-pik --runs 50 --label causal-pik-first10 --no-progress \
  --config '{"effects": {"model": "simulator"}, "deliberation": {"first_mental_rounds": 10}, "mental": {"settle": null}}' \
  --out results/vt-causal-pik-first10.jsonl
.venv/bin/pik-bench vt --agent rbf --runs 25 --label rbf-first10 --no-progress \
  --config '{"deliberation": {"first_mental_rounds": 10}, "mental": {"settle": null}}' --out results/vt-rbf-first10.jsonl
.venv/bin/pik-bench vt --agent ssup --runs 25 --label ssup-first124 --no-progress \
  --config '{"deliberation": {"first_max_sims": 124}, "mental": {"settle": null}}' --out results/vt-ssup-first124.jsonl
for agent in causal-pik rbf; do
  pin=""; runs=25; [ "$agent" = causal-pik ] && pin='"effects": {"model": "simulator"}, ' && runs=50
  .venv/bin/pik-bench vt --agent "$agent" --runs "$runs" --label "$agent-first4" --no-progress \
    --config "{$pin\"deliberation\": {\"first_mental_rounds\": 4}, \"mental\": {\"settle\": null}}" \
    --out "results/vt-$agent-first4.jsonl"
  .venv/bin/pik-bench vt --agent "$agent" --runs "$runs" --label "$agent-5px" --no-progress \
    --config "{$pin\"deliberation\": {\"first_mental_rounds\": 4}, \"mental\": {\"settle\": null, \"noise\": {\"position_static\": 5, \"position_moving\": 5}}}" \
    --out "results/vt-$agent-5px.jsonl"  # ... and with SSUP's own 5 px position noise
done
.venv/bin/pik-bench vt --agent ssup --runs 25 --label ssup-first20 --no-progress \
  --config '{"deliberation": {"first_max_sims": null}, "mental": {"settle": null}}' --out results/vt-ssup-first20.jsonl
.venv/bin/pik-bench vt --agent ssup --runs 25 --label ssup-5px --no-progress \
  --config '{"deliberation": {"first_max_sims": null}, "mental": {"settle": null, "noise": {"position_static": 5, "position_moving": 5}}}' \
  --out results/vt-ssup-5px.jsonl
# The ablation ladder's own rows (oracle effects; seeds 0-49; pik-bench ladder)
ladder() { label=$1; agent=$2; config=$3; runs=${4:-25}
  .venv/bin/pik-bench vt --agent "$agent" --runs "$runs" --label "ladder-$label" --no-progress \
    --config "$config" --out "results/vt-ladder-$label.jsonl"; }
ORACLE='"effects": {"model": "simulator"}'
ladder minus-rounds causal-pik "{$ORACLE, \"deliberation\": {\"first_mental_rounds\": null}}" 50
ladder minus-learn causal-pik "{$ORACLE, \"deliberation\": {\"learn_from_mental\": false}}" 50
ladder minus-candidates causal-pik "{$ORACLE, \"candidates\": {\"num_candidates\": 500, \"prior_candidates\": 0, \"snap\": 0.0, \"prior\": {\"sigma\": 50.0, \"mode\": \"gaussian\", \"snap\": 0.0}}}" 50
ladder minus-halfpos causal-pik "{$ORACLE, \"mental\": {\"noise\": {\"position_static\": 5.0, \"position_moving\": 5.0}}}" 50
ladder paper-plus-candidates causal-pik-paper "{$ORACLE, \"candidates\": {\"num_candidates\": 250, \"prior_candidates\": 250, \"snap\": 60.0, \"prior\": {\"sigma\": 5.0, \"mode\": \"extent\", \"snap\": 60.0}}}" 50
ladder paper-reading causal-pik-paper-reading "{$ORACLE}" 50
.venv/bin/pik-bench ladder results
.venv/bin/pik-bench summary results/vt-*.jsonl --markdown docs/results-table.md
.venv/bin/pik-bench summary results/vt-{causal-pik,rbf,ssup,random,causal-pik-paper,causal-pik-first10}.jsonl \
  --plots docs/img  # the plots show the main rows only
.venv/bin/python -m benchmarks.decision_time
.venv/bin/python -m research.candidate_coverage --markdown docs/coverage.md
.venv/bin/python -m research.mental_fidelity
.venv/bin/python -m benchmarks.collision_noise_cost
.venv/bin/python -m benchmarks.settle_rule
.venv/bin/python -m research.first_decision_budget results/vt-causal-pik-first10.jsonl results/vt-causal-pik.jsonl
.venv/bin/python -m research.published_first_attempts
.venv/bin/python -m research.posterior_figure
mkdir -p docs/results && for f in results/vt-*.jsonl; do gzip -c "$f" > "docs/results/$(basename "$f").gz"; done
