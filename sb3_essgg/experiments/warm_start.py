"""RL learning curves with and without the imitation warm start (SB3 A2C).

Usage::

    python -m sb3_essgg.experiments.warm_start --encoder logs/pretrain/encoder.pt \
        [--conf hyperparams/a2c_graph.py] [--timesteps 20000] [--seeds 0 1] [--window 2000] \
        [--out logs/compare]

Both variants take the rl-zoo hyperparams of ``--conf`` (default ``a2c_graph.py``); the extractor
kwargs are replaced by the encoder's (``vision``, ``graph_hidden``, …, read from the file) so
the two runs differ only in ``pretrained_encoder``: ``scratch`` initialises the extractor as
usual, ``warm`` loads it from ``--encoder`` (policy and value heads fresh in both, thesis 6.4.2).
Episodes are logged by :class:`~sb3_essgg.callbacks.EpisodeMetricsCallback` into
``OUT/<variant>_seed<k>/progress.csv`` once per ``--window`` steps; the table of mean Node Recall
and mean steps per window is printed and written to ``OUT/curves.md`` and ``OUT/curves.json``.
"""

from __future__ import annotations

import argparse
import copy
import csv
import importlib
import json
import math
import runpy
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3 import A2C
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import configure

from sb3_essgg import ENV_ID  # importing sb3_essgg registers ESSGG-v0
from sb3_essgg.callbacks import EpisodeMetricsCallback
from sb3_essgg.features.encoder_file import read_encoder
from sb3_essgg.scripts import run_command
from sb3_essgg.zoo.blocks import CACHED_VISION

VARIANTS = ("scratch", "warm")
#: zoo keys handled here; the rest go to the A2C constructor.
_ZOO_KEYS = ("policy", "n_timesteps", "n_envs", "env_kwargs", "env_wrapper", "callback")


def _import(path: str) -> Any:
    module, _, name = path.rpartition(".")
    return getattr(importlib.import_module(module), name)


def load_conf(conf: str | Path, env_id: str = ENV_ID) -> dict[str, Any]:
    """The ``hyperparams[env_id]`` dict of an rl-zoo ``.py`` hyperparams file."""
    return copy.deepcopy(runpy.run_path(str(conf))["hyperparams"][env_id])


