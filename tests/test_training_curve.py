"""Node Recall over env steps from a zoo log folder (Monitor CSVs written by SB3's Monitor)."""

from __future__ import annotations

import gymnasium as gym
import pandas as pd
import pytest
from stable_baselines3.common.monitor import Monitor

from sb3_essgg.experiments import training_curve
from sb3_essgg.io import CorruptFileError
from sb3_essgg.zoo.blocks import MONITOR_KWARGS


def _monitored_episodes(run, episodes: int, info_keywords=MONITOR_KWARGS["info_keywords"]):
    run.mkdir(parents=True)
    env = Monitor(gym.make("ESSGG-v0", scenes=["FloorPlan4"], max_steps=4, observe_rgb=False),
                  str(run / "0"), info_keywords=info_keywords)
    env.reset(seed=0)
    done = 0
    while done < episodes:
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            done += 1
            env.reset()
    env.close()


def test_png_of_node_recall_over_env_steps(tmp_path):
    run = tmp_path / "logs" / "ppo" / "ESSGG-v0_1"
    _monitored_episodes(run, 6)
    df = training_curve.training_episodes(run)
    written = pd.read_csv(run / "0.monitor.csv", skiprows=1)
    assert len(df) == 6 and df["env_step"].iloc[-1] == written["l"].sum()
    assert df["node_recall"].between(0, 1).all()
    out = training_curve.main(["-f", str(tmp_path / "logs"), "--algo", "ppo", "--window", "3",
                               "--out", str(tmp_path / "recall.png")])
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_monitor_without_node_recall_names_the_problem(tmp_path):
    run = tmp_path / "ESSGG-v0_1"
    _monitored_episodes(run, 1, info_keywords=())
    with pytest.raises(ValueError, match="no node_recall column.*shipped config"):
        training_curve.training_episodes(run)


def test_a_torn_last_row_is_dropped_with_a_warning_and_a_torn_middle_row_is_an_error(tmp_path):
    run = tmp_path / "ESSGG-v0_1"
    _monitored_episodes(run, 3)
    path = run / "0.monitor.csv"
    whole = path.read_bytes()
    written = pd.read_csv(path, skiprows=1)
    path.write_bytes(whole[:-7])  # killed while the Monitor wrote its third row
    torn = path.read_bytes()
    with pytest.warns(UserWarning, match=rf"Monitor CSV '{path}' line 5: the last row is torn "
                                         r"\(cut mid-write: .*\); dropped, the 2 rows before "
                                         "it are kept"):
        df = training_curve.training_episodes(run)
    pd.testing.assert_frame_equal(df[list(written.columns)], written.iloc[:2])
    assert path.read_bytes() == torn  # read, never rewritten
    lines = whole.decode().splitlines(keepends=True)
    lines[3] = lines[3][:9] + "\r\n"  # the second row cut, and a third written after it
    path.write_text("".join(lines), newline="")
    with pytest.raises(CorruptFileError, match=rf"Monitor CSV '{path}' is truncated or corrupt "
                                               r"\(ValueError: line 4: \d fields, the header "
                                               r"has 8: .*\); the training episodes of this "
                                               "file are lost"):
        training_curve.training_episodes(run)
