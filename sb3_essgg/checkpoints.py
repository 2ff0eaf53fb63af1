"""Find and load rl-zoo checkpoints (``-f logs`` layout: ``logs/<algo>/ESSGG-v0_<id>/``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import yaml

from sb3_essgg import ENV_ID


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


def training_config(run: Path) -> dict[str, Any]:
    """The hyperparameters the run was trained with (the zoo's ``config.yml``).

    rl-zoo writes this file with Python tags, so it is read with yaml's unsafe loader, as the
    zoo's own enjoy script does: only load runs you trust.
    """
    config = run / ENV_ID / "config.yml"
    if not config.is_file():
        raise FileNotFoundError(f"{config} not found: is {run} an rl-zoo run folder?")
    with open(config) as fh:
        return dict(yaml.load(fh, Loader=yaml.UnsafeLoader))  # noqa: S506


def make_eval_env(config: dict[str, Any], **overrides: Any) -> gym.Env:
    """``ESSGG-v0`` built like the run's training env (``env_kwargs`` and ``env_wrapper``),
    with ``overrides`` (e.g. ``scenes``, ``max_steps``) applied to the env kwargs."""
    from rl_zoo3.utils import get_wrapper_class

    env = gym.make(ENV_ID, **{**dict(config.get("env_kwargs") or {}), **overrides})
    wrapper = get_wrapper_class(config)
    return wrapper(env) if wrapper is not None else env


def check_compatible(model: Any, env: gym.Env, config: dict[str, Any],
                     allow_visibility_change: bool = False) -> None:
    """Refuse an env whose observations the checkpoint cannot read, or (unless allowed) whose
    ``visibility_update`` differs from training; the message says what differs."""
    trained, given = model.observation_space, env.observation_space
    problems = []
    for key in sorted(set(trained.spaces) | set(given.spaces)):
        a, b = trained.spaces.get(key), given.spaces.get(key)
        if a is None or b is None:
            problems.append(f"{key!r} only in the {'env' if a is None else 'checkpoint'}")
        elif a != b:
            problems.append(f"{key!r}: checkpoint {a}, env {b}")
    if problems:
        raise ValueError("checkpoint and env observations differ (capacities max_nodes/"
                         "max_edges, image_size, observe_rgb or the vision wrapper): "
                         + "; ".join(problems))
    mode = (config.get("env_kwargs") or {}).get("visibility_update", "every_step")
    now = env.unwrapped.visibility_update
    if mode != now and not allow_visibility_change:
        raise ValueError(f"checkpoint was trained with visibility_update={mode!r}, env uses "
                         f"{now!r}; pass --allow-visibility-change to evaluate it anyway")


def load_model(algo: str, folder: str | Path, exp_id: int = 0, load_best: bool = False,
               device: str = "cpu") -> tuple[Any, dict[str, Any], Path]:
    """(model, training hyperparameters, checkpoint path) of a zoo run."""
    from rl_zoo3 import ALGOS

    from sb3_essgg.zoo import register_zoo

    register_zoo()
    if algo not in ALGOS:
        raise ValueError(f"unknown algo {algo!r}: expected one of {sorted(ALGOS)}")
    run = experiment_dir(folder, algo, exp_id)
    path = checkpoint_path(run, load_best)
    return (load_checkpoint(ALGOS[algo], path, device=device), training_config(run), path)


def load_checkpoint(algo_class: Any, path: str | Path, device: str = "cpu") -> Any:
    """``algo_class.load(path)`` without re-reading an imitation ``pretrained_encoder``.

    A model warm-started with ``ESSGGExtractor(pretrained_encoder=FILE)`` keeps FILE in its
    saved ``policy_kwargs``; SB3 would rebuild the extractor from it (and fail once FILE has
    moved) only for the saved weights to overwrite it. The kwarg is dropped for loading.
    """
    import zipfile

    from stable_baselines3.common.save_util import json_to_data

    try:
        with zipfile.ZipFile(path) as zf:
            data = json_to_data(zf.read("data").decode())
    except (OSError, KeyError, zipfile.BadZipFile, ValueError) as err:
        raise ValueError(f"checkpoint {str(path)!r} is not an SB3 model zip: {err}") from err
    custom: dict[str, Any] = {}
    kwargs = data.get("policy_kwargs") or {}
    fe_kwargs = kwargs.get("features_extractor_kwargs") or {}
    if fe_kwargs.get("pretrained_encoder"):
        custom["policy_kwargs"] = {**kwargs, "features_extractor_kwargs": {
            **fe_kwargs, "pretrained_encoder": None}}
    return algo_class.load(path, device=device, custom_objects=custom)
