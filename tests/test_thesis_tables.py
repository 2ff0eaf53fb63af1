"""The thesis comparison (Tables 3–7): which rows it reads, the differences and the verdict."""

from __future__ import annotations

import pandas as pd
import pytest

from sb3_essgg.experiments.thesis_tables import THESIS, thesis_lines, thesis_table


def _row(who: str, split: str, seed: int, recall: float, steps: float,
         kind: str = "agent") -> dict:
    return {"who": who, "agent": who, "kind": kind, "split": split,
            "visibility_update": "every_step", "seed": seed, "node_recall": recall,
            "steps": steps, "steps_for_score_1": steps / recall}


def test_verdict_needs_recall_and_steps_within_tolerance():
    rows = [
        # A2C-LSTM: train 0.81 ± at 25.5 steps (within 0.03 and 2 of 0.830 / 26.6) on 2 seeds
        _row("a2c_lstm", "train (training episodes)", 0, 0.80, 25.0),
        _row("a2c_lstm", "train (training episodes)", 1, 0.82, 26.0),
        # test: recall within tolerance, steps 3.1 below the thesis's 27.62: not reproduced
        _row("a2c_lstm", "test", 0, 0.86, 24.52), _row("a2c_lstm", "test", 1, 0.86, 24.52),
        # evaluation episodes on the train kitchens are not the thesis's train table
        _row("a2c_lstm", "train", 0, 0.10, 5.0),
        # REINFORCE-LSTM test: 0.04 below the thesis's 0.694
        _row("reinforce_lstm", "test", 0, 0.6536, 21.32),
        # not thesis agents: a baseline and another registry agent
        _row("random_eq@a2c_lstm", "test", 0, 0.80, 24.5, kind="random_eq"),
        _row("explorer_thesis", "test", 0, 0.97, 21.0),
    ]
    table = thesis_table(pd.DataFrame(rows))
    got = {(r.agent, r.split): r for r in table.itertuples()}
    assert set(got) == {("a2c_lstm", "train"), ("a2c_lstm", "test"), ("reinforce_lstm", "test")}
    train = got[("a2c_lstm", "train")]
    assert train.seeds == 2 and train.node_recall == pytest.approx(0.81)
    assert train.recall_diff == pytest.approx(0.81 - THESIS["a2c_lstm"]["train_node_recall"][0])
    assert train.steps_diff == pytest.approx(25.5 - 26.60) and train.reproduced
    assert train.thesis_steps_for_score_1 == pytest.approx(31.94)
    assert got[("a2c_lstm", "test")].steps_diff == pytest.approx(24.52 - 27.62)
    assert not got[("a2c_lstm", "test")].reproduced
    assert got[("reinforce_lstm", "test")].recall_diff == pytest.approx(-0.04)
    assert not got[("reinforce_lstm", "test")].reproduced
    text = "\n".join(thesis_lines(table))
    assert "| a2c_lstm | every_step | train | 2 | 0.810 ± 0.014 | 0.830 ± 0.019 | -0.020 |" in text
    means, seeds = text.split("**Against the thesis's own seeds**")
    assert means.count("| yes |") == 1 and means.count("| no |") == 2
    # the seed rule: train recall 0.81 vs the seeds' mean 0.8301 is −0.0201, just outside
    # ±0.02, though both seeds lie in [0.778, 0.886]; test 3.1 steps short
    assert seeds.count("| yes |") == 0
    assert "| train | 2 | no | recall -0.0201 (±0.02), steps -1.1 (±2), 0 of 2 seeds outside " \
        "[0.778, 0.886] |" in seeds
    assert "cap / collapse seeds 0 / 0 of 1" in seeds  # 21.3 steps: neither mode


def test_no_thesis_agent_gives_no_section():
    table = thesis_table(pd.DataFrame([_row("explorer_thesis", "test", 0, 0.97, 21.0)]))
    assert table.empty and thesis_lines(table) == []


def test_tables_over_several_reports_count_each_seed_once(tmp_path, capsys):
    from sb3_essgg.experiments.thesis_tables import main

    first, second = tmp_path / "a.csv", tmp_path / "b.csv"
    oracle = _row("oracle", "test", 0, 1.0, 16.5, kind="oracle")  # in both: not an agent's
    pd.DataFrame([_row("a2c_lstm", "test", 0, 0.80, 25.0), oracle]).to_csv(first, index=False)
    pd.DataFrame([_row("a2c_lstm", "test", 1, 0.86, 27.0), oracle]).to_csv(second, index=False)
    table = main([str(first), str(second), "--out", str(tmp_path / "thesis.csv")])
    row = table.iloc[0]
    assert row.seeds == 2 and row.node_recall == pytest.approx(0.83)
    assert pd.read_csv(tmp_path / "thesis.csv")["seeds"].tolist() == [2]
    assert "| a2c_lstm | every_step | test | 2 | 0.830 ± 0.042 |" in capsys.readouterr().out
    with pytest.raises(ValueError, match=r"a2c_lstm seed 0 \(test, every_step\) is in .*a.csv "
                                         r"and .*c.csv: give each run's rows once"):
        pd.DataFrame([_row("a2c_lstm", "test", 0, 0.81, 25.0)]).to_csv(tmp_path / "c.csv",
                                                                       index=False)
        main([str(first), str(tmp_path / "c.csv")])


def test_seed_rule_of_the_thesis_protocol_by_hand():
    """A2C: means within tolerance and every seed inside the thesis's range ± 0.03; REINFORCE:
    the cap / collapse shares by Fisher's exact test and each mode's recall."""
    from sb3_essgg.experiments.thesis_verdict import seed_verdict

    ok = seed_verdict("a2c_lstm", "train", [0.82, 0.84], [26.0, 27.5])
    assert ok["reproduced"] and "0 of 2 seeds outside [0.778, 0.886]" in ok["detail"]
    low_seed = seed_verdict("a2c_lstm", "train", [0.77, 0.89], [26.0, 27.5])  # mean 0.830
    assert not low_seed["reproduced"] and low_seed["failed"] == ["every seed in range"]
    short = seed_verdict("a2c_lstm", "test", [0.87, 0.87], [23.0, 24.0])  # 4.1 steps short
    assert short["failed"] == ["mean steps"]
    # the thesis's REINFORCE-LSTM train seeds: 5 run to the cap, 4 collapse; collapsed recall
    # by rank 0.448 0.499 0.540 0.603 (mean 0.5225), capped 0.689 0.819 0.834 0.837 0.837
    two_modes = seed_verdict("reinforce_lstm", "train", [0.52, 0.80, 0.51], [8.0, 39.0, 9.0])
    assert two_modes["reproduced"], two_modes["detail"]
    assert "cap / collapse seeds 1 / 2 of 3 vs the thesis's 5 / 4 of 10" in two_modes["detail"]
    all_collapse = seed_verdict("reinforce_lstm", "train", [0.55] * 8, [8.0] * 8)
    assert all_collapse["failed"] == ["mode shares"]  # 0 / 8 vs 5 / 4: p < 0.05
    wrong_recall = seed_verdict("reinforce_lstm", "train", [0.40, 0.80], [8.0, 39.0])
    assert wrong_recall["failed"] == ["mode recall"]
