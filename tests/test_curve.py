"""Learning-curve tables: the report's per-checkpoint aggregation over seeds."""

from __future__ import annotations

import pandas as pd
import pytest

from sb3_essgg.experiments.curve import CURVE_COLUMNS, chosen_on_train, collect_curves, curve_table


def test_curve_table_averages_seeds_per_checkpoint() -> None:
    rows = [dict(env_steps=s, split="test", node_recall=r, node_recall_ci95=0.01, steps=n,
                 random_eq=w, random_eq_ci95=0.02, agent="x", seed=seed,
                 visibility_update="every_step")
            for seed, (r, w) in enumerate([(0.9, 0.7), (0.8, 0.6)])
            for s, n in ((50_000, 20.0), (100_000, 18.0))]
    tab = curve_table(pd.DataFrame(rows))
    assert tab["env_steps"].tolist() == [50_000, 100_000]
    assert tab["seeds"].tolist() == [2, 2]
    assert tab["node_recall"].tolist() == pytest.approx([0.85, 0.85])
    assert tab["node_recall_std"].tolist() == pytest.approx([0.0707107] * 2, rel=1e-5)
    assert tab["diff"].tolist() == pytest.approx([0.2, 0.2])
    assert tab["diff_std"].tolist() == pytest.approx([0.0, 0.0], abs=1e-12)


def test_collect_curves_tags_rows_with_their_run(tmp_path) -> None:
    run = tmp_path / "runs" / "a-every_step-s3"
    run.mkdir(parents=True)
    pd.DataFrame([[100, "train", 0.5, 0.1, 9.0, 0.4, 0.1]], columns=CURVE_COLUMNS).to_csv(
        run / "curve.csv", index=False)
    spec = {"agent": "a", "seed": 3, "visibility_update": "every_step"}
    runs = [{"run": "a-every_step-s3", "spec": spec},
            {"run": "no-curve", "spec": dict(spec, seed=4)}]  # a run without a curve is skipped
    df = collect_curves(tmp_path, runs)
    assert len(df) == 1 and df.loc[0, "seed"] == 3 and df.loc[0, "agent"] == "a"
    assert collect_curves(tmp_path, []).empty


def test_collect_curves_leaves_out_rows_of_other_settings(tmp_path) -> None:
    run = tmp_path / "runs" / "a-every_step-s0"
    run.mkdir(parents=True)
    rows = [[100, "train", 0.5, 0.1, 9.0, 0.4, 0.1, "aaa"], [100, "train", 0.7, 0.1, 9.0, 0.4,
                                                            0.1, "bbb"]]
    pd.DataFrame(rows, columns=[*CURVE_COLUMNS, "settings_hash"]).to_csv(run / "curve.csv",
                                                                         index=False)
    spec = {"agent": "a", "seed": 0, "visibility_update": "every_step"}
    df = collect_curves(tmp_path, [{"run": "a-every_step-s0", "spec": spec, "curve": "bbb"}])
    assert df["node_recall"].tolist() == [0.7] and "settings_hash" not in df.columns


def test_chosen_on_train_picks_by_train_recall_under_the_length_cap() -> None:
    # seed 0: 100k has the best train recall but is too long for a 25-step cap; 50k is chosen
    # even though 150k is better on test (selection never looks at test).
    table = {0: [(50_000, 0.90, 20.0, 0.91), (100_000, 0.95, 30.0, 0.97),
                 (150_000, 0.89, 19.0, 0.99)],
             1: [(50_000, 0.80, 40.0, 0.90)]}  # no checkpoint under the cap: left out
    rows = [dict(env_steps=k, split=split, node_recall=nr, node_recall_ci95=0.0, steps=n,
                 random_eq=0.5, random_eq_ci95=0.0, agent="x", seed=seed,
                 visibility_update="every_step")
            for seed, cps in table.items() for k, train_nr, n, test_nr in cps
            for split, nr in (("train", train_nr), ("test", test_nr))]
    df = pd.DataFrame(rows)
    capped = chosen_on_train(df, max_steps=25)
    assert capped["seed"].tolist() == [0]
    assert capped.loc[0, "env_steps"] == 50_000
    assert capped.loc[0, "test_node_recall"] == pytest.approx(0.91)
    assert capped.loc[0, "test_random_eq"] == pytest.approx(0.5)  # the walk beside it
    free = chosen_on_train(df)
    assert free.set_index("seed")["env_steps"].to_dict() == {0: 100_000, 1: 50_000}
    assert chosen_on_train(pd.DataFrame()).empty
    assert chosen_on_train(df[df["split"] == "test"]).empty  # nothing to select on
