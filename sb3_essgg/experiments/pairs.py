"""The agents of one experiment against each other: is rung B of an ablation better than rung A?

Every agent of a report is evaluated on the same episodes (same seeds, kitchens in cycles,
same start poses), so two agents compare directly: per split × visibility rule and for every
pair in the order the agents first appear in the report (an ablation preset lists its rungs in
order), the Node Recall of the later agent minus the earlier one's with a bootstrap 95 % CI over
seeds × episodes (:func:`~sb3_essgg.experiments.stats.bootstrap_diff`), its verdict, and both
agents' mean steps — a recall gain bought with more steps is no gain at a fixed budget.
"""

from __future__ import annotations

import pandas as pd

from sb3_essgg.experiments.stats import bootstrap_diff, verdict

COLUMNS = ["split", "visibility_update", "agent", "versus", "node_recall", "steps",
           "versus_node_recall", "versus_steps", "diff", "ci_low", "ci_high", "verdict"]


def pair_table(per_seed: pd.DataFrame, recalls: dict) -> pd.DataFrame:
    """One row per split × rule × pair of agents (later minus earlier); empty with < 2 agents.

    Args:
        per_seed: the report's per-seed means (``who``, ``kind``, ``split``,
            ``visibility_update``, ``node_recall``, ``steps``).
        recalls: {(who, split, rule, agent): per-seed arrays of per-episode Node Recall}.

    The training-episode rows (``train (training episodes)``) are left out: those episodes are
    not the same for two agents.
    """
    agents = per_seed[(per_seed["kind"] == "agent")
                      & ~per_seed["split"].str.startswith("train (")]
    order = list(dict.fromkeys(agents["who"]))
    means = agents.groupby(["who", "split", "visibility_update"])[
        ["node_recall", "steps"]].mean()
    rows = []
    for (split, rule), _ in agents.groupby(["split", "visibility_update"], sort=False):
        present = [a for a in order if (a, split, rule, a) in recalls]
        for i, first in enumerate(present):
            for later in present[i + 1:]:
                res = bootstrap_diff(recalls[(later, split, rule, later)],
                                     recalls[(first, split, rule, first)])
                mine, theirs = means.loc[(later, split, rule)], means.loc[(first, split, rule)]
                rows.append({"split": split, "visibility_update": rule, "agent": later,
                             "versus": first, "node_recall": mine["node_recall"],
                             "steps": mine["steps"], "versus_node_recall": theirs["node_recall"],
                             "versus_steps": theirs["steps"], "diff": res.diff,
                             "ci_low": res.low, "ci_high": res.high, "verdict": verdict(res)})
    return pd.DataFrame(rows, columns=COLUMNS)


def pair_lines(table: pd.DataFrame) -> list[str]:
    """The report's markdown section for :func:`pair_table` (nothing if it is empty)."""
    if table.empty:
        return []
    lines = ["## Agents against each other (Node Recall difference, bootstrap 95 % CI over "
             "seeds × episodes, the same episodes)", "",
             "| split | rule | agent | NR (steps) | versus | NR (steps) | difference | 95 % CI | "
             "verdict |", "|---|---|---|---|---|---|---|---|---|"]
    for r in table.itertuples():
        lines.append(f"| {r.split} | {r.visibility_update} | {r.agent} | {r.node_recall:.3f} "
                     f"({r.steps:.1f}) | {r.versus} | {r.versus_node_recall:.3f} "
                     f"({r.versus_steps:.1f}) | {r.diff:+.3f} | [{r.ci_low:+.3f}, "
                     f"{r.ci_high:+.3f}] | {r.verdict} |")
    return lines + [""]