def run(variant: str, seed: int, encoder: str, conf: dict[str, Any], timesteps: int,
        window: int, out: Path, reuse: bool = False) -> Path:
    """Train one A2C run; returns its ``progress.csv``. With ``reuse``, a finished run of
    the same variant, seed, steps and extractor architecture in ``out`` is kept as is."""
    payload = read_encoder(encoder)
    arch = dict(payload["extractor_kwargs"])
    run_dir = out / f"{variant}_seed{seed}"
    done = run_dir / "run.json"
    if reuse and done.is_file():
        old = json.loads(done.read_text())
        if (old["variant"], old["seed"], old["timesteps"], old.get("arch")) == (
                variant, seed, timesteps, arch):
            return run_dir / "progress.csv"
    hp = copy.deepcopy(conf)
    policy_kwargs = hp.pop("policy_kwargs", {})
    fe_kwargs = {**policy_kwargs.get("features_extractor_kwargs", {}), **arch}
    if variant == "warm":
        fe_kwargs["pretrained_encoder"] = str(encoder)
    policy_kwargs["features_extractor_kwargs"] = fe_kwargs
    env_kwargs = hp.get("env_kwargs", {})
    wrapper = hp.get("env_wrapper") or (CACHED_VISION if arch["vision"] == "cached" else None)
    if isinstance(wrapper, list | dict):
        raise ValueError(f"env_wrapper {wrapper!r}: only a single wrapper path is supported")
    unknown = set(hp) - set(_ZOO_KEYS) - set(A2C.__init__.__code__.co_varnames)
    if unknown:
        raise ValueError(f"hyperparams keys {sorted(unknown)} are not supported here")
    n_envs = int(hp.get("n_envs", 1))
    algo_kwargs = {k: v for k, v in hp.items() if k not in _ZOO_KEYS}
    per_iteration = n_envs * int(algo_kwargs.get("n_steps", 5))
    if window % per_iteration:
        raise ValueError(f"--window {window} must be a multiple of n_envs·n_steps = "
                         f"{per_iteration}")
    env = make_vec_env(ENV_ID, n_envs=n_envs, seed=seed, env_kwargs=env_kwargs,
                       wrapper_class=_import(wrapper) if wrapper else None)
    model = A2C(hp.get("policy", "MultiInputPolicy"), env, seed=seed, device="cpu",
                policy_kwargs=policy_kwargs, **algo_kwargs)
    model.set_logger(configure(str(run_dir), ["csv"]))
    t0 = time.perf_counter()
    model.learn(timesteps, callback=EpisodeMetricsCallback(),
                log_interval=window // per_iteration)
    env.close()
    (run_dir / "run.json").write_text(json.dumps(
        {"variant": variant, "seed": seed, "encoder": str(encoder), "timesteps": timesteps,
         "arch": arch, "seconds": round(time.perf_counter() - t0, 1),
         "policy_kwargs": repr(policy_kwargs),
         "algo_kwargs": algo_kwargs, "env_kwargs": env_kwargs}, indent=2))
    return run_dir / "progress.csv"


def read_curve(progress: Path) -> list[dict[str, float]]:
    """Rows ``{"timesteps", "node_recall", "steps", "episodes"}`` of a ``progress.csv``."""
    rows = []
    with open(progress) as fh:
        for r in csv.DictReader(fh):
            def num(key: str, row: dict[str, str] = r) -> float:
                value = row.get(key, "")
                return float(value) if value not in ("", None) else math.nan

            rows.append({"timesteps": num("time/total_timesteps"),
                         "node_recall": num("essgg/node_recall"), "steps": num("essgg/steps"),
                         "episodes": num("essgg/episodes")})
    return rows


def table(curves: dict[str, list[list[dict[str, float]]]]) -> str:
    """Markdown table: per window, mean over seeds of Node Recall / mean steps per variant."""
    names = list(curves)
    n = min(len(c) for runs in curves.values() for c in runs)
    head = "| steps | " + " | ".join(f"{v} Node Recall | {v} Mean Steps" for v in names) + " |"
    lines = [head, "|" + "---|" * (1 + 2 * len(names))]
    for i in range(n):
        cells = [f"{int(curves[names[0]][0][i]['timesteps'])}"]
        for v in names:
            for key, fmt in (("node_recall", "{:.3f}"), ("steps", "{:.1f}")):
                vals = [c[i][key] for c in curves[v] if not math.isnan(c[i][key])]
                cells.append(fmt.format(np.mean(vals)) if vals else "–")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = argparse.ArgumentParser(description="A2C with vs without the imitation warm start.")
    p.add_argument("--encoder", required=True, help="encoder.pt of sb3_essgg.imitation.pretrain")
    p.add_argument("--conf", default="hyperparams/a2c_graph.py")
    p.add_argument("--timesteps", type=int, default=20_000)
    p.add_argument("--seeds", type=int, nargs="+", default=[0])
    p.add_argument("--window", type=int, default=2000, help="steps per table row / log dump")
    p.add_argument("--variants", nargs="+", choices=VARIANTS, default=list(VARIANTS))
    p.add_argument("--out", type=Path, default=Path("logs/compare"))
    p.add_argument("--reuse", action="store_true",
                   help="keep finished runs in OUT with the same variant/seed/steps/extractor")
    p.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's)")
    a = p.parse_args(argv)
    if a.threads:
        torch.set_num_threads(a.threads)
    conf = load_conf(a.conf)
    a.out.mkdir(parents=True, exist_ok=True)
    curves: dict[str, list[list[dict[str, float]]]] = {}
    for seed in a.seeds:
        for variant in a.variants:
            progress = run(variant, seed, a.encoder, conf, a.timesteps, a.window, a.out,
                           a.reuse)
            curves.setdefault(variant, []).append(read_curve(progress))
            print(f"{variant} seed {seed}: done → {progress}", flush=True)
    text = table(curves)
    (a.out / "curves.md").write_text(text + "\n")
    (a.out / "curves.json").write_text(json.dumps(
        {"encoder": a.encoder, "conf": a.conf, "seeds": a.seeds, "curves": curves}, indent=2))
    print(text)
    return curves


if __name__ == "__main__":
    run_command(main)
