"""The random walk of a given mean length (``stop_prob_for_mean_length``)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import sb3_essgg  # noqa: F401  (registers ESSGG-v0)
from sb3_essgg.agents import RandomWalkAgent, expected_length, stop_prob_for_mean_length
from sb3_essgg.experiments.episodes import run_episodes


def test_formula_inverse_and_limits():
    assert stop_prob_for_mean_length(40, 40) == 0.0
    assert stop_prob_for_mean_length(1, 40) == 1.0
    assert expected_length(0.0, 40) == 40.0 and expected_length(1.0, 40) == 1.0
    # Uniform over the 15 actions: E[L] = 15 (1 − (14/15)^40) = 14.050 (the README measured
    # 14.04 over 300 episodes).
    assert expected_length(1 / 15, 40) == pytest.approx(15 * (1 - (14 / 15) ** 40))
    assert expected_length(1 / 15, 40) == pytest.approx(14.05, abs=0.001)
    assert stop_prob_for_mean_length(expected_length(1 / 15, 40), 40) == pytest.approx(1 / 15)
    for target in (1.5, 10.0, 25.0, 39.9):
        p = stop_prob_for_mean_length(target, 40)
        assert 0 < p < 1 and expected_length(p, 40) == pytest.approx(target, abs=1e-8)
    # Brute-force E[min(G, T)] for a geometric G.
    p, t = 0.05, 30
    k = np.arange(1, t + 1)
    pmf = np.where(k < t, (1 - p) ** (k - 1) * p, (1 - p) ** (t - 1))
    assert expected_length(p, t) == pytest.approx(float((k * pmf).sum()))
    ps = [stop_prob_for_mean_length(m, 200) for m in (2, 20, 100, 199)]
    assert ps == sorted(ps, reverse=True)


def test_range_is_checked():
    for bad in (0.5, 41, -3):
        with pytest.raises(ValueError, match=r"mean_steps=.*expected a value in that range"):
            stop_prob_for_mean_length(bad, 40)
    with pytest.raises(ValueError, match="max_steps"):
        stop_prob_for_mean_length(5, 0)
    with pytest.raises(ValueError, match="stop_prob"):
        expected_length(1.5, 40)


@pytest.mark.parametrize("target", [8.0, 25.0])
def test_matches_the_real_env(target):
    env = gym.make("ESSGG-v0", scenes="train", observe_rgb=False, max_steps=40)
    p = stop_prob_for_mean_length(target, 40)
    records = run_episodes(env, RandomWalkAgent(stop_prob=p, seed=0), 300, seed=0)
    steps = np.array([r["steps"] for r in records])
    # Standard error of the mean over 300 episodes is ≤ 0.9 steps here; allow 3.5 of them.
    se = steps.std() / np.sqrt(len(steps))
    assert abs(steps.mean() - target) < 3.5 * se, (steps.mean(), target, se)
    assert steps.max() <= 40 and (target < 40) == (steps.min() < 40)
