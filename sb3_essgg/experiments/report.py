"""The report of an experiment folder: thesis Tables 3–7, verdicts against the baselines, and
the figures.

Usage::

    python -m sb3_essgg.experiments.report OUT      # the ablation runner calls it at the end
    python -m sb3_essgg.experiments.report OUT --select-max-steps 25   # cap for the selection

Writes ``OUT/report/``: ``report.md``, ``results.csv`` (per agent or baseline × split × rule ×
seed, the per-seed means), ``verdicts.csv`` and PNGs:

* ``recall_after_k_<split>_<rule>.png`` — Node Recall after k steps of every agent and baseline
  (mean over seeds × episodes, ± 95 % CI of the mean);
* ``training_<rule>.png`` — Node Recall and episode length of the training episodes against
  env steps, smoothed over 100 episodes, ± SE across seeds (thesis Figures 18–20, 23);
* ``entropy_<rule>.png`` — policy entropy during training (from TensorBoard);
* ``learning_curve_<rule>.png`` and ``learning_curves.csv`` — with ``eval.curve_episodes``:
  every checkpoint's evaluation beside the equal-length random walk (:mod:`.curve`), and a
  table of each seed's checkpoint chosen on the train kitchens alone with its test recall;
* ``symmetry.csv`` — with a symmetric split (``test-d4``) and its base split evaluated: each
  agent's recall on the symmetric layouts minus the originals (:mod:`.symmetry`);
* ``pairs.csv`` — with several agents: each one's recall minus every agent listed before it,
  on the same episodes (:mod:`.pairs`; an ablation's rungs against each other);
* ``thesis.csv`` — thesis agents beside Tables 3–7, reproduced or not (:mod:`.thesis_tables`);
* ``trajectories/<agent>_<rule>_<split>.png`` — the first evaluation episode of each agent,
  top-down (thesis Figures 21–22), copied from its lowest-seed run.

Tables: train = the last ``train_window`` training episodes (thesis: 2000) for the agents, and
evaluation episodes on the training kitchens for the baselines and the verdicts; test = every
evaluation episode. Each cell is mean ± std over seeds of the per-seed means. A rule tagged
``-vrec`` was measured on the recorded visibility values (:func:`.specs.rule_of`). Verdicts:
each agent against the random walk and the frontier explorer of its own mean length, on the
same episodes (bootstrap 95 % CI over seeds × episodes, :mod:`.stats`).

Only what agrees with the folder's records is reported (:mod:`.inventory`): a run or baseline
folder finished with other settings than the invocations planned, and a table that is
missing, unreadable, of other settings or short of episodes, are left out and listed first in
``report.md`` under "Left out of this report" (and on stderr), each with what to do.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from sb3_essgg.arguments import number  # noqa: E402
from sb3_essgg.experiments.curve import (  # noqa: E402
    chosen_on_train,
    collect_curves,
    curve_table,
    ordered_splits,
    plot_learning_curves,
)
from sb3_essgg.experiments.episodes import curve, write_table  # noqa: E402
from sb3_essgg.experiments.inventory import Inventory, inventory
from sb3_essgg.experiments.manifest import write_manifest
from sb3_essgg.experiments.pairs import pair_lines, pair_table  # noqa: E402
from sb3_essgg.experiments.plots import (  # noqa: E402
    finish_step_axes,
    mean_band,
    recall_after_k,
    save_figure,
    steps_axis,
)
from sb3_essgg.experiments.scalars import run_scalars  # noqa: E402
from sb3_essgg.experiments.segments import train_log  # noqa: E402
from sb3_essgg.experiments.specs import VISIBILITY_NOTE, rule_of
from sb3_essgg.experiments.stats import bootstrap_diff, verdict  # noqa: E402
from sb3_essgg.experiments.symmetry import symmetry_lines, symmetry_table  # noqa: E402
from sb3_essgg.experiments.thesis_tables import thesis_lines, thesis_table  # noqa: E402
from sb3_essgg.io import atomic_open, atomic_write_text  # noqa: E402
from sb3_essgg.scripts import run_command  # noqa: E402

#: Table columns (thesis Tables 3–7): metric → header.
TABLE_METRICS = {"node_recall": "Node Recall", "steps": "Mean Steps",
                 "steps_for_score_1": "Steps-for-Score-1", "edge_recall": "Edge Recall",
                 "path_length": "Path Length (m)", "move_success_rate": "Move Success"}
BASELINE_LABELS = {"random_eq": "random walk, same length", "frontier_eq": "frontier, same length",
                   "random40": "random walk, never stops", "spin": "spin then walk",
                   "oracle": "oracle expert"}


def collect(out: Path, inv: Inventory) -> tuple[pd.DataFrame, dict, dict]:
    """Every current table of ``out`` (``inv``: :func:`~.inventory.inventory`), read once:
    (per-seed means table, {(who, split, rule, for_agent): per-seed recall arrays},
    {(split, rule): {label: [(episodes, K + 1) recall after k steps, one per seed]}} of the
    evaluation tables)."""
    rows, recalls, curves = [], {}, {}

    def add(who: str, split: str, rule: str, seed: int, df: pd.DataFrame, agent: str,
            kind: str) -> None:
        if not split.startswith("train ("):  # evaluation tables only: no per-step recalls
            curves.setdefault((split, rule), {}).setdefault(label(who), []).append(curve(df))
        m = {k: float(df[k].mean()) for k in TABLE_METRICS if k != "steps_for_score_1"}
        m["steps_for_score_1"] = m["steps"] / max(1e-6, m["node_recall"])  # eq. 22 on means
        rows.append({"who": who, "agent": agent, "kind": kind, "split": split,
                     "visibility_update": rule, "seed": seed, "episodes": len(df), **m})
        recalls.setdefault((who, split, rule, agent), []).append(df["node_recall"].to_numpy())

    for res in inv.runs:
        spec = res["spec"]
        run_dir = out / "runs" / res["run"]
        agent, rule, seed = spec["agent"], rule_of(spec), spec["seed"]
        window = spec["eval"]["train_window"]
        log = train_log(run_dir).tail(window)
        add(agent, "train (training episodes)", rule, seed, log, agent, "agent")
        for name, df in inv.tables[run_dir / "eval"].items():
            split, who = name[:-4].split("_", 1)
            add(agent if who == "agent" else f"{who}@{agent}", split, rule, seed, df, agent,
                "agent" if who == "agent" else who)
    for rec in inv.baselines:
        for name, df in inv.tables[out / "baselines" / rec["run"]].items():
            split, who = name[:-4].split("_", 1)
            add(who, split, rule_of(rec), rec["seed"], df, "", who)
    return pd.DataFrame(rows), recalls, curves


def tables(per_seed: pd.DataFrame) -> pd.DataFrame:
    """Mean ± std over seeds of each metric, one row per who × split × rule."""
    keys = ["split", "visibility_update", "who", "kind"]
    g = per_seed.groupby(keys, sort=False)
    out = g[list(TABLE_METRICS)].agg(["mean", "std"])
    out.columns = [f"{m}_{s}" for m, s in out.columns]
    out["seeds"] = g.size()
    return out.reset_index()


def verdicts(per_seed: pd.DataFrame, recalls: dict) -> pd.DataFrame:
    """Each agent minus its same-length random walk and frontier explorer, per split × rule."""
    rows = []
    for (who, split, rule, agent), a in recalls.items():
        if who != agent or not agent or split.startswith("train ("):
            continue
        for base in ("random_eq", "frontier_eq"):
            b = recalls.get((f"{base}@{agent}", split, rule, agent))
            if b is None:
                continue
            res = bootstrap_diff(a, b)
            rows.append({"agent": agent, "split": split, "visibility_update": rule,
                         "versus": BASELINE_LABELS[base], "diff": res.diff,
                         "ci_low": res.low, "ci_high": res.high, "verdict": verdict(res)})
    return pd.DataFrame(rows)


def label(who: str) -> str:
    """Readable row label: ``frontier_eq@a2c_lstm`` → ``frontier, same length (a2c_lstm)``."""
    base, _, agent = who.partition("@")
    text = BASELINE_LABELS.get(base, base)
    return f"{text} ({agent})" if agent else text


def _split_order(split: str) -> int:
    return {"train (training episodes)": 0, "train": 1, "test": 2, "train-d4": 3,
            "test-d4": 4}.get(split, 5)


def _fmt(row: pd.Series, metric: str) -> str:
    mean, std = row[f"{metric}_mean"], row[f"{metric}_std"]
    return f"{mean:.3f}" + ("" if pd.isna(std) else f" ± {std:.3f}")


def _curve_lines(learning: pd.DataFrame) -> list[str]:
    """The learning-curve table (:func:`~sb3_essgg.experiments.curve.curve_table`)."""
    if learning.empty:
        return []
    lines = ["## Learning curves (evaluation at each checkpoint, mean ± std over seeds)", "",
             "| agent | rule | split | env steps | seeds | Node Recall | Mean Steps | "
             "random walk, same length | difference |", "|---|---|---|---|---|---|---|---|---|"]
    for _, r in curve_table(learning).iterrows():
        lines.append(f"| {r['agent']} | {r['visibility_update']} | {r['split']} | "
                     f"{int(r['env_steps'])} | {r['seeds']} | {r['node_recall']:.3f} ± "
                     f"{r['node_recall_std']:.3f} | {r['steps']:.2f} | {r['random_eq']:.3f} | "
                     f"{r['diff']:+.3f} ± {r['diff_std']:.3f} |")
    return lines + [""]


def _chosen_lines(learning: pd.DataFrame, max_steps: float | None) -> list[str]:
    """Each seed's checkpoint chosen on the train kitchens
    (:func:`~sb3_essgg.experiments.curve.chosen_on_train`) and the mean over seeds."""
    chosen = chosen_on_train(learning, max_steps)
    if chosen.empty:
        return []
    splits = ordered_splits(learning["split"])
    cap = "" if max_steps is None else f" at ≤ {max_steps:g} mean steps"
    head = " | ".join(f"{s} Node Recall | {s} steps | {s} random walk, same length"
                      for s in splits)
    lines = [f"## Checkpoint chosen on the train kitchens (per seed: best train Node Recall{cap})",
             "", f"| agent | rule | seed | env steps | {head} |",
             "|---|---|---|---|" + "---|---|---|" * len(splits)]

    def cells(row: pd.Series) -> str:
        return " | ".join(f"{row[f'{s}_node_recall']:.3f} | {row[f'{s}_steps']:.2f} | "
                          f"{row[f'{s}_random_eq']:.3f}" for s in splits)

    for (agent, rule), part in chosen.groupby(["agent", "visibility_update"]):
        for _, r in part.iterrows():
            lines.append(f"| {agent} | {rule} | {r['seed']} | {int(r['env_steps'])} | "
                         f"{cells(r)} |")
        lines.append(f"| {agent} | {rule} | mean | | {cells(part.mean(numeric_only=True))} |")
    return lines + [""]


def markdown(tab: pd.DataFrame, verd: pd.DataFrame, figures: list[str],
             learning: pd.DataFrame | None = None, trajectories: list[str] = (),
             select_max_steps: float | None = None, problems: list[str] = (),
             symmetry: pd.DataFrame | None = None, thesis: pd.DataFrame | None = None,
             pairs: pd.DataFrame | None = None) -> str:
    lines = ["# Ablation report", "", VISIBILITY_NOTE, ""]
    if problems:  # first, so that nobody reads the tables without knowing what is missing
        lines += ["## Left out of this report", ""] + [f"- {p}" for p in problems] + [""]
    groups = sorted(tab.groupby(["split", "visibility_update"], sort=False),
                    key=lambda g: (_split_order(g[0][0]), g[0][1]))
    for (split, rule), part in groups:
        lines += [f"## {split}, visibility_update={rule}", "",
                  "| agent / baseline | seeds | " + " | ".join(TABLE_METRICS.values()) + " |",
                  "|---|---|" + "---|" * len(TABLE_METRICS)]
        for _, row in part.iterrows():
            lines.append(f"| {label(row['who'])} | {row['seeds']} | "
                         + " | ".join(_fmt(row, m) for m in TABLE_METRICS) + " |")
        lines.append("")
    if len(verd):
        lines += ["## Verdicts (Node Recall difference, bootstrap 95 % CI over seeds × episodes)",
                  "", "| agent | split | rule | versus | difference | 95 % CI | verdict |",
                  "|---|---|---|---|---|---|---|"]
        for _, r in verd.iterrows():
            lines.append(f"| {r['agent']} | {r['split']} | {r['visibility_update']} | "
                         f"{r['versus']} | {r['diff']:+.3f} | [{r['ci_low']:+.3f}, "
                         f"{r['ci_high']:+.3f}] | {r['verdict']} |")
        lines.append("")
    lines += symmetry_lines(pd.DataFrame() if symmetry is None else symmetry)
    lines += thesis_lines(pd.DataFrame() if thesis is None else thesis)
    lines += pair_lines(pd.DataFrame() if pairs is None else pairs)
    learning = pd.DataFrame() if learning is None else learning
    lines += _curve_lines(learning) + _chosen_lines(learning, select_max_steps)
    lines += ["## Figures", ""] + [f"![{f}]({f})" for f in figures]
    if trajectories:
        lines += ["", "## Trajectories (first evaluation episode, lowest seed)", ""] + [
            f"![{n}]({n})" for n in trajectories]
    return "\n".join(lines) + "\n"


def plot_recall_after_k(curves: dict, report: Path) -> list[str]:
    """One figure per split × rule: recall after k steps of every agent and baseline
    (``curves`` as :func:`collect` returns them)."""
    return [recall_after_k({k: np.concatenate(v) for k, v in by_label.items()},
                           f"{split} kitchens, visibility_update={rule}",
                           report / f"recall_after_k_{split}_{rule}.png")
            for (split, rule), by_label in curves.items()]


def plot_training(out: Path, report: Path, runs: list[dict[str, Any]], smooth: int = 100
                  ) -> list[str]:
    """Training curves per rule of ``runs`` (their ``result.json``): Node Recall and length
    per episode (rolling mean over ``smooth`` episodes), mean ± SE across seeds, against env
    steps."""
    by_rule: dict[str, dict[str, list[pd.DataFrame]]] = {}
    for res in runs:
        log = train_log(out / "runs" / res["run"])
        by_rule.setdefault(rule_of(res["spec"]), {}).setdefault(
            res["spec"]["agent"], []).append(log)
    names = []
    for rule, by_agent in by_rule.items():
        fig, axes = plt.subplots(1, 2, figsize=(11, 4))
        for agent, logs in sorted(by_agent.items()):
            for ax, col in zip(axes, ("node_recall", "l"), strict=True):
                n = min(len(lg) for lg in logs)
                w = max(1, min(smooth, n // 5 or 1))
                rows = np.stack([lg[col].to_numpy()[:n] for lg in logs])
                sm = np.stack([pd.Series(r).rolling(w, min_periods=1).mean() for r in rows])
                mean = sm.mean(axis=0)
                se = sm.std(axis=0, ddof=1) / np.sqrt(len(sm)) if len(sm) > 1 else 0 * mean
                # env steps at each episode's end, averaged over the seeds' runs
                x = np.mean([lg["env_step"].to_numpy()[:n] for lg in logs], axis=0)
                mean_band(ax, x, mean, se, agent)
        finish_step_axes(axes, ("Node Recall (training episodes)", "episode length (steps)"),
                         f"training (rolling mean over ≤ {smooth} episodes, ± SE over seeds), "
                         f"visibility_update={rule}")
        names.append(save_figure(fig, report / f"training_{rule}.png"))
    return names


def plot_entropy(out: Path, report: Path, runs: list[dict[str, Any]]) -> list[str]:
    """Policy entropy during training, from the runs' TensorBoard scalars (:mod:`.scalars`)."""
    series: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    for res in runs:
        table = run_scalars(out / "runs" / res["run"])
        for _, log in table.groupby("log", sort=True):
            for tag, sign in (("train/entropy", 1.0), ("train/entropy_loss", -1.0)):
                rows = log[log["tag"] == tag]
                if len(rows):
                    series.setdefault(res["spec"]["agent"], []).append(
                        (rows["step"].to_numpy(), sign * rows["value"].to_numpy()))
                    break
    if not series:
        return []
    fig, ax = plt.subplots(figsize=(7, 4))
    for j, (agent, runs) in enumerate(sorted(series.items())):
        for i, (steps, values) in enumerate(runs):  # one colour per agent, a line per seed
            ax.plot(steps, values, alpha=0.7, color=f"C{j}", label=agent if i == 0 else None)
    ax.axhline(np.log(15), color="grey", ls="--", lw=1, label="uniform over 15 actions")
    ax.set(xlabel="env steps", ylabel="policy entropy (nats)")
    steps_axis(ax)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return [save_figure(fig, report / "entropy.png")]


