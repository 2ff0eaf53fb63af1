"""The step breakdown of ``evaluate --moves``: MoveLog and move_table."""

from __future__ import annotations

import numpy as np
import pandas as pd

from sb3_essgg.envs.essgg_env import ESSGGEnv
from sb3_essgg.experiments.moves import KINDS, MoveLog, format_moves, move_table


def test_move_log_counts_a_wall_and_the_repeated_failure():
    env = MoveLog(ESSGGEnv(scenes="FloorPlan2", observe_rgb=False))
    env.reset(seed=3)  # from here MoveAhead succeeds 6 times, then the way is blocked
    actions = [(1, 0)] * 8 + [(1, 1), (0, 2), (0, 0)]
    for a in actions:
        *_, terminated, truncated, _ = env.step(np.array(a))
    assert terminated  # (Pass, Pass) is Stop
    assert env.episodes[0][6] == (1, 0, False)
    table = move_table(env.episodes)
    assert list(table.index) == list(KINDS)
    assert table.loc["move, succeeded", "steps"] == 6
    assert table.loc["move, failed", "steps"] == 2
    assert table.loc["move, failed", "repeats"] == 1  # the 8th step fails as the 7th did
    assert table.loc["stop", "steps"] == 1 and table.loc["rotate only", "steps"] == 1
    assert table["steps"].sum() == len(actions)
    assert abs(table["share"].sum() - 1.0) < 1e-12
    env.reset(seed=3)  # a new episode: a new list, the first one kept
    assert len(env.episodes) == 2 and env.episodes[1] == []
    text = format_moves(table)
    assert "moves failed" in text and "the same failed action again 1" in text


def test_evaluate_writes_the_move_table(tmp_path, capsys):
    from sb3_essgg import evaluate

    evaluate.main(["--agent", "random", "--stop-prob", "0.1", "--scenes", "FloorPlan14",
                   "--episodes", "3", "--plots", "0", "--moves", "--out", str(tmp_path)])
    table = pd.read_csv(tmp_path / "moves_random_every_step.csv", index_col="kind")
    assert list(table.index) == list(KINDS)
    assert table.loc["stop", "steps"] <= 3 and table["steps"].sum() >= 3
    assert "steps by kind" in capsys.readouterr().out
