r"""SSUP on PHYRE: how often the ball prior's samples solve, and what a noisy rollout costs.

    python -m research.phyre_ssup prior [--per-template 4] [--samples 25] [--split cross:0:train]
    python -m research.phyre_ssup cost [--tasks 00000:000,00018:007] [--actions 8] [--seeds 3]
    python -m research.phyre_ssup noise [--seeds 12]

``prior``: on the first ``--per-template`` tasks of each template of ``--split`` (a training
fold, so that the prior is not tuned on the tasks agents are evaluated on), ``--samples`` legal
samples of each prior are run once in the real engine; the table gives the fraction that solve,
the templates where any solved, the mean radius value of the legal samples and the fraction of
draws that were legal. Priors: uniform legal actions, :class:`BallObjectPrior` at 15, 21 and
30 px, and the 21 px Gaussian folded to lie above or beside the object's centre only.

``cost``: per task, ``--actions`` uniform legal actions run once plainly (``puzzle.run``, the
real attempt) and ``--seeds`` times in SSUP's mental simulator (the agents' default noise)
without and with the settle rule (SSUP's default); CPU milliseconds per rollout, physics steps
per rollout (PHYRE's limit is 1000 steps of 1/60 s), the cost of building one noisy scene, and
how many outcomes the settle rule changes.

``noise``: on the first task of each template, how many of ``--seeds`` noisy worlds are solved
by doing nothing (SSUP's noise alone), with and without collision noise.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass, replace

import numpy as np

import puzzles.world as world
from pik_kernel.agents.mental import mental_noise
from puzzles.actions import UniformPrior
from puzzles.families.phyre import FAMILY, tasks
from puzzles.families.phyre.priors import BallObjectPrior
from puzzles.noise import MentalSimulator, NoiseParams
from puzzles.rollout import SettleRule


@dataclass(frozen=True)
class _Folded(BallObjectPrior):
    """The ball prior with its vertical offset folded upward: above or beside the object."""

    def draw(self, puzzle, n, rng):
        centres = self.objects(puzzle)
        pick = rng.integers(len(centres), size=n)
        r = rng.random(n)
        offset = rng.normal(0.0, self.sigma, (n, 2))
        offset[:, 1] = np.abs(offset[:, 1])
        return np.column_stack([(centres[pick] + offset) / 255.0, r])


def _legal_fraction(prior, puzzle, rng, n: int = 256) -> float:
    values = prior.draw(puzzle, n, rng)
    acts = puzzle.action_space.from_unit(values)
    return float(puzzle.action_space.legal_mask(acts).mean())


def prior_table(split: str, per_template: int, samples: int) -> None:
    names = tasks.split_tasks(split)
    chosen = [t for tpl in tasks.templates() for t in [n for n in names if n[:5] == tpl][
        :per_template]]
    priors = {"uniform": UniformPrior(), "ball 15 px": BallObjectPrior(15.0),
              "ball 21 px": BallObjectPrior(), "ball 30 px": BallObjectPrior(30.0),
              "ball 21 px, above/beside": _Folded()}
    rows = {k: [0, 0, [], [], set()] for k in priors}
    t0 = time.process_time()
    for i, task in enumerate(chosen):
        puzzle = FAMILY.load_puzzle(task)
        for j, (name, prior) in enumerate(priors.items()):
            rng = np.random.default_rng([i, j])
            acts = prior.sample_batch(puzzle, samples, rng)
            solved = sum(puzzle.run(a, record=False).solved for a in acts)
            row = rows[name]
            row[0] += solved
            row[1] += len(acts)
            row[2] += [a.r for a in acts]
            if isinstance(prior, BallObjectPrior):
                row[3].append(_legal_fraction(prior, puzzle, rng))
            if solved:
                row[4].add(task[:5])
    templates = len({t[:5] for t in chosen})
    print(f"{len(chosen)} tasks of {split} ({templates} templates), {samples} legal samples "
          f"each, one real rollout per sample ({time.process_time() - t0:.0f} s CPU)")
    print(f"{'prior':26s} {'solved':>8s} {'templates':>10s} {'mean r':>7s} {'legal draws':>12s}")
    for name, (solved, total, radii, legal, tpl) in rows.items():
        frac = f"{100 * np.mean(legal):.0f} %" if legal else "-"
        print(f"{name:26s} {100 * solved / total:6.1f} % {len(tpl):5d}/{templates:<4d} "
              f"{np.mean(radii):7.2f} {frac:>12s}")


class _StepCounter:
    """Counts :meth:`Simulation.step` calls (physics steps; a settled or sleeping run's
    remaining clock steps are idle and not counted)."""

    def __init__(self) -> None:
        self.n = 0
        self._step = world.Simulation.step

    def __enter__(self) -> _StepCounter:
        counter, step = self, self._step

        def counted(sim, *args, **kwargs):
            counter.n += 1
            return step(sim, *args, **kwargs)

        world.Simulation.step = counted
        return self

    def __exit__(self, *exc) -> None:
        world.Simulation.step = self._step


def cost_table(task_names: list[str], n_actions: int, n_seeds: int) -> None:
    clock = time.process_time
    print(f"{'task':10s} {'rollout':24s} {'ms':>6s} {'x plain':>8s} {'steps':>6s} "
          f"{'scene ms':>9s} {'solved':>7s}")
    for task in task_names:
        puzzle = FAMILY.load_puzzle(task)
        acts = UniformPrior().sample_many(puzzle, n_actions, np.random.default_rng(0))
        puzzle.run(acts[0], record=False)  # the probe world and the baseline, once
        with _StepCounter() as steps:
            t0 = clock()
            plain = [puzzle.run(a) for a in acts]
            ms = 1e3 * (clock() - t0) / n_actions
        print(f"{task:10s} {'plain puzzle.run':24s} {ms:6.1f} {1:8.2f} {steps.n / n_actions:6.0f} "
              f"{'':>9s} {sum(r.solved for r in plain):3d}/{n_actions}")
        outcomes = []
        for name, settle in (("noisy, to the limit", None), ("noisy, settle (SSUP)", SettleRule())):
            sim = MentalSimulator(puzzle, mental_noise(), seed=0, settle=settle)
            t0 = clock()
            for s in range(n_seeds):
                sim.scene(s)
            scene_ms = 1e3 * (clock() - t0) / n_seeds
            with _StepCounter() as counter:
                t0 = clock()
                rolls = [sim.run(a, seed=s) for a in acts for s in range(n_seeds)]
                noisy_ms = 1e3 * (clock() - t0) / len(rolls)
            outcomes.append([r.solved for r in rolls])
            print(f"{'':10s} {name:24s} {noisy_ms:6.1f} {noisy_ms / ms:8.2f} "
                  f"{counter.n / len(rolls):6.0f} {scene_ms:9.1f} "
                  f"{sum(outcomes[-1]):3d}/{len(rolls)}")
        changed = sum(a != b for a, b in zip(*outcomes, strict=True))
        print(f"{'':10s} settle changes {changed} of {len(outcomes[0])} outcomes")


def noise_table(n_seeds: int) -> None:
    variants = {"SSUP noise": mental_noise(),
                "no collision noise": replace(mental_noise(), collision_direction=0.0,
                                              collision_elasticity=0.0),
                "collision noise only": replace(NoiseParams.none(), collision_direction=0.2,
                                                collision_elasticity=0.2)}
    totals = dict.fromkeys(variants, 0)
    print(f"{'task':10s} " + " ".join(f"{k:>21s}" for k in variants))
    for tpl in tasks.templates():
        task = tasks.task_ids(tpl)[0]
        puzzle = FAMILY.load_puzzle(task)
        row = []
        for name, params in variants.items():
            sim = MentalSimulator(puzzle, params, seed=0, settle=SettleRule())
            solved = sum(sim.run(None, seed=s, record=False).solved for s in range(n_seeds))
            totals[name] += solved
            row.append(f"{solved:>18d}/{n_seeds:<2d}")
        print(f"{task:10s} " + " ".join(row))
    n = len(tasks.templates()) * n_seeds
    print(f"{'all':10s} " + " ".join(f"{100 * v / n:>19.1f} %" for v in totals.values()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="what", required=True)
    p = sub.add_parser("prior")
    p.add_argument("--split", default="cross:0:train")
    p.add_argument("--per-template", type=int, default=4)
    p.add_argument("--samples", type=int, default=25)
    c = sub.add_parser("cost")
    c.add_argument("--tasks", default="00000:000,00018:007")
    c.add_argument("--actions", type=int, default=8)
    c.add_argument("--seeds", type=int, default=3)
    n = sub.add_parser("noise")
    n.add_argument("--seeds", type=int, default=12)
    args = parser.parse_args()
    if args.what == "prior":
        prior_table(args.split, args.per_template, args.samples)
    elif args.what == "cost":
        cost_table(args.tasks.split(","), args.actions, args.seeds)
    else:
        noise_table(args.seeds)


if __name__ == "__main__":
    main()
