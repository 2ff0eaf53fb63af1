"""Objects left unseen: pose support per object, the miss recorder and the evaluate flag."""

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

from sb3_essgg import ENV_ID, evaluate
from sb3_essgg.agents import make_agent
from sb3_essgg.experiments.episodes import run_episodes
from sb3_essgg.experiments.misses import MissRecorder, by_support, object_difficulty
from sb3_essgg.scenes.catalog import load_scene


def test_pose_support_counts_the_poses_whose_single_view_sees_the_object():
    scene = load_scene("FloorPlan14")
    table = object_difficulty(scene)
    assert len(table) == scene.n_objects and list(table["node"]) == list(range(scene.n_objects))
    seen = np.zeros(scene.n_objects, int)
    visible = np.zeros(scene.n_objects, int)
    for pose in range(scene.n_poses):
        objs, vals = scene.visible(pose)
        visible[objs] += 1
        seen[objs[vals >= 0.8]] += 1
    assert (table["poses_seen"].to_numpy() == seen).all()
    assert (table["poses_visible"].to_numpy() == visible).all()
    assert (table["poses_seen"] <= table["poses_visible"]).all() and seen.min() < seen.max()
    assert np.allclose(table["support"], seen / scene.n_poses)


def test_recorder_counts_exactly_the_objects_below_the_threshold_at_each_end():
    env = gym.make(ENV_ID, scenes=["FloorPlan14", "FloorPlan15"], max_steps=6,
                   observe_rgb=False, scene_sampling="cycle")
    recorder = MissRecorder()
    records = run_episodes(env, make_agent("random", seed=0, stop_prob=0.0), 4, seed=3,
                           on_episode=recorder)
    table = recorder.miss_table()
    sizes = {s: load_scene(s).n_objects for s in ("FloorPlan14", "FloorPlan15")}
    assert len(table) == sum(sizes.values())
    assert set(table.groupby("scene")["episodes"].first()) == {2}
    # what Node Recall leaves out, object by object: N · (1 − recall) per episode
    expected = sum(round(sizes[r["scene"]] * (1 - r["node_recall"])) for r in records)
    assert table["missed"].sum() == expected > 0
    assert table["miss_rate"].between(0, 1).all()
    bands = by_support(table)
    assert bands["objects"].sum() == len(table)
    assert bands["share_of_objects"].sum() == pytest.approx(1.0)
    assert bands["share_of_misses"].sum() == pytest.approx(1.0)
    env.close()


def test_an_empty_recorder_says_so():
    with pytest.raises(ValueError, match="no episode"):
        MissRecorder().miss_table()


def test_evaluate_writes_the_miss_table(tmp_path, capsys):
    evaluate.main(["--agent", "frontier", "--budget", "5", "--scenes", "FloorPlan14",
                   "--episodes", "2", "--plots", "0", "--misses", "--out", str(tmp_path)])
    table = pd.read_csv(tmp_path / "misses_frontier_every_step.csv")
    assert set(table["episodes"]) == {2} and table["missed"].sum() > 0
    assert "objects unseen at the end of an episode" in capsys.readouterr().out
