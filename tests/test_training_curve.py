"""Node Recall over env steps from a zoo log folder (Monitor CSVs written by SB3's Monitor)."""

from __future__ import annotations

import gymnasium as gym
import pandas as pd
import pytest
from stable_baselines3.common.monitor import Monitor

from sb3_essgg.experiments import training_curve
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
