"""Find and load rl-zoo checkpoints (``-f logs`` layout: ``logs/<algo>/ESSGG-v0_<id>/``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

ENV_ID = "ESSGG-v0"


def experiment_dir(folder: str | Path, algo: str, exp_id: int = 0) -> Path:
    """``folder/algo/ESSGG-v0_<exp_id>``; ``exp_id=0`` picks the latest experiment."""
    root = Path(folder) / algo
    runs = sorted((int(p.name.rsplit("_", 1)[1]), p) for p in root.glob(f"{ENV_ID}_*")
                  if p.name.rsplit("_", 1)[1].isdigit())
    if not runs:
        raise FileNotFoundError(f"no {ENV_ID}_<id> experiments under {root}")
    if exp_id == 0:
        return runs[-1][1]
    found = dict(runs).get(exp_id)
    if found is None:
        raise FileNotFoundError(f"experiment {exp_id} not found under {root}; have "
                                f"{[i for i, _ in runs]}")
    return found


def checkpoint_path(run: Path, load_best: bool = False) -> Path:
    """The final model (``ESSGG-v0.zip``) or, with ``load_best``, ``best_model.zip``."""
    path = run / ("best_model.zip" if load_best else f"{ENV_ID}.zip")
    if not path.is_file():
        raise FileNotFoundError(f"checkpoint {path} does not exist"
                                + (" (train with --eval-freq to get a best model)"
                                   if load_best else ""))
    return path


def training_env_kwargs(run: Path) -> dict[str, Any]:
    """The ``env_kwargs`` the run was trained with (from the zoo's ``args.yml``/``config.yml``).

    These files are written by rl-zoo with Python tags, so they are read with yaml's unsafe
    loader, as the zoo's own enjoy script does: only load runs you trust.
    """
    config = run / ENV_ID / "config.yml"
    if not config.is_file():
        raise FileNotFoundError(f"{config} not found: is {run} an rl-zoo run folder?")
    with open(config) as fh:
        hyperparams = dict(yaml.load(fh, Loader=yaml.UnsafeLoader))  # noqa: S506
    return dict(hyperparams.get("env_kwargs") or {})


def load_model(algo: str, folder: str | Path, exp_id: int = 0, load_best: bool = False,
               device: str = "cpu") -> tuple[Any, dict[str, Any], Path]:
    """(model, training env_kwargs, checkpoint path) of a zoo run."""
    from rl_zoo3 import ALGOS

    if algo not in ALGOS:
        raise ValueError(f"unknown algo {algo!r}: expected one of {sorted(ALGOS)}")
    run = experiment_dir(folder, algo, exp_id)
    path = checkpoint_path(run, load_best)
    return ALGOS[algo].load(path, device=device), training_env_kwargs(run), path
