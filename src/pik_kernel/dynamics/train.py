r"""Training the dynamics network on a family's training puzzles, resumably.

:func:`train` fits :class:`~pik_kernel.dynamics.network.DynamicsNetwork` to the cached rollouts
of :mod:`~pik_kernel.dynamics.data` by mean squared error on every body's predicted
trajectory. A held-out set of training puzzles (:func:`validation_split`: one variation of each
level) measures progress; the weights with the lowest validation box-centre error are kept.

A checkpoint (model, optimiser, schedule, position in the epoch, best weights so far) is
written atomically every ``checkpoint_every`` batches and at each epoch's end; a run started
again with the same output folder continues from it, and because each epoch's order of batches
is a function of the seed and the epoch alone, a killed and resumed run visits the same batches
as an uninterrupted one.
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np
import torch

from pik_kernel.dynamics.data import (
    GUIDED,
    NONE,
    DataConfig,
    PuzzleData,
    default_cache,
    generate,
    load_puzzle_data,
    stack,
)
from pik_kernel.dynamics.network import UNIT, DynamicsNetwork, NetworkConfig
from pik_kernel.dynamics.scene import SceneBank, ToolShape, puzzle_scene, tool_shape
from pik_kernel.dynamics.weights import shipped_path, weights_name, write_checksum
from puzzles.families import Family, get_family

__all__ = ["TrainConfig", "TrainingSet", "family_data", "load_training_set", "per_template",
           "train", "train_family", "validation_split"]


def family_data(family: str | Family) -> DataConfig:
    r"""The training-data settings of a family: its
    :attr:`~puzzles.families.base.Family.training_data` over :class:`DataConfig`'s defaults.

    Raises:
        ValueError: an unknown family, or a setting :class:`DataConfig` does not have (named,
            with the family).
    """
    fam = get_family(family)
    known = {f.name for f in fields(DataConfig)}
    unknown = sorted(set(fam.training_data) - known)
    if unknown:
        raise ValueError(f"family {fam.name!r}: training_data has no DataConfig field(s) "
                         f"{unknown}; fields are {sorted(known)}")
    return DataConfig(**fam.training_data)


@dataclass(frozen=True)
class TrainConfig:
    r"""The optimisation.

    Attributes:
        epochs: passes over the training puzzles' data.
        batch_size: actions per batch.
        lr: Adam's peak learning rate (cosine decay to 1% of it).
        weight_decay: AdamW's weight decay.
        angle_weight: weight of the turn's squared error against the displacement's.
        seed: seeds the initial weights and each epoch's batch order.
        checkpoint_every: batches between checkpoints.
        threads: torch CPU threads (on a machine shared with other work, 1 is often faster:
            a thread that waits for a busy core stalls the other). A resumed run may use
            another count (and another ``checkpoint_every``).
    """

    epochs: int = 40
    batch_size: int = 256
    lr: float = 1e-3
    weight_decay: float = 1e-5
    angle_weight: float = 0.01
    seed: int = 0
    checkpoint_every: int = 100
    threads: int = 2


def validation_split(names: Sequence[str]) -> tuple[list[str], list[str]]:
    r"""Hold out the last variation (in name order) of each level.

    A variation's level is its name up to the last ``_`` (``Basic_Basic_20240419-224009`` is
    a variation of ``Basic_Basic``); a level with a single puzzle stays in training.

    Returns:
        ``(train, validation)`` names, each in the input order.
    """
    groups: dict[str, list[str]] = {}
    for n in names:
        groups.setdefault(n.rsplit("_", 1)[0], []).append(n)
    held = {sorted(g)[-1] for g in groups.values() if len(g) > 1}
    return [n for n in names if n not in held], [n for n in names if n in held]


def per_template(names: Sequence[str], k: int, validation_every: int = 4
                 ) -> tuple[list[str], list[str]]:
    r"""The first ``k`` tasks of each template (a name's template: up to its last ``:``,
    PHYRE's ``00007:008`` is of ``00007``), and for validation the next task of every
    ``validation_every``-th template (in sorted order; a template with no more tasks gives
    none).

    Returns:
        ``(train, validation)`` names, each in the input order.
    """
    if k < 1:
        raise ValueError(f"tasks per template must be >= 1, got {k!r}")
    groups: dict[str, list[str]] = {}
    for n in names:
        groups.setdefault(n.rpartition(":")[0] or n, []).append(n)
    train_set = {n for g in groups.values() for n in g[:k]}
    held = {g[k] for i, (_, g) in enumerate(sorted(groups.items()))
            if i % validation_every == 0 and len(g) > k}
    return [n for n in names if n in train_set], [n for n in names if n in held]


class TrainingSet:
    r"""Tensors of many puzzles' rollouts, ready to batch.

    Attributes:
        bank: the puzzles' :class:`~pik_kernel.dynamics.scene.SceneBank`.
        puzzle, category: ``M`` indices.
        xy: ``M x 2`` placement points (px).
        tools: ``M`` placed-body shapes (``None``: no action).
        target: ``M x N x steps x 3``; mask: ``M x N``.
    """

    def __init__(self, bank: SceneBank, data: Sequence[PuzzleData], spaces: Sequence) -> None:
        self.bank = bank
        sizes = [bank.num_objects(p) for p in range(len(data))]
        self.puzzle, self.category, _, self.target, self.mask = stack(data, sizes, bank.N)
        self.tools: list[ToolShape | None] = []
        xy = []
        for d, space in zip(data, spaces):
            shapes: dict[int, ToolShape] = {}
            for cat, vals in zip(d.category, d.values):
                if cat < 0:
                    self.tools.append(None)
                    xy.append((0.0, 0.0))
                    continue
                p = space.placement(space.join(int(cat), vals))
                key = (id(p.parts), p.radius)
                if key not in shapes:
                    shapes[key] = tool_shape(p.parts, p.radius)
                self.tools.append(shapes[key])
                xy.append((p.x, p.y))
        self.xy = torch.tensor(xy, dtype=bank.dtype).reshape(-1, 2)
        self._objects = torch.tensor(sizes)
        self._segments = torch.tensor([len(s.segments) for s in bank.scenes])

    def __len__(self) -> int:
        return len(self.puzzle)

    def batch(self, idx: torch.Tensor):
        r"""The graph, targets and masks of rows ``idx``, padded only as far as their own
        puzzles need (the placed body stays the last node)."""
        puzzles = self.puzzle[idx]
        g = self.bank.graph(puzzles, [self.tools[i] for i in idx.tolist()], self.xy[idx])
        d = int(self._objects[puzzles].max())
        s = max(int(self._segments[puzzles].max()), 1)
        keep = torch.tensor([*range(d), self.bank.N - 1])
        g = g._replace(**{k: getattr(g, k)[:, keep] for k in
                          ("centre", "points", "pads", "props", "mask")},
                       **{k: getattr(g, k)[:, :s] for k in ("segments", "seg_props", "seg_mask")})
        return g, self.target[idx][:, keep], self.mask[idx][:, keep]

    def batches(self, batch_size: int, generator: torch.Generator) -> list[torch.Tensor]:
        r"""One epoch's batches: shuffled, then sorted by puzzle size within groups of 32
        batches so that a batch pads little, then the batches shuffled."""
        order = torch.randperm(len(self), generator=generator)
        group = 32 * batch_size
        out = []
        for start in range(0, len(order), group):
            chunk = order[start:start + group]
            chunk = chunk[torch.argsort(self._objects[self.puzzle[chunk]], stable=True)]
            out += list(chunk.split(batch_size))
        return [out[i] for i in torch.randperm(len(out), generator=generator)]


def load_training_set(family: str, names: Sequence[str], cache: Path,
                      data_config: DataConfig) -> TrainingSet:
    r"""Load the cached data of ``names`` (see :func:`pik_kernel.dynamics.data.generate`).

    Raises:
        FileNotFoundError: a puzzle's data is missing or was made with other settings.
    """
    fam = get_family(family)
    data, scenes, spaces = [], [], []
    for n in names:
        d = load_puzzle_data(cache / f"{n}.npz", data_config)
        if d is None:
            raise FileNotFoundError(f"{cache / (n + '.npz')}: missing or made with other "
                                    "settings; generate the data first")
        p = fam.load_puzzle(n)
        data.append(d)
        scenes.append(puzzle_scene(p))
        spaces.append(p.action_space)
    return TrainingSet(SceneBank(scenes), data, spaces)


def trajectory_loss(pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor,
                    angle_weight: float) -> torch.Tensor:
    r"""Mean squared error over real bodies and steps: displacement plus weighted turn."""
    m = mask[..., None].to(pred.dtype)
    err = (pred - target) ** 2  # B x N x T x 3
    per = err[..., :2].sum(-1) + angle_weight * err[..., 2]
    return (per * m).sum() / (m.sum() * pred.shape[2]).clamp_min(1.0)


@torch.no_grad()
def evaluate(model: DynamicsNetwork, data: TrainingSet, angle_weight: float = 0.01,
             batch_size: int = 512) -> dict:
    r"""Validation loss and mean box-centre error (px) over real bodies and steps."""
    model.eval()
    sq = px = count = 0.0
    for start in range(0, len(data), batch_size):
        g, t, m = data.batch(torch.arange(start, min(start + batch_size, len(data))))
        p = model(g)
        w = m[..., None].to(p.dtype)
        sq += float(trajectory_loss(p, t, m, angle_weight) * (w.sum() * p.shape[2]))
        px += float(((p[..., :2] - t[..., :2]).norm(dim=-1) * w).sum()) * UNIT
        count += float(w.sum()) * p.shape[2]
    model.train()
    return {"loss": sq / max(count, 1.0), "error_px": px / max(count, 1.0)}


def _recipe(train_config: dict) -> dict:
    r"""The settings a resumed run must share (threads and checkpoint spacing may change)."""
    return {k: v for k, v in train_config.items() if k not in ("threads", "checkpoint_every")}


def _save(obj: dict, path: Path) -> None:
    tmp = path.with_suffix(".tmp")
    torch.save(obj, tmp)
    tmp.replace(path)


def train(train_set: TrainingSet, val_set: TrainingSet, out: Path,
          network: NetworkConfig | None = None, config: TrainConfig | None = None,
          meta: dict | None = None, progress: bool = True,
          stop_after: int | None = None) -> dict | None:
    r"""Train (or resume training) and write the best weights to ``out / "weights.pt"``.

    Args:
        train_set, val_set: from :func:`load_training_set`.
        out: folder of ``checkpoint.pt``, ``weights.pt`` and ``log.jsonl``.
        network: the network's sizes (default :class:`NetworkConfig`).
        config: the optimisation (default :class:`TrainConfig`).
        meta: stored with the weights (family, puzzles, data settings, ...).
        progress: show a progress bar.
        stop_after: return after this many batches, leaving the checkpoint as a killed run
            would (for tests of resumption).

    Returns:
        The summary stored with the weights (validation error, epochs, seconds); ``None`` when
        stopped by ``stop_after``.
    """
    from rich.progress import Progress

    network = network or NetworkConfig()
    config = config or TrainConfig()
    torch.set_num_threads(config.threads)
    out.mkdir(parents=True, exist_ok=True)
    ckpt_path = out / "checkpoint.pt"
    torch.manual_seed(config.seed)
    model = DynamicsNetwork(network)
    opt = torch.optim.AdamW(model.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    per_epoch = (len(train_set) + config.batch_size - 1) // config.batch_size
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, config.epochs * per_epoch,
                                                       eta_min=config.lr * 0.01)
    state = {"epoch": 0, "step": 0, "best": float("inf"), "best_model": None, "seconds": 0.0}
    if ckpt_path.exists():
        ck = torch.load(ckpt_path, weights_only=False)
        if ck["network"] != asdict(network) or _recipe(ck["train"]) != _recipe(asdict(config)):
            raise ValueError(f"{ckpt_path}: made with other settings ({ck['network']}, "
                             f"{ck['train']}); use another output folder")
        model.load_state_dict(ck["model"])
        opt.load_state_dict(ck["optimizer"])
        sched.load_state_dict(ck["scheduler"])
        state = ck["state"]

    def checkpoint() -> None:
        _save({"model": model.state_dict(), "optimizer": opt.state_dict(),
               "scheduler": sched.state_dict(), "state": state, "network": asdict(network),
               "train": asdict(config)}, ckpt_path)

    started = time.time() - state["seconds"]
    done = 0
    with Progress(disable=not progress) as bar:
        task = bar.add_task("training", total=config.epochs * per_epoch,
                            completed=state["epoch"] * per_epoch + state["step"])
        while state["epoch"] < config.epochs:
            batches = train_set.batches(config.batch_size, torch.Generator().manual_seed(
                config.seed * 1000 + state["epoch"]))
            while state["step"] < len(batches):
                g, t, m = train_set.batch(batches[state["step"]])
                loss = trajectory_loss(model(g), t, m, config.angle_weight)
                opt.zero_grad()
                loss.backward()
                torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
                opt.step()
                sched.step()
                state["step"] += 1
                bar.update(task, advance=1, description=f"epoch {state['epoch'] + 1} "
                           f"loss {loss.item():.4f}")
                if state["step"] % config.checkpoint_every == 0:
                    state["seconds"] = time.time() - started
                    checkpoint()
                done += 1
                if stop_after is not None and done >= stop_after:
                    return None
            val = evaluate(model, val_set, config.angle_weight)
            if val["error_px"] < state["best"]:
                state["best"] = val["error_px"]
                state["best_model"] = {k: v.clone() for k, v in model.state_dict().items()}
                state["best_val"] = val
            with open(out / "log.jsonl", "a") as f:
                f.write(json.dumps({"epoch": state["epoch"] + 1, **val}) + "\n")
            state["epoch"] += 1
            state["step"] = 0
            state["seconds"] = time.time() - started
            checkpoint()
    summary = {"validation": state.get("best_val"), "epochs": config.epochs,
               "train_actions": len(train_set), "validation_actions": len(val_set),
               "seconds": round(state["seconds"], 1)}
    _save({"model": state["best_model"], "network": asdict(network), "train": asdict(config),
           "meta": meta or {}, "summary": summary}, out / "weights.pt")
    return summary


def train_family(family: str, out: Path, cache: Path | None = None,
                 data_config: DataConfig | None = None, network: NetworkConfig | None = None,
                 config: TrainConfig | None = None, puzzles: int | None = None,
                 n_jobs: int = 2, ship: bool = False, progress: bool = True,
                 split: str | None = None, tasks_per_template: int | None = None) -> dict:
    r"""Generate (or reuse) the cached data of ``family``'s training split, train, and
    optionally ship the weights into the package.

    Args:
        family: a registered family; its training split is the data, never its test split.
        out: the training folder (a run started again on it resumes).
        cache: the data cache (default :func:`~pik_kernel.dynamics.data.default_cache`).
        data_config: the action mix (default the family's, :func:`family_data`).
        network: the network's sizes.
        config: the optimisation.
        puzzles: use only the first ``puzzles`` training puzzles (a smoke run).
        n_jobs: processes that generate data.
        ship: copy the weights to the package's data folder with their checksum (named by
            :func:`~pik_kernel.dynamics.weights.weights_name`: ``dynamics-vt.pt``,
            ``dynamics-phyre-cross-0.pt``).
        progress: show progress bars.
        split: the training split (default the family's training split; PHYRE:
            ``"cross:K:train"`` or ``"within:K:train"``, one network per fold). Only names of
            a split ending in ``train`` are accepted.
        tasks_per_template: train on the first ``k`` tasks of each template and validate on
            the next task of every 4th (:func:`per_template`); default: every puzzle, one
            variation of each level held out (:func:`validation_split`).

    Returns:
        The training summary, with ``"weights"``: the written weights file.
    """
    fam = get_family(family)
    data_config = data_config or family_data(fam)
    if split is None:
        if len(fam.splits) < 2:
            raise ValueError(f"family {family!r} has no training split (splits: {fam.splits})")
        names = fam.puzzle_names(fam.splits[1])
    else:
        if not split.split(":")[-1] == "train":
            raise ValueError(f"--split {split!r} is not a training split (a split ending in "
                             "'train'; the network must never see the test puzzles)")
        names = fam.puzzle_names(split)
    if tasks_per_template:
        names, val_names = per_template(names, tasks_per_template)
        names = names[:puzzles] if puzzles else names
        val_names = val_names or names[-1:]
        train_names = [n for n in names if n not in val_names]
        names = train_names + val_names
    else:
        names = names[:puzzles] if puzzles else names
        train_names, val_names = validation_split(names)
        if not val_names:
            train_names, val_names = names[:-1], names[-1:]
    cache = cache or default_cache(family)
    generate(family, names, cache, data_config, n_jobs=n_jobs, progress=progress)
    step = fam.load_puzzle(names[0]).clock_step * data_config.stride
    meta = {"family": family, "train_puzzles": train_names, "validation_puzzles": val_names,
            "data": asdict(data_config)}
    if split is not None:
        meta["split"] = split
    if data_config.stride != 1:
        meta["step"] = step  # seconds between predicted steps (VT's: its clock step)
    if data_config.solve_share > 0:
        meta["data_obtained"] = data_summary(cache, names, data_config)
    summary = train(load_training_set(family, train_names, cache, data_config),
                    load_training_set(family, val_names, cache, data_config),
                    out, network, config, meta, progress)
    weights = out / "weights.pt"
    if ship:
        import shutil

        target = shipped_path(weights_name(family, split))
        shutil.copyfile(weights, target)
        write_checksum(target)
        weights = target
    return {**summary, "weights": str(weights), **({"data_obtained": meta["data_obtained"]}
                                                    if "data_obtained" in meta else {})}


def data_summary(cache: Path, names: Sequence[str], data_config: DataConfig) -> dict:
    r"""What the cached data of ``names`` hold: actions, and of them no action, solving (and
    how many tasks have any), failing, and the Sobol / perturbed shares."""
    tot = {"tasks": 0, "actions": 0, "none": 0, "solving": 0, "failing": 0, "guided": 0,
           "tasks_with_solving": 0}
    for n in names:
        d = load_puzzle_data(cache / f"{n}.npz", data_config)
        if d is None:
            continue
        solved = d.solved if d.solved is not None else np.zeros(len(d.kind), bool)
        tot["tasks"] += 1
        tot["actions"] += len(d.kind)
        tot["none"] += int((d.kind == NONE).sum())
        tot["solving"] += int(solved.sum())
        tot["failing"] += int(((d.kind != NONE) & ~solved).sum())
        tot["guided"] += int((d.kind == GUIDED).sum())
        tot["tasks_with_solving"] += int(solved.any())
    tot["solving_share"] = round(tot["solving"] / max(tot["actions"], 1), 4)
    return tot
