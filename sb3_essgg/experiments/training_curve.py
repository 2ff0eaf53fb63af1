"""Node Recall (and episode length) of the training episodes over env steps, from a zoo log
folder: the metric rl-zoo3's ``plot_train`` cannot draw (it knows reward, length, success).

Usage::

    python -m sb3_essgg.experiments.training_curve -f logs --algo ppo [--exp-id 1 2] \
        [--window 100] --out logs/node_recall.png

Reads the Monitor CSVs of each experiment (``<folder>/<algo>/ESSGG-v0_<id>/*.monitor.csv``,
with the ``node_recall`` column every shipped config logs) as SB3's ``load_results`` does,
through :func:`sb3_essgg.io.read_monitor_csv` (a torn last row is dropped with a warning, a
corrupt one in the middle names the file and line).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from sb3_essgg.arguments import count, index
from sb3_essgg.checkpoints import experiment_dir
from sb3_essgg.experiments.plots import finish_step_axes, mean_band, save_figure
from sb3_essgg.io import read_monitor_csv, table_files
from sb3_essgg.scripts import run_command


def training_episodes(run: Path) -> pd.DataFrame:
    """The training episodes of one zoo experiment in the order they ended, with
    ``env_step``, the env steps of all envs summed at each episode's end (approximate with
    several envs: episodes still running are not counted).

    :raises ValueError: the Monitor CSVs lack ``node_recall`` (a config without the
        project's ``monitor_kwargs``).
    """
    files = table_files(run, "*monitor.csv")
    if not files:
        raise FileNotFoundError(f"{run}: no Monitor CSV (*.monitor.csv) in this experiment "
                                "folder; expected a zoo experiment folder")
    parts = [read_monitor_csv(p, "the training episodes of this file are lost; plot the "
                                 "other experiments") for p in files]
    start = min(header["t_start"] for _, header in parts)
    for df, header in parts:  # wall-clock times from the first env's start, as load_results
        df["t"] += header["t_start"] - start
    df = pd.concat([df for df, _ in parts], ignore_index=True)
    df = df.sort_values("t", kind="stable").reset_index(drop=True)
    if "node_recall" not in df.columns:
        raise ValueError(f"{run}: its Monitor CSVs have no node_recall column (columns "
                         f"{list(df.columns)}); train with a shipped config, whose "
                         "monitor_kwargs log it")
    df["env_step"] = df["l"].cumsum()
    return df


def plot_training_curve(runs: dict[str, pd.DataFrame], path: Path, window: int = 100) -> str:
    """PNG of Node Recall and episode length over env steps, one line per run (rolling mean
    over ``window`` episodes, ± its standard error); returns the file name."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for label, df in runs.items():
        for ax, col in zip(axes, ("node_recall", "l"), strict=True):
            roll = df[col].rolling(window, min_periods=1)
            count = np.minimum(np.arange(1, len(df) + 1), window)
            se = (roll.std().fillna(0.0) / np.sqrt(count)).to_numpy()
            mean_band(ax, df["env_step"].to_numpy(), roll.mean().to_numpy(), se,
                      f"{label} ({len(df)} episodes)")
    finish_step_axes(list(axes), ("Node Recall (training episodes)", "episode length (steps)"),
                     f"training (rolling mean over {window} episodes, ± SE)")
    return save_figure(fig, path)


def main(argv: list[str] | None = None) -> Path:
    p = argparse.ArgumentParser(prog="python -m sb3_essgg.experiments.training_curve",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("-f", "--folder", default="logs", help="zoo log folder")
    p.add_argument("--algo", required=True)
    p.add_argument("--exp-id", type=index, nargs="+", default=[0],
                   help="experiment ids (0: the latest)")
    p.add_argument("--window", type=count, default=100, help="episodes per rolling mean")
    p.add_argument("--out", type=Path, required=True, help="the PNG to write")
    args = p.parse_args(argv)
    runs = {}
    for exp_id in args.exp_id:
        run = experiment_dir(args.folder, args.algo, exp_id)
        runs[run.name] = training_episodes(run)
    plot_training_curve(runs, args.out, args.window)
    print(f"wrote {args.out}")
    return args.out


if __name__ == "__main__":
    run_command(main)
