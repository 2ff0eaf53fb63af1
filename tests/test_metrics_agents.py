"""Metrics (eq. 20–22, recall curve) and the reference agents."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env

import sb3_essgg  # noqa: F401
from sb3_essgg.agents import RandomWalkAgent, SpinThenRandomWalkAgent, make_agent
from sb3_essgg.experiments.episodes import run_episodes, summarise
from sb3_essgg.metrics import aggregate, mean_steps, node_recall, recall_curve, steps_for_score_1


def test_metric_formulas():
    assert node_recall(np.array([0.8, 0.79, 1.0, 0.0])) == 0.5  # V ≥ 0.8 counts (eq. 20)
    assert mean_steps([20, 30]) == 25.0
    # Thesis 7.1 example: 0.7 in 20 steps → ≈ 28.6; 0.95 in 28 steps → ≈ 29.5.
    assert steps_for_score_1(20, 0.7) == pytest.approx(28.571, abs=1e-3)
    assert steps_for_score_1(28, 0.95) == pytest.approx(29.474, abs=1e-3)
    assert steps_for_score_1(5, 0.0) == 5e6
    curve = recall_curve([[0.1, 0.5], [0.2, 0.3, 0.4, 0.9]], max_steps=3)
    np.testing.assert_allclose(curve, [0.15, 0.4, 0.45, 0.7])
    agg = aggregate([{"node_recall": 0.5, "steps": 10}, {"node_recall": 1.0, "steps": 30}])
    assert agg["steps_mean"] == 20 and agg["steps_for_score_1"] == pytest.approx(20 / 0.75)
    assert agg["episodes"] == 2 and isinstance(agg["episodes"], int)
    assert "mean_steps" not in agg and "steps_for_score_1_mean" not in agg  # one definition
    assert agg["node_recall_std"] == pytest.approx(0.25)
    # eq. 22 on the means stays finite when one episode saw nothing
    agg = aggregate([{"node_recall": 0.0, "steps": 40}, {"node_recall": 0.8, "steps": 20}])
    assert agg["steps_for_score_1"] == pytest.approx(30 / 0.4)
    with pytest.raises(ValueError):
        recall_curve([[0.1] * 5], max_steps=3)
    with pytest.raises(ValueError):
        node_recall(np.array([]))


def test_random_walk_stop_probability_and_batches():
    obs = {"pose": np.zeros((4000, 4), np.float32)}
    acts, state = RandomWalkAgent(stop_prob=0.25, seed=0).predict(obs)
    assert acts.shape == (4000, 2) and state.tolist() == [1] * 4000
    stop = np.all(acts == 0, axis=1).mean()
    assert 0.22 < stop < 0.28
    never = RandomWalkAgent(stop_prob=0.0, seed=0).predict(obs)[0]
    assert not np.any(np.all(never == 0, axis=1))
    single, _ = RandomWalkAgent(seed=1).predict({"pose": np.zeros(4, np.float32)})
    assert single.shape == (2,)
    with pytest.raises(ValueError):
        make_agent("teleport")


def test_spin_agent_spins_then_walks_and_resets_per_episode():
    agent = SpinThenRandomWalkAgent(spin_steps=3, stop_prob=0.0, seed=0)
    obs = {"pose": np.zeros((2, 4), np.float32)}
    state, start = None, np.array([True, True])
    seq = []
    for i in range(5):
        a, state = agent.predict(obs, state, start)
        seq.append(a)
        start = np.array([False, i == 1])  # env 1 starts a new episode after step 2
    assert all((seq[i][0] == [0, 2]).all() for i in range(3))
    assert not (seq[3][0] == [0, 2]).all() or not (seq[4][0] == [0, 2]).all()
    assert (seq[2][1] == [0, 2]).all() and (seq[3][1] == [0, 2]).all()  # env 1 spins again


def test_agents_drive_env_and_vec_env():
    env = gym.make("ESSGG-v0", scenes=["FloorPlan4", "FloorPlan14"], observe_rgb=False)
    recs = run_episodes(env, RandomWalkAgent(seed=0), 6, seed=0)
    assert len(recs) == 6 and all(1 <= r["steps"] <= 40 for r in recs)
    assert all(len(r["recalls"]) == r["steps"] + 1 for r in recs)
    summary = summarise(recs)
    assert set(summary) <= {"FloorPlan4", "FloorPlan14", "overall"}
    assert summary["overall"]["episodes"] == 6
    vec = make_vec_env("ESSGG-v0", n_envs=2, seed=0,
                       env_kwargs={"scenes": "FloorPlan4", "observe_rgb": False})
    obs = vec.reset()
    agent, state = SpinThenRandomWalkAgent(seed=0), None
    start = np.ones(2, dtype=bool)
    for _ in range(50):
        actions, state = agent.predict(obs, state, start)
        obs, _, start, _ = vec.step(actions)
    assert state.shape == (2,)


def test_spin_exploits_every_step_mode_only():
    """The loophole: spinning in place raises V only when repeated views count (section 7.5)."""
    res = {}
    for mode in ("every_step", "once_per_pose"):
        env = gym.make("ESSGG-v0", scenes="FloorPlan11", observe_rgb=False,
                       visibility_update=mode)
        agent = SpinThenRandomWalkAgent(spin_steps=40, seed=0)
        res[mode] = np.mean([r["node_recall"] for r in run_episodes(env, agent, 10, seed=3)])
    assert res["every_step"] > res["once_per_pose"]


def test_evaluate_writes_the_recall_after_k_picture_with_ci(tmp_path):
    from sb3_essgg import evaluate

    results = evaluate.main(["--agent", "spin", "--scenes", "FloorPlan15", "--episodes", "4",
                             "--compare-random", "--out", str(tmp_path), "--plots", "1"])
    r = results["every_step"]["spin"]
    assert len(r["recall_curve"]) == len(r["recall_curve_ci95"]) == 41
    assert all(h >= 0 for h in r["recall_curve_ci95"]) and max(r["recall_curve_ci95"]) > 0
    assert "_curves" not in r  # per-episode matrices are not returned or saved
    png = tmp_path / "recall_after_k_every_step.png"
    assert png.is_file() and png.stat().st_size > 10_000
    assert sorted(p.name for p in (tmp_path / "spin_every_step").iterdir()) == [
        "episode0_FloorPlan15.png"]