def copy_trajectories(out: Path, report: Path, runs: list[dict[str, Any]]) -> list[str]:
    """The first evaluation episode of each agent × rule × split, drawn top-down (thesis
    Figures 21–22: legend, 1 m scale bar, recall per step), from its lowest-seed run, copied to
    ``report/trajectories/<agent>_<rule>_<split>.png`` so the report folder stands alone.
    ``runs``: their ``result.json`` contents. Returns the paths relative to ``report``."""
    names: list[str] = []
    for res in sorted(runs, key=lambda r: (r["spec"]["agent"], r["spec"]["seed"])):
        spec = res["spec"]
        for split in spec["eval"]["splits"]:
            src = out / "runs" / res["run"] / "eval" / f"{split}_agent" / "episode_0.png"
            name = f"trajectories/{spec['agent']}_{rule_of(spec)}_{split}.png"
            if src.is_file() and name not in names:
                with atomic_open(report / name, "wb") as fh:
                    fh.write(src.read_bytes())
                names.append(name)
    return names


def verdict_lines(verd: pd.DataFrame) -> list[str]:
    """One line per verdict, e.g. ``explorer_quick on test (every_step) vs frontier, same
    length: +0.016 [-0.003, +0.034] not distinguishable``."""
    return [f"{r.agent} on {r.split} ({r.visibility_update}) vs {r.versus}: {r.diff:+.3f} "
            f"[{r.ci_low:+.3f}, {r.ci_high:+.3f}] {r.verdict}" for r in verd.itertuples()]


