#!/usr/bin/env bash
# The measurements behind docs/results.md (about 3 h on 2 cores), then the tables and plots.
set -euo pipefail
cd "$(dirname "$0")/.."
for agent in causal-pik rbf ssup random causal-pik-paper rbf-paper; do
  .venv/bin/pik-bench vt --agent "$agent" --runs 25 --out "results/vt-$agent.jsonl" --no-progress
done
.venv/bin/pik-bench vt --agent causal-pik-paper --runs 25 --label causal-pik-paper-band \
  --no-progress --config '{"prior": {"mode": "band", "sigma": 25}}' \
  --out results/vt-causal-pik-paper-band.jsonl
.venv/bin/pik-bench vt --agent causal-pik --runs 25 --label causal-pik-1round --no-progress \
  --config '{"first_mental_rounds": null, "act_threshold": Infinity, "noise": {"position_static": 5, "position_moving": 5}}' \
  --out results/vt-causal-pik-1round.jsonl
for agent in causal-pik rbf ssup; do  # the defaults with SSUP's own 5 px position noise
  .venv/bin/pik-bench vt --agent "$agent" --runs 25 --label "$agent-5px" --no-progress \
    --config '{"noise": {"position_static": 5, "position_moving": 5}}' \
    --out "results/vt-$agent-5px.jsonl"
done
.venv/bin/pik-bench summary results/vt-*.jsonl --markdown docs/results-table.md
.venv/bin/pik-bench summary results/vt-{causal-pik,rbf,ssup,random,causal-pik-paper,causal-pik-5px}.jsonl \
  --plots docs/img  # the plots show the main rows only
.venv/bin/python benchmarks/decision_time.py
.venv/bin/python benchmarks/candidate_coverage.py --markdown docs/coverage.md
.venv/bin/python benchmarks/mental_fidelity.py
.venv/bin/python benchmarks/published_first_attempts.py
.venv/bin/python benchmarks/posterior_figure.py
mkdir -p docs/results && for f in results/vt-*.jsonl; do gzip -c "$f" > "docs/results/$(basename "$f").gz"; done
