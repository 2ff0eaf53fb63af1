"""Imitation pretraining of the feature encoder (thesis 6.4.2): behavioural cloning.

Usage::

    python -m sb3_essgg.imitation.pretrain --demos data/demos --out logs/pretrain \
        [--vision none|cached|frozen|finetune] [--epochs 100] [--patience 10] \
        [--batch-size 8] [--lr 1e-4] [--seed 0] [--resume] [--graph-hidden 256] \
        [--lstm-hidden 512]

An :class:`~sb3_essgg.imitation.model.ImitationAgent` (extractor + 2-layer LSTM + MLP head)
learns the expert's flat action with class-weighted cross-entropy (weights ∝ 1 / frequency in
the training split), Adam, gradient clipping 0.5, on an 85/15 split *by trajectory*. Each epoch
it validates; the best validation top-1 accuracy (ties: lower loss) is checkpointed, and
``--patience`` epochs without improvement stop training. Files in ``--out`` (all written
atomically: temporary file, then ``os.replace``):

* ``encoder.pt`` — the best epoch's extractor (:mod:`sb3_essgg.features.encoder_file`), for
  ``ESSGGExtractor(pretrained_encoder=…)``; the LSTM and head are discarded (thesis);
* ``best.pt`` — the whole best agent; ``state.pt`` — resumable state after the last epoch;
* ``metrics.json`` — per-epoch train/val loss and top-1 accuracy, the split and the weights.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import torch
import torch.nn.functional as F
from gymnasium import spaces
from torch.utils.data import DataLoader, Subset
from tqdm import tqdm

from sb3_essgg.envs.motion import N_ACTIONS
from sb3_essgg.expert.generate import load_demos
from sb3_essgg.features.encoder_file import save_encoder
from sb3_essgg.features.extractor import VISION_MODES
from sb3_essgg.imitation.dataset import (
    PadCollate,
    TrajectoryDataset,
    add_cached_features,
    class_weights,
    label_counts,
    observation_space_for,
    split_by_trajectory,
)
from sb3_essgg.imitation.model import ImitationAgent
from sb3_essgg.io import atomic_torch_save, atomic_write_json, ensure_writable_dir, read_file
from sb3_essgg.scripts import run_command

GRAD_CLIP = 0.5  # thesis Table 8
#: Config entries that may change on --resume (they do not change what an epoch computes).
RESUMABLE_CHANGES = ("epochs", "patience", "device", "progress")


def run_epoch(agent: ImitationAgent, loader: DataLoader, weights: torch.Tensor,
              device: torch.device, optimizer: torch.optim.Optimizer | None = None,
              progress: bool = False, desc: str = "") -> dict[str, float]:
    """One pass over ``loader``; trains when ``optimizer`` is given, else evaluates.

    Returns ``loss`` (class-weighted cross-entropy over all valid steps, i.e. Σ w_y·nll / Σ w_y),
    ``accuracy`` (top-1 over valid steps) and ``balanced_accuracy`` (mean per-class recall)."""
    train = optimizer is not None
    agent.train(train)
    loss_sum = weight_sum = 0.0
    preds, targets = [], []
    with torch.set_grad_enabled(train):
        for batch in tqdm(loader, desc=desc, leave=False, disable=not progress, unit="batch"):
            batch = batch.to(device)
            logits = agent(batch.obs, batch.lengths)  # (N, 15), valid steps only
            labels = batch.labels[batch.mask]  # (N,), same row-major order
            w_sum = weights[labels].sum()
            loss = F.cross_entropy(logits, labels, weight=weights, reduction="sum")
            if train:
                optimizer.zero_grad(set_to_none=True)
                (loss / w_sum.clamp_min(1e-12)).backward()  # the batch's weighted mean
                torch.nn.utils.clip_grad_norm_(agent.parameters(), GRAD_CLIP)
                optimizer.step()
            loss_sum += float(loss.detach())
            weight_sum += float(w_sum)
            preds.append(logits.argmax(-1).cpu())
            targets.append(labels.cpu())
    pred, target = torch.cat(preds), torch.cat(targets)
    recalls = [float((pred[target == c] == c).float().mean()) for c in target.unique()]
    return {"loss": loss_sum / max(weight_sum, 1e-12),
            "accuracy": float((pred == target).float().mean()),
            "balanced_accuracy": float(np.mean(recalls))}


@dataclass(frozen=True)
class PretrainConfig:
    """Everything :func:`pretrain` needs; the CLI builds one from its flags (same names, ``-``
    for ``_``). Its :meth:`recorded` form is stored in ``metrics.json`` / ``state.pt`` and is
    what ``--resume`` compares (all but :data:`RESUMABLE_CHANGES` must match).

    Attributes:
        demos: folder of expert demos (:func:`~sb3_essgg.expert.generate.load_demos`).
        out: output folder (created).
        vision: extractor vision mode, one of ``VISION_MODES``.
        epochs: maximum number of epochs.
        patience: stop after this many epochs without a better validation accuracy.
        batch_size: trajectories per batch.
        lr: Adam learning rate.
        seed: seed of the split, the initial weights and the per-epoch shuffles.
        resume: continue from ``out/state.pt`` when present.
        graph_hidden, graph_heads, graph_layers: HGT width (match the RL policy's), heads, layers.
        lstm_hidden, lstm_layers, head_hidden: sizes of the imitation LSTM and MLP head.
        val_fraction: share of the trajectories held out for validation, in (0, 1).
        vision_weights: ResNet18 ImageNet state-dict file (vision "frozen"/"finetune"/"cached").
        cache_dir: vision feature cache (vision "cached").
        device: torch device.
        progress: show tqdm bars.
    """

    demos: str | os.PathLike = "data/demos"
    out: str | os.PathLike = "logs/pretrain"
    vision: str = "none"
    epochs: int = 100
    patience: int = 10
    batch_size: int = 8
    lr: float = 1e-4
    seed: int = 0
    resume: bool = False
    graph_hidden: int = 256
    graph_heads: int = 4
    graph_layers: int = 2
    lstm_hidden: int = 512
    lstm_layers: int = 2
    head_hidden: int = 512
    val_fraction: float = 0.15
    vision_weights: str | None = None
    cache_dir: str | None = None
    device: str = "cpu"
    progress: bool = True

    def __post_init__(self) -> None:
        if self.vision not in VISION_MODES:
            raise ValueError(f"vision={self.vision!r}: expected one of {VISION_MODES}")

    @property
    def extractor_kwargs(self) -> dict[str, Any]:
        """``ESSGGExtractor`` keyword arguments of the agent (and of ``encoder.pt``)."""
        kwargs: dict[str, Any] = {"vision": self.vision, "graph_hidden": self.graph_hidden,
                                  "graph_heads": self.graph_heads,
                                  "graph_layers": self.graph_layers}
        if self.vision_weights and self.vision in ("finetune", "frozen"):
            kwargs["vision_weights"] = self.vision_weights
        return kwargs

    def recorded(self, demo_files: list[str], demo_sha256: list[str]) -> dict[str, Any]:
        """The ``config`` entry of ``metrics.json``: demo file names and their contents'
        SHA-256 instead of the folder (so ``--resume`` notices other demos of the same names)."""
        return {"demo_files": demo_files, "demo_sha256": demo_sha256, "vision": self.vision,
                "epochs": self.epochs, "patience": self.patience, "batch_size": self.batch_size,
                "lr": self.lr, "seed": self.seed, "val_fraction": self.val_fraction,
                "extractor_kwargs": self.extractor_kwargs, "lstm_hidden": self.lstm_hidden,
                "lstm_layers": self.lstm_layers, "head_hidden": self.head_hidden,
                "grad_clip": GRAD_CLIP, "device": self.device, "progress": self.progress}


class _Data(NamedTuple):
    """The demos as a dataset, split by trajectory."""

    dataset: TrajectoryDataset
    space: spaces.Dict
    names: list[str]  # demo file names, dataset order
    hashes: list[str]  # SHA-256 of each demo file's bytes, same order
    train_idx: list[int]
    val_idx: list[int]
    train_labels: torch.Tensor  # (steps,) long, expert actions of the training split
    val_labels: torch.Tensor


def _load_data(cfg: PretrainConfig) -> _Data:
    trajectories = load_demos(cfg.demos)
    if cfg.vision == "cached":
        add_cached_features(trajectories, cfg.vision_weights, cfg.cache_dir)
    space = observation_space_for(trajectories, cfg.vision)
    dataset = TrajectoryDataset(trajectories, space)
    train_idx, val_idx = split_by_trajectory(len(dataset), cfg.val_fraction, cfg.seed)
    return _Data(dataset, space, [Path(n).name for n in dataset.names],
                 [d["sha256"] for d in trajectories], train_idx, val_idx,
                 dataset.subset_labels(train_idx), dataset.subset_labels(val_idx))


def _initial_metrics(config: dict[str, Any], data: _Data, weights: torch.Tensor, out: Path
                     ) -> dict[str, Any]:
    """``metrics.json`` before the first epoch: config, split, label statistics, baseline."""
    majority = int(torch.bincount(data.train_labels, minlength=N_ACTIONS).argmax())
    return {
        "config": config,
        "split": {"train": [data.names[i] for i in data.train_idx],
                  "val": [data.names[i] for i in data.val_idx]},
        "train_steps": int(data.train_labels.numel()), "val_steps": int(data.val_labels.numel()),
        "train_label_counts": label_counts(data.train_labels),
        "class_weights": [round(float(w), 6) for w in weights.cpu()],
        "majority_class": majority,
        "majority_val_accuracy": float((data.val_labels == majority).float().mean()),
        "history": [], "best_epoch": None, "best_val_accuracy": None, "best_val_loss": None,
        "stopped": None, "encoder": str(out / "encoder.pt"),
    }


def _resume(state_path: Path, cfg: PretrainConfig, metrics: dict[str, Any],
            agent: ImitationAgent, optimizer: torch.optim.Optimizer, dev: torch.device
            ) -> tuple[int, int]:
    """Load ``state.pt`` into ``agent``, ``optimizer`` and ``metrics`` (in place) after checking
    that it was written with the same settings; returns ``(first epoch to run, bad epochs)``."""
    state = read_file(state_path, lambda p: torch.load(p, map_location=dev, weights_only=True),
                      "pretraining resume state",
                      "delete it (or drop --resume) to pretrain again from epoch 1")
    config = metrics["config"]
    old = {k: v for k, v in state["metrics"]["config"].items() if k not in RESUMABLE_CHANGES}
    new = {k: v for k, v in config.items() if k not in RESUMABLE_CHANGES}
    old_sha, new_sha = old.get("demo_sha256"), new["demo_sha256"]
    if old_sha is not None and old.get("demo_files") == new["demo_files"] and old_sha != new_sha:
        changed = [n for n, a, b in zip(new["demo_files"], old_sha, new_sha, strict=True)
                   if a != b]
        raise ValueError(f"--resume: {len(changed)} of {len(new_sha)} demo files differ in "
                         f"content from those {state_path} was trained on (e.g. {changed[:3]});"
                         " use another --out or drop --resume")
    if old != new:
        diff = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
        raise ValueError(f"--resume: {state_path} was written with other settings ({diff});"
                         " use another --out or drop --resume")
    agent.load_state_dict(state["agent"])
    optimizer.load_state_dict(state["optimizer"])
    metrics.update({k: state["metrics"][k] for k in (
        "history", "best_epoch", "best_val_accuracy", "best_val_loss", "stopped")})
    start, bad_epochs = int(state["epoch"]) + 1, int(state["bad_epochs"])
    if metrics["stopped"] == "early" and bad_epochs >= cfg.patience:
        start = cfg.epochs + 1  # stopped early, and still would with this --patience
    return start, bad_epochs


def _is_better(metrics: dict[str, Any], val: dict[str, float]) -> bool:
    """Higher validation top-1 accuracy than the best so far; ties: lower loss."""
    best_acc, best_loss = metrics["best_val_accuracy"], metrics["best_val_loss"]
    return best_acc is None or val["accuracy"] > best_acc or (
        val["accuracy"] == best_acc and val["loss"] < best_loss)


def _save_best(cfg: PretrainConfig, agent: ImitationAgent, space: spaces.Dict, epoch: int,
               row: dict[str, Any], config: dict[str, Any]) -> None:
    """``best.pt`` (the whole agent) and ``encoder.pt`` (its extractor) of this epoch."""
    out = Path(cfg.out)
    atomic_torch_save({"agent": agent.state_dict(), "epoch": epoch, "metrics": row,
                       "config": config}, out / "best.pt")
    save_encoder(out / "encoder.pt", agent.extractor, cfg.extractor_kwargs, space,
                 extra={"epoch": epoch, "val_accuracy": row["val_accuracy"],
                        "demos": str(cfg.demos)})


def pretrain(cfg: PretrainConfig) -> dict[str, Any]:
    """Train, checkpoint and early-stop as described in the module docstring; returns the
    content of ``metrics.json``."""
    out = ensure_writable_dir(cfg.out, "--out")  # before any work, not at the first save
    dev = torch.device(cfg.device)
    data = _load_data(cfg)
    weights = class_weights(data.train_labels).to(dev)
    torch.manual_seed(cfg.seed)
    agent = ImitationAgent(data.space, cfg.extractor_kwargs, cfg.lstm_hidden, cfg.lstm_layers,
                           cfg.head_hidden).to(dev)
    optimizer = torch.optim.Adam([p for p in agent.parameters() if p.requires_grad], lr=cfg.lr)
    metrics = _initial_metrics(cfg.recorded(data.names, data.hashes), data, weights, out)
    config = metrics["config"]
    start, bad_epochs = 1, 0
    state_path = out / "state.pt"
    if cfg.resume and state_path.is_file():
        start, bad_epochs = _resume(state_path, cfg, metrics, agent, optimizer, dev)
    collate = PadCollate(data.space)
    val_loader = DataLoader(Subset(data.dataset, data.val_idx), batch_size=cfg.batch_size,
                            shuffle=False, collate_fn=collate)
    bar = tqdm(range(start, cfg.epochs + 1), desc="pretrain", unit="epoch",
               disable=not cfg.progress, initial=start - 1, total=cfg.epochs)
    for epoch in bar:
        t0 = time.perf_counter()
        # A per-epoch generator: the shuffle of epoch k is the same whether or not resumed.
        gen = torch.Generator().manual_seed(cfg.seed * 100_003 + epoch)
        train_loader = DataLoader(Subset(data.dataset, data.train_idx),
                                  batch_size=cfg.batch_size, shuffle=True, generator=gen,
                                  collate_fn=collate)
        tr = run_epoch(agent, train_loader, weights, dev, optimizer, cfg.progress, "train")
        va = run_epoch(agent, val_loader, weights, dev, None, cfg.progress, "val")
        row = {"epoch": epoch, "train_loss": tr["loss"], "train_accuracy": tr["accuracy"],
               "val_loss": va["loss"], "val_accuracy": va["accuracy"],
               "val_balanced_accuracy": va["balanced_accuracy"],
               "seconds": round(time.perf_counter() - t0, 3)}
        metrics["history"].append(row)
        if _is_better(metrics, va):
            metrics.update(best_epoch=epoch, best_val_accuracy=va["accuracy"],
                           best_val_loss=va["loss"])
            bad_epochs = 0
            _save_best(cfg, agent, data.space, epoch, row, config)
        else:
            bad_epochs += 1
        metrics["stopped"] = ("early" if bad_epochs >= cfg.patience
                              else "epochs" if epoch == cfg.epochs else None)
        # Best files first, then the state: a crash in between only repeats this epoch.
        atomic_torch_save({"agent": agent.state_dict(), "optimizer": optimizer.state_dict(),
                           "epoch": epoch, "bad_epochs": bad_epochs, "metrics": metrics},
                          state_path)
        atomic_write_json(out / "metrics.json", metrics)
        bar.set_postfix(loss=f"{tr['loss']:.3f}", acc=f"{tr['accuracy']:.3f}",
                        val_acc=f"{va['accuracy']:.3f}", best=metrics["best_epoch"])
        if metrics["stopped"] == "early":
            break
    bar.close()
    atomic_write_json(out / "metrics.json", metrics)
    return metrics


def config_from_argv(argv: list[str] | None = None) -> PretrainConfig:
    """Parse the CLI flags (see the module docstring) into a :class:`PretrainConfig`; applies
    ``--threads`` (``torch.set_num_threads``) as a side effect."""
    p = argparse.ArgumentParser(description="Imitation pretraining of the ESSGG encoder.")
    p.add_argument("--demos", type=Path, default=Path("data/demos"))
    p.add_argument("--out", type=Path, default=Path("logs/pretrain"))
    p.add_argument("--vision", choices=VISION_MODES, default="none")
    p.add_argument("--epochs", type=int, default=100)
    p.add_argument("--patience", type=int, default=10,
                   help="stop after this many epochs without a better validation accuracy")
    p.add_argument("--batch-size", type=int, default=8)
    p.add_argument("--lr", type=float, default=1e-4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--resume", action="store_true", help="continue from OUT/state.pt")
    p.add_argument("--graph-hidden", type=int, default=256,
                   help="HGT width; match the RL policy's graph_hidden")
    p.add_argument("--graph-heads", type=int, default=4)
    p.add_argument("--graph-layers", type=int, default=2)
    p.add_argument("--lstm-hidden", type=int, default=512)
    p.add_argument("--lstm-layers", type=int, default=2)
    p.add_argument("--head-hidden", type=int, default=512)
    p.add_argument("--val-fraction", type=float, default=0.15)
    p.add_argument("--vision-weights", default=None, help="ResNet18 ImageNet state-dict file")
    p.add_argument("--cache-dir", default=None, help="vision feature cache (vision=cached)")
    p.add_argument("--device", default="cpu")
    p.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's)")
    p.add_argument("--no-progress", action="store_true")
    a = p.parse_args(argv)
    if a.threads:
        torch.set_num_threads(a.threads)  # fewer than the cores when sharing them
    if a.epochs < 1 or a.patience < 1 or a.batch_size < 1:
        p.error("--epochs, --patience and --batch-size must be ≥ 1")
    if a.seed < 0:
        p.error(f"--seed {a.seed}: expected an integer ≥ 0")
    if not 0 < a.val_fraction < 1:
        p.error("--val-fraction must be in (0, 1)")
    fields = {f.name for f in dataclasses.fields(PretrainConfig)} - {"progress"}
    return PretrainConfig(**{k: v for k, v in vars(a).items() if k in fields},
                          progress=not a.no_progress)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    cfg = config_from_argv(argv)
    m = pretrain(cfg)
    print(f"{cfg.out}: best val top-1 accuracy {m['best_val_accuracy']:.3f} at epoch "
          f"{m['best_epoch']} of {len(m['history'])} ({m['stopped']}; majority-class baseline "
          f"{m['majority_val_accuracy']:.3f}; {m['val_steps']} val steps in "
          f"{len(m['split']['val'])} trajectories) → {m['encoder']}")
    return m


if __name__ == "__main__":
    run_command(main)