def write_report(out: Path, select_max_steps: float | None = None,
                 argv: list[str] | None = None) -> Path:
    """Collect every finished run and baseline of ``out`` and write ``out/report/``;
    ``select_max_steps`` caps the mean length of the checkpoints the train-kitchen selection
    may choose (None: any); ``argv``: the report's own command line, for its manifest."""
    out = Path(out)
    report = out / "report"
    inv = inventory(out)
    for problem in inv.problems:
        print(f"warning: {problem}", file=sys.stderr)
    per_seed, recalls, curves = collect(out, inv)
    if per_seed.empty:
        raise FileNotFoundError(f"{out}: no finished run or baseline to report"
                                + "".join(f"\n  {p}" for p in inv.problems))
    write_table(per_seed, report / "results.csv")
    tab, verd = tables(per_seed), verdicts(per_seed, recalls)
    if len(verd):
        with atomic_open(report / "verdicts.csv", "w", newline="") as fh:
            verd.to_csv(fh, index=False)
    sym, thesis = symmetry_table(per_seed, recalls), thesis_table(per_seed)
    pairs = pair_table(per_seed, recalls)
    for table, name in ((sym, "symmetry.csv"), (thesis, "thesis.csv"), (pairs, "pairs.csv")):
        if len(table):
            write_table(table, report / name)
    runs = inv.runs
    learning = collect_curves(out, runs)
    figures = plot_recall_after_k(curves, report) + plot_training(out, report, runs) \
        + plot_entropy(out, report, runs)
    if not learning.empty:
        figures += plot_learning_curves(learning, report)
        write_table(learning, report / "learning_curves.csv")
    atomic_write_text(report / "report.md", markdown(
        tab, verd, figures, learning, copy_trajectories(out, report, runs), select_max_steps,
        inv.problems, sym, thesis, pairs))
    write_manifest(out, report, sorted(int(s) for s in per_seed["seed"].unique()),
                   [str(out)] if argv is None else argv)
    print("Node Recall minus each baseline's (bootstrap 95 % CI over seeds × episodes):")
    for line in verdict_lines(verd) if len(verd) else ["no agent with baselines to compare"]:
        print(f"  {line}")
    print(f"wrote {report / 'report.md'} and manifest.json")
    return report / "report.md"


def main(argv: list[str] | None = None) -> Path:
    p = argparse.ArgumentParser(prog="python -m sb3_essgg.experiments.report",
                                description="Tables, verdicts and figures of an experiment.")
    p.add_argument("out", type=Path, help="the experiment folder (--out of the runner)")
    p.add_argument("--select-max-steps", type=number(float, low=0, low_open=True),
                   metavar="STEPS",
                   help="the checkpoint chosen on the train kitchens must have at most this "
                        "mean length there (e.g. a target's step budget); default: any")
    args = p.parse_args(argv)
    return write_report(args.out, args.select_max_steps, sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":
    run_command(main)
