"""How often Causal-PIK's first decision used its whole imagination budget, and what came of it.

    python -m research.first_decision_budget docs/results/vt-causal-pik-first10.jsonl.gz [...]

For each archive of a Causal-PIK-style agent (``settings`` with ``num_prior``,
``first_mental_rounds``, ...), the mental rollouts of the first decision are the episode's
total (its ``mental rollouts: N`` note) minus those of the later attempts (their rounds of
``num_top x mental_samples``; exact when later attempts never stop a round early, as with the
defaults' one round). A first decision that reached the cap (the initial estimates
plus every round) found no candidate that solved all its imagined worlds. Prints, per archive,
how many runs reached the cap and how often runs with and without it solved at the first
attempt.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from pik_kernel.agents.bo_config import DeliberationConfig
from pik_kernel.bench import read_results

_ROLLOUTS = re.compile(r"mental rollouts: (\d+)")


def first_decision(row: dict) -> tuple[int, int]:
    """``(mental rollouts of the first decision, its cap)`` of one archived run."""
    s = row["settings"]
    d, c = s.get("deliberation", s), s.get("candidates", s)  # nested, or an older flat record
    schedule = DeliberationConfig(first_mental_rounds=d["first_mental_rounds"],
                                  mental_rounds=d["mental_rounds"])
    per_round = d["num_top"] * d["mental_samples"]
    match = _ROLLOUTS.search(" ".join(row["notes"]))
    total = int(match.group(1)) if match else 0
    later = sum(schedule.rounds(k) for k in range(2, len(row["attempts"]) + 1)) * per_round
    cap = c["num_prior"] * c["prior_samples"] + schedule.rounds(1) * per_round
    return total - later, cap


def summarise(path: Path) -> str:
    capped = uncapped = capped_solved = uncapped_solved = 0
    for row in read_results(path):
        used, cap = first_decision(row)
        solved = bool(row["attempts"]) and row["attempts"][0]["solved"]
        if used >= cap:
            capped, capped_solved = capped + 1, capped_solved + solved
        else:
            uncapped, uncapped_solved = uncapped + 1, uncapped_solved + solved
    runs = capped + uncapped
    return (f"| {path.name} | {runs} | {capped} | {capped_solved} / {capped} | "
            f"{uncapped_solved} / {uncapped} | {(capped_solved + uncapped_solved) / runs:.0%} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("archives", nargs="+", type=Path)
    args = ap.parse_args()
    print("| archive | runs | first decision at the cap | those solved first | the others "
          "solved first | solved first |")
    print("|---|---|---|---|---|---|")
    for path in args.archives:
        print(summarise(path))


if __name__ == "__main__":
    main()
