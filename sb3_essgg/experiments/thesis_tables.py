"""The thesis's Tables 3–7 beside an experiment's own numbers, with the reproduction verdict.

The thesis (chapter 7.3) reports, per agent over its seeds: train Node Recall (Table 3), train
mean steps (Table 4) and Steps-for-Score-1 (Table 5), all over the last 200 training episodes,
and test Node Recall (Table 6) and mean steps (Table 7) over 100 evaluation macro-episodes on
FloorPlan13–15. :data:`THESIS` holds those values (mean, std over seeds).

An agent *reproduces* a split when its Node Recall lies within :data:`RECALL_TOLERANCE` (0.03)
of the thesis's and its mean steps within :data:`STEPS_TOLERANCE` (2) of the thesis's — both,
on the seed means. The train split of the comparison is the report's "train (training
episodes)" rows (the thesis's own protocol), the test split its "test" rows.

``python -m sb3_essgg.experiments.thesis_tables RESULTS.csv ... --out thesis.csv`` makes the
comparison over the per-seed rows of several reports (their ``results.csv``): seeds reported
from folders whose episodes are not kept still count in the means and stds, where the
report's verdicts, which need the episodes, cannot take them.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from sb3_essgg.experiments.episodes import write_table
from sb3_essgg.experiments.thesis_verdict import RULE_TEXT, seed_verdict
from sb3_essgg.io import read_csv_table
from sb3_essgg.scripts import run_command

RECALL_TOLERANCE = 0.03
STEPS_TOLERANCE = 2.0
#: Registry name → {metric: (mean, std over seeds)} of thesis Tables 3–7.
THESIS: dict[str, dict[str, tuple[float, float]]] = {
    "a2c_lstm": {"train_node_recall": (0.8300, 0.0187), "train_steps": (26.60, 1.43),
                 "train_steps_for_score_1": (31.94, 0.38), "test_node_recall": (0.8709, 0.0271),
                 "test_steps": (27.62, 1.74)},
    "a2c_transformer": {"train_node_recall": (0.8173, 0.0215), "train_steps": (26.04, 1.89),
                        "train_steps_for_score_1": (31.88, 0.70),
                        "test_node_recall": (0.8536, 0.0338), "test_steps": (27.42, 1.94)},
    "reinforce_lstm": {"train_node_recall": (0.6795, 0.0456), "train_steps": (25.53, 2.33),
                       "train_steps_for_score_1": (34.81, 1.91),
                       "test_node_recall": (0.6936, 0.0383), "test_steps": (21.32, 0.94)},
    "reinforce_transformer": {"train_node_recall": (0.7236, 0.0397),
                              "train_steps": (26.08, 1.93),
                              "train_steps_for_score_1": (33.42, 1.66),
                              "test_node_recall": (0.7691, 0.0405),
                              "test_steps": (26.92, 1.36)},
}
#: The comparison's splits: its name → the report's split whose rows it reads.
SPLITS = {"train": "train (training episodes)", "test": "test"}
COLUMNS = ["agent", "visibility_update", "split", "seeds", "node_recall", "node_recall_std",
           "thesis_node_recall", "thesis_node_recall_std", "recall_diff", "steps", "steps_std",
           "thesis_steps", "thesis_steps_std", "steps_diff", "steps_for_score_1",
           "thesis_steps_for_score_1", "reproduced", "seed_rule_reproduced", "seed_rule_detail"]

#: The columns of a report's ``results.csv`` the comparison reads.
RESULTS_COLUMNS = ("who", "kind", "split", "visibility_update", "seed", "node_recall", "steps",
                   "steps_for_score_1")
RESULTS_FIX = ("give the results.csv a report wrote (python -m sb3_essgg.experiments.report), "
               "or write the report again")


def thesis_table(per_seed: pd.DataFrame) -> pd.DataFrame:
    """One row per thesis agent × visibility rule × split found in ``per_seed`` (the report's
    per-seed means: columns ``who``, ``kind``, ``split``, ``visibility_update``, ``seed``,
    ``node_recall``, ``steps``, ``steps_for_score_1``); empty when no thesis agent ran."""
    rows = []
    agents = per_seed[(per_seed["kind"] == "agent") & per_seed["who"].isin(list(THESIS))]
    for (agent, rule), part in agents.groupby(["who", "visibility_update"], sort=False):
        ref = THESIS[agent]
        for split, source in SPLITS.items():
            ours = part[part["split"] == source]
            if ours.empty:
                continue
            recall, steps = ours["node_recall"], ours["steps"]
            t_recall, t_steps = ref[f"{split}_node_recall"], ref[f"{split}_steps"]
            sfs = ref.get(f"{split}_steps_for_score_1", (float("nan"), float("nan")))
            d_recall, d_steps = recall.mean() - t_recall[0], steps.mean() - t_steps[0]
            by_seed = seed_verdict(agent, split, recall.to_numpy(), steps.to_numpy())
            rows.append({
                "agent": agent, "visibility_update": rule, "split": split, "seeds": len(ours),
                "node_recall": recall.mean(), "node_recall_std": recall.std(),
                "thesis_node_recall": t_recall[0], "thesis_node_recall_std": t_recall[1],
                "recall_diff": d_recall, "steps": steps.mean(), "steps_std": steps.std(),
                "thesis_steps": t_steps[0], "thesis_steps_std": t_steps[1],
                "steps_diff": d_steps,
                "steps_for_score_1": ours["steps_for_score_1"].mean(),
                "thesis_steps_for_score_1": sfs[0],
                "reproduced": bool(abs(d_recall) <= RECALL_TOLERANCE
                                   and abs(d_steps) <= STEPS_TOLERANCE),
                "seed_rule_reproduced": by_seed["reproduced"],
                "seed_rule_detail": by_seed["detail"]})
    return pd.DataFrame(rows, columns=COLUMNS)


def _pm(mean: float, std: float, digits: int) -> str:
    return f"{mean:.{digits}f}" + ("" if pd.isna(std) else f" ± {std:.{digits}f}")


def thesis_lines(table: pd.DataFrame) -> list[str]:
    """The report's markdown section for :func:`thesis_table` (nothing if it is empty)."""
    if table.empty:
        return []
    lines = ["## Against the thesis (Tables 3–7; mean ± std over seeds)", "",
             f"Reproduced: Node Recall within ±{RECALL_TOLERANCE} and mean steps within "
             f"±{STEPS_TOLERANCE:g} of the thesis's. Train: the last training episodes (Tables "
             "3, 4, 5); test: the evaluation episodes (Tables 6, 7).", "",
             "| agent | rule | split | seeds | Node Recall | thesis | difference | Mean Steps | "
             "thesis | difference | Steps-for-Score-1 | thesis | reproduced |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in table.itertuples():
        sfs = "" if pd.isna(r.thesis_steps_for_score_1) else f"{r.thesis_steps_for_score_1:.2f}"
        lines.append(
            f"| {r.agent} | {r.visibility_update} | {r.split} | {r.seeds} | "
            f"{_pm(r.node_recall, r.node_recall_std, 3)} | "
            f"{_pm(r.thesis_node_recall, r.thesis_node_recall_std, 3)} | {r.recall_diff:+.3f} | "
            f"{_pm(r.steps, r.steps_std, 2)} | {_pm(r.thesis_steps, r.thesis_steps_std, 2)} | "
            f"{r.steps_diff:+.2f} | {r.steps_for_score_1:.2f} | {sfs} | "
            f"{'yes' if r.reproduced else 'no'} |")
    lines += ["", "**Against the thesis's own seeds** (the rule fixed for the thesis protocol's "
              f"runs, `sb3_essgg.experiments.thesis_verdict`): {RULE_TEXT}", "",
              "| agent | rule | split | seeds | reproduced | detail |", "|---|---|---|---|---|---|"]
    lines += [f"| {r.agent} | {r.visibility_update} | {r.split} | {r.seeds} | "
              f"{'yes' if r.seed_rule_reproduced else 'no'} | {r.seed_rule_detail} |"
              for r in table.itertuples()]
    return lines + [""]


def merged_results(paths: list[Path]) -> pd.DataFrame:
    """The agents' per-seed rows of several reports' ``results.csv``, refusing an agent's seed
    that two of them hold (it would count twice; baselines shared by reports are dropped). A
    file that does not parse, lacks one of :data:`RESULTS_COLUMNS` or holds a value that is
    not a number in a metric column is a :class:`~sb3_essgg.io.CorruptFileError` naming the
    file (and the column, and the line)."""
    frames = [read_csv_table(p, "report results table", RESULTS_FIX, RESULTS_COLUMNS,
                             numeric=("seed", "node_recall", "steps", "steps_for_score_1")
                             ).assign(_file=str(p)) for p in paths]
    rows = pd.concat(frames, ignore_index=True)
    rows = rows[rows["kind"] == "agent"]
    key = ["who", "split", "visibility_update", "seed"]
    twice = rows[rows.duplicated(key, keep=False)]
    if len(twice):
        first = twice.iloc[0]
        files = sorted(set(twice[(twice[key] == first[key]).all(axis=1)]["_file"]))
        raise ValueError(f"{first['who']} seed {first['seed']} ({first['split']}, "
                         f"{first['visibility_update']}) is in {' and '.join(files)}: give each "
                         f"run's rows once")
    return rows.drop(columns="_file")


def main(argv: list[str] | None = None) -> pd.DataFrame:
    p = argparse.ArgumentParser(prog="python -m sb3_essgg.experiments.thesis_tables",
                                description="Tables 3-7 against the thesis over the per-seed "
                                            "rows of one or more reports.")
    p.add_argument("results", type=Path, nargs="+", help="reports' results.csv files")
    p.add_argument("--out", type=Path, help="write the table as CSV here")
    args = p.parse_args(argv)
    table = thesis_table(merged_results(args.results))
    if args.out is not None:
        write_table(table, args.out)
    print("\n".join(thesis_lines(table)) or "no thesis agent in these rows")
    return table


if __name__ == "__main__":
    run_command(main)
