"""Recall on the symmetric layouts of the evaluation kitchens: does a policy rely on the
orientation of the kitchens it was trained in?

A split of :data:`~sb3_essgg.scenes.SYMMETRIC_SPLITS` (``test-d4``: the three test kitchens
under the 8 grid symmetries, 24 layouts) is evaluated like any other split. This module pairs
it with its base split (``test``) per agent × visibility rule: the agent's Node Recall and
mean steps on both, and the difference (symmetric minus base) with a bootstrap 95 % CI over
seeds × episodes (:func:`~sb3_essgg.experiments.stats.bootstrap_diff`). A policy that learned
"turn left first" loses recall on the mirrored layouts; one that explores from what it sees
does not.
"""

from __future__ import annotations

import pandas as pd

from sb3_essgg.experiments.stats import bootstrap_diff
from sb3_essgg.scenes import SYMMETRIC_SPLITS

#: The loss of recall on the symmetric layouts that still counts as "holds" (the explorer
#: benchmark's target: within 0.01 of the originals).
TOLERANCE = 0.01
COLUMNS = ["agent", "visibility_update", "base", "symmetric", "base_node_recall", "base_steps",
           "node_recall", "steps", "diff", "ci_low", "ci_high", "holds"]


def symmetry_table(per_seed: pd.DataFrame, recalls: dict) -> pd.DataFrame:
    """One row per agent × rule × symmetric split that has its base split too.

    Args:
        per_seed: the report's per-seed means (columns ``who``, ``kind``, ``split``,
            ``visibility_update``, ``node_recall``, ``steps``).
        recalls: {(who, split, rule, agent): per-seed arrays of per-episode Node Recall}.

    ``holds`` is true when the CI's lower end lies above −:data:`TOLERANCE`: the symmetric
    layouts cost at most that much recall (a gain is no failure; the difference is reported).
    """
    rows = []
    agents = per_seed[per_seed["kind"] == "agent"]
    for (who, split, rule, agent), sym in recalls.items():
        base = SYMMETRIC_SPLITS.get(split)
        if who != agent or base is None or (who, base, rule, agent) not in recalls:
            continue
        res = bootstrap_diff(sym, recalls[(who, base, rule, agent)])
        means = agents[(agents["who"] == who) & (agents["visibility_update"] == rule)]
        by_split = means.groupby("split")[["node_recall", "steps"]].mean()
        rows.append({"agent": agent, "visibility_update": rule, "base": base, "symmetric": split,
                     "base_node_recall": by_split.loc[base, "node_recall"],
                     "base_steps": by_split.loc[base, "steps"],
                     "node_recall": by_split.loc[split, "node_recall"],
                     "steps": by_split.loc[split, "steps"], "diff": res.diff,
                     "ci_low": res.low, "ci_high": res.high,
                     "holds": bool(res.low > -TOLERANCE)})
    return pd.DataFrame(rows, columns=COLUMNS)


def symmetry_lines(table: pd.DataFrame) -> list[str]:
    """The report's markdown section for :func:`symmetry_table` (nothing if it is empty)."""
    if table.empty:
        return []
    lines = ["## Layout symmetry (symmetric layouts minus the originals, bootstrap 95 % CI)", "",
             f"Holds: the interval's lower end above −{TOLERANCE} (the symmetric layouts cost "
             f"at most {TOLERANCE} recall).", "",
             "| agent | rule | base | base NR | base steps | symmetric | NR | steps | "
             "difference | 95 % CI | holds |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in table.itertuples():
        lines.append(f"| {r.agent} | {r.visibility_update} | {r.base} | "
                     f"{r.base_node_recall:.3f} | {r.base_steps:.2f} | {r.symmetric} | "
                     f"{r.node_recall:.3f} | {r.steps:.2f} | {r.diff:+.3f} | "
                     f"[{r.ci_low:+.3f}, {r.ci_high:+.3f}] | {'yes' if r.holds else 'no'} |")
    return lines + [""]
