"""How well the shipped dynamics network foresees the 20 original levels (never trained on).

    python -m research.dynamics_prediction [--actions 100] [--seed 0]
                                             [--plot docs/img/dynamics-tracks.png]
    python -m research.dynamics_prediction --family phyre --split cross:0:test
                                             [--weights phyre-cross-0] [--tasks-per-template 2]

With ``--family phyre`` the puzzles are the first ``--tasks-per-template`` tasks of each
template of ``--split`` (a fold's test templates, which its network never saw) and the
weights default to the fold's (``phyre-cross-0`` for ``cross:0:test``); steps are the
network's (0.1 s: every 6th of PHYRE's 1/60 s clock steps).

Per level, ``--actions`` legal Sobol placements are simulated exactly for 6 s and predicted by
the network. The table gives the box-centre L2 error (px) averaged over the 60 predicted steps
and over every tracked body (dynamic objects and the placed tool), against two baselines that
know more than the start: *constant position* (nothing moves) and *constant velocity* (each
body keeps the velocity of its first true 0.1 s step). ``objects`` is the network's error over
the dynamic objects only, ``@2 s`` its error at t = 2 s, ``obj pos`` the constant-position
baseline over the dynamic objects only (to compare with ``objects``), ``x1000 sq`` RPIN's
metric (Qi et al. 2021, its ``PredEvaluator``): 1000 x the mean squared centre error in units
of the scene's side, every tracked body (over our 6 s at 0.1 s, not RPIN's 10 s at 1 s). The
plot draws true
(solid) against predicted (dashed) tracks for a few actions.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from pik_kernel.action_space import TensorActionSpace
from pik_kernel.effects.network import NetworkEffects
from puzzles.families import get_family

STEPS = 61


def true_tracks(puzzle, actions, stride: int = 1) -> np.ndarray:
    """``m x T x n x 2`` true box centres (dynamic objects, then the tool) at every
    ``stride``-th clock step, padded."""
    short = puzzle.with_time_limit(6.0)
    out = []
    for a in actions:
        r = short.run(a)
        c = (r.boxes[..., :2] + r.boxes[..., 2:]) / 2
        out.append(c[np.minimum(np.arange(STEPS) * stride, len(r.times) - 1)])
    return np.stack(out)


def level_errors(puzzle, n: int, seed: int, weights: str = "vt"):
    model = NetworkEffects.pretrained(weights, puzzle)
    stride = max(1, round(model.step / puzzle.clock_step))
    actions, _ = TensorActionSpace(puzzle).sobol_candidates(3 * n, seed=seed)
    actions = actions[:n]
    truth = true_tracks(puzzle, actions, stride)
    obj, tool, _ = model.trajectories(actions)
    pred = torch.cat([obj, tool[:, :, None]], 2).numpy()
    D = obj.shape[2]
    err = np.linalg.norm(pred - truth, axis=-1)[:, 1:]  # m x 60 x n
    still = np.linalg.norm(truth[:, :1] - truth, axis=-1)[:, 1:]
    t = np.arange(1, STEPS)[None, :, None, None]
    const_v = truth[:, :1] + t * (truth[:, 1:2] - truth[:, :1])
    velocity = np.linalg.norm(const_v - truth[:, 1:], axis=-1)
    side = max(puzzle.width, puzzle.height)
    return {"network": err.mean(), "objects": err[..., :D].mean(), "at2s": err[:, 19].mean(),
            "position": still.mean(), "velocity": velocity.mean(),
            "position_objects": still[..., :D].mean(),
            "rpin": 1000 * ((err / side) ** 2).mean()}, (actions, truth, pred)


def puzzles_and_weights(family: str, split: str, weights: str | None, per_template: int
                        ) -> tuple[list[str], str]:
    """The split's puzzles (PHYRE: the first ``per_template`` of each template) and the
    weights (default the family's, or for a PHYRE fold the fold's)."""
    from pik_kernel.dynamics.weights import weights_name

    names = get_family(family).puzzle_names(split)
    if family == "phyre":
        from pik_kernel.dynamics.train import per_template as first

        names = first(names, per_template)[0]
        parts = split.split(":")
        weights = weights or weights_name(family, ":".join([*parts[:-1], "train"]))
    return names, weights or family


def plot(examples, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from puzzles.render import draw_scene

    fig, axes = plt.subplots(1, len(examples), figsize=(4 * len(examples), 4))
    for ax, (puzzle, actions, truth, pred) in zip(np.atleast_1d(axes), examples):
        a = actions[0]
        ax.imshow(np.asarray(draw_scene(puzzle, tool=(a.tool, a.x, a.y), scale=0.5)),
                  extent=(0, puzzle.width, 0, puzzle.height))
        for k in range(truth.shape[2]):
            ax.plot(truth[0, :, k, 0], truth[0, :, k, 1], "-", lw=2, color=f"C{k}")
            ax.plot(pred[0, :, k, 0], pred[0, :, k, 1], "--", lw=2, color=f"C{k}")
        ax.set_title(f"{puzzle.name}: {a.tool} at ({a.x:.0f}, {a.y:.0f})", fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle("true (solid) and predicted (dashed) box-centre tracks, 6 s")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--actions", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--plot", default=None)
    ap.add_argument("--family", default="vt")
    ap.add_argument("--split", default="test")
    ap.add_argument("--weights", default=None,
                    help="shipped name or weights.pt (default: the family's, or the fold's)")
    ap.add_argument("--tasks-per-template", type=int, default=2,
                    help="PHYRE: tasks per template of the split")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    names, weights = puzzles_and_weights(args.family, args.split, args.weights,
                                         args.tasks_per_template)
    fam = get_family(args.family)
    rows, examples = [], []
    print(f"weights: {weights}")
    print(f"{'level':<14}{'network':>9}{'objects':>9}{'@2 s':>8}{'const pos':>11}"
          f"{'const vel':>11}{'obj pos':>9}{'x1000 sq':>10}   (box-centre L2 error, px, "
          "mean over 6 s)")
    for i, name in enumerate(names):
        puzzle = fam.load_puzzle(name)
        e, ex = level_errors(puzzle, args.actions, args.seed + i, weights)
        rows.append(e)
        if name in ("Catapult", "Launch_A", "SeeSaw", "Towers_A"):
            examples.append((puzzle, *ex))
        print(f"{name:<14}{e['network']:>9.1f}{e['objects']:>9.1f}{e['at2s']:>8.1f}"
              f"{e['position']:>11.1f}{e['velocity']:>11.1f}{e['position_objects']:>9.1f}"
              f"{e['rpin']:>10.2f}")
    mean = {k: float(np.mean([r[k] for r in rows])) for k in rows[0]}
    print(f"{'mean':<14}{mean['network']:>9.1f}{mean['objects']:>9.1f}{mean['at2s']:>8.1f}"
          f"{mean['position']:>11.1f}{mean['velocity']:>11.1f}"
          f"{mean['position_objects']:>9.1f}{mean['rpin']:>10.2f}")
    if args.plot and examples:
        plot(examples, args.plot)
        print(f"plot: {args.plot}")


if __name__ == "__main__":
    main()
