"""Agents against each other: every pair once, later minus earlier, on the same splits."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from sb3_essgg.experiments.pairs import pair_lines, pair_table


def _inputs() -> tuple[pd.DataFrame, dict]:
    rng = np.random.default_rng(0)
    level = {"walker": 0.70, "explorer": 0.90, "graph": 0.905}
    rows, recalls = [], {}
    for who, mean in level.items():
        for split in ("train (training episodes)", "train", "test"):
            if who == "graph" and split == "train":
                continue  # not evaluated there: no pair on that split
            per_seed = [np.clip(rng.normal(mean, 0.02, 100), 0, 1) for _ in range(2)]
            recalls[(who, split, "every_step", who)] = per_seed
            for seed, eps in enumerate(per_seed):
                rows.append({"who": who, "agent": who, "kind": "agent", "split": split,
                             "visibility_update": "every_step", "seed": seed,
                             "node_recall": eps.mean(), "steps": 20.0 + seed})
    # a baseline of an agent is no agent of the comparison
    rows.append({"who": "random_eq@walker", "agent": "walker", "kind": "random_eq",
                 "split": "test", "visibility_update": "every_step", "seed": 0,
                 "node_recall": 0.5, "steps": 20.0})
    recalls[("random_eq@walker", "test", "every_step", "walker")] = [np.full(100, 0.5)]
    return pd.DataFrame(rows), recalls


def test_every_pair_later_minus_earlier_with_a_verdict():
    table = pair_table(*_inputs())
    got = {(r.split, r.agent, r.versus): r for r in table.itertuples()}
    assert set(got) == {("train", "explorer", "walker"),
                        ("test", "explorer", "walker"), ("test", "graph", "walker"),
                        ("test", "graph", "explorer")}
    up = got[("test", "explorer", "walker")]
    assert up.diff == pytest.approx(up.node_recall - up.versus_node_recall)
    assert up.diff > 0.15 and up.verdict == "better" and up.steps == pytest.approx(20.5)
    assert got[("test", "graph", "walker")].verdict == "better"
    close = got[("test", "graph", "explorer")]
    assert abs(close.diff) < 0.02 and close.ci_low < close.diff < close.ci_high
    text = "\n".join(pair_lines(table))
    assert "## Agents against each other" in text and text.count("\n| test |") == 3


def test_one_agent_gives_no_section():
    per_seed, recalls = _inputs()
    alone = per_seed[per_seed["who"].isin(["walker", "random_eq@walker"])]
    table = pair_table(alone, recalls)
    assert table.empty and pair_lines(table) == []
