"""Learning curves on the evaluation kitchens: every saved checkpoint of a run, evaluated like
its final model, beside the random walk of the same mean length.

On when the preset's ``eval.curve_episodes`` > 0. For each checkpoint of the run (the zoo's
``rl_model_<k>_steps.zip`` of every training segment and each segment's final model; env steps
= the segment's offset + k) and each split, the agent plays ``curve_episodes`` episodes from
``reset(seed=run seed)`` (the same starts for every checkpoint) with the run's
stochastic/deterministic setting, and the random walk whose expected length equals the
checkpoint's mean length plays the same starts. One row per (checkpoint, split) goes to
``curve.csv``: ``env_steps, split, node_recall, node_recall_ci95, steps, random_eq,
random_eq_ci95`` (95 % CI half-widths over episodes). The file is rewritten atomically after
each row, so a killed evaluation resumes at the first missing row.

The evaluation is :func:`sb3_essgg.experiments.evaluation.evaluate_curve`; this module reads the
rows back for the report: :func:`plot_learning_curves` draws Node Recall against training env
steps per agent (mean over seeds, ± SE across seeds) with the equal-length random walk dotted,
:func:`curve_table` tabulates it, and :func:`chosen_on_train` picks each seed's checkpoint by
its train-kitchen recall alone (model selection that never looks at the test kitchens) and
shows what that checkpoint does on the other splits.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from sb3_essgg.experiments.episodes import HASH_COLUMN
from sb3_essgg.experiments.specs import rule_of
from sb3_essgg.io import read_file, stored

CURVE_COLUMNS = ["env_steps", "split", "node_recall", "node_recall_ci95", "steps", "random_eq",
                 "random_eq_ci95"]


def read_curve(path: Path) -> pd.DataFrame:
    """The rows of a ``curve.csv`` (:class:`~sb3_essgg.io.CorruptFileError` naming it if it
    does not parse)."""
    return read_file(path, lambda p: pd.read_csv(p, dtype={HASH_COLUMN: str}),
                     "learning-curve table", "delete it and rerun the ablation runner to "
                     "recompute it")


def collect_curves(out: Path, runs: list[dict[str, Any]]) -> pd.DataFrame:
    """The ``curve.csv`` rows of the finished ``runs`` (their ``result.json``), with
    ``agent``, ``seed`` and ``visibility_update`` columns; empty if no run has a curve. Rows
    whose ``settings_hash`` is not the one the run record names are left out."""
    frames = []
    for res in runs:
        path = out / "runs" / res["run"] / "curve.csv"
        if stored(path).is_file():
            spec = res["spec"]
            df = read_curve(path)
            if HASH_COLUMN in df.columns and res.get("curve"):
                df = df[df.pop(HASH_COLUMN) == res["curve"]]
            frames.append(df.assign(agent=spec["agent"], seed=spec["seed"],
                                    visibility_update=rule_of(spec)))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def curve_table(df: pd.DataFrame) -> pd.DataFrame:
    """Per agent × rule × split × env steps: mean ± std over seeds of Node Recall, Mean Steps
    and the equal-length random walk's Node Recall, and their difference."""
    g = df.assign(diff=df["node_recall"] - df["random_eq"]).groupby(
        ["agent", "visibility_update", "split", "env_steps"])
    tab = g.agg(seeds=("seed", "nunique"), node_recall=("node_recall", "mean"),
                node_recall_std=("node_recall", "std"), steps=("steps", "mean"),
                random_eq=("random_eq", "mean"), diff=("diff", "mean"),
                diff_std=("diff", "std"))
    return tab.fillna(0.0).reset_index()


def ordered_splits(splits: Any) -> list[str]:
    """The distinct split names, ``train`` first, then the others alphabetically."""
    return sorted(set(splits), key=lambda s: (s != "train", s))


def chosen_on_train(df: pd.DataFrame, max_steps: float | None = None,
                    select_split: str = "train") -> pd.DataFrame:
    """Per agent × rule × seed, the checkpoint with the highest ``select_split`` Node Recall
    (among those whose mean length there is ≤ ``max_steps``, if given; ties: the earlier
    checkpoint), with every split's Node Recall, Mean Steps and equal-length random walk at
    that checkpoint as columns ``<split>_node_recall`` / ``<split>_steps`` /
    ``<split>_random_eq``. Seeds with no checkpoint under the length cap are left out; empty
    when ``df`` has no ``select_split`` rows."""
    if df.empty or select_split not in set(df["split"]):
        return pd.DataFrame()
    keys = ["agent", "visibility_update", "seed"]
    wide = df.pivot_table(index=keys + ["env_steps"], columns="split",
                          values=["node_recall", "steps", "random_eq"])
    wide.columns = [f"{split}_{col}" for col, split in wide.columns]
    wide = wide.reset_index().sort_values(keys + ["env_steps"])
    pick = wide.dropna(subset=[f"{select_split}_node_recall"])
    if max_steps is not None:
        pick = pick[pick[f"{select_split}_steps"] <= max_steps]
    best = pick.loc[pick.groupby(keys)[f"{select_split}_node_recall"].idxmax()]
    return best.reset_index(drop=True)


def plot_learning_curves(df: pd.DataFrame, report: Path) -> list[str]:
    """``learning_curve_<rule>.png``: Node Recall (left) and Mean Steps (right) of each split
    against training env steps; per agent the mean over seeds ± SE across seeds, the
    equal-length random walk dotted in the same colour."""
    import matplotlib.pyplot as plt

    from sb3_essgg.experiments.plots import finish_step_axes, mean_band, save_figure

    names = []
    for rule, by_rule in df.groupby("visibility_update"):
        splits = ordered_splits(by_rule["split"])
        fig, axes = plt.subplots(1, 2, figsize=(11, 4))
        for (agent, split), part in by_rule.groupby(["agent", "split"]):
            per_step = part.groupby("env_steps")
            x = np.array(sorted(part["env_steps"].unique()))
            style = "-" if split == splits[-1] else "--"
            label = f"{agent}, {split}"
            for ax, col in zip(axes, ("node_recall", "steps"), strict=True):
                se = (per_step[col].std(ddof=1) / np.sqrt(per_step[col].count())).fillna(0)
                color = mean_band(ax, x, per_step[col].mean().to_numpy(), se.to_numpy(), label,
                                  style, marker="o")
            axes[0].plot(x, per_step["random_eq"].mean().to_numpy(), ":", marker=".",
                         color=color, label=f"random walk, same length ({split})")
        finish_step_axes(axes, ("Node Recall (evaluation)", "Mean Steps (evaluation)"),
                         f"learning curves (mean over seeds ± SE), visibility_update={rule}")
        names.append(save_figure(fig, report / f"learning_curve_{rule}.png"))
    return names
