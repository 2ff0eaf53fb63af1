"""explorer_report: the equal-length random walk's stop probability and the CI summary."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_essgg.agents import RandomWalkAgent
from sb3_essgg.agents.equal_length import expected_length
from sb3_essgg.agents.equal_length import stop_prob_for_mean_length as stop_prob_for_length
from sb3_essgg.experiments.explorer_report import summary


@pytest.mark.parametrize("length", [1.0, 5.5, 14.04, 25.0, 39.9, 40.0])
def test_stop_prob_inverts_expected_length(length):
    p = stop_prob_for_length(length, 40)
    assert expected_length(p, 40) == pytest.approx(length, abs=1e-6)


def test_uniform_walk_length_and_simulation():
    assert expected_length(1 / 15, 40) == pytest.approx(15 * (1 - (14 / 15) ** 40))
    agent = RandomWalkAgent(stop_prob=stop_prob_for_length(25.0, 40), seed=0)
    stops = agent._walk(200_000)
    p_hat = np.mean((stops == 0).all(axis=1))
    assert p_hat == pytest.approx(agent.stop_prob, rel=0.05)
    with pytest.raises(ValueError, match="mean_steps"):
        stop_prob_for_length(41.0, 40)


def test_summary_ci():
    recs = [{"node_recall": r, "steps": 10.0} for r in (0.5, 0.7, 0.9, 1.1)]
    s = summary(recs)
    assert s["node_recall"] == pytest.approx(0.8)
    assert s["ci95"] == pytest.approx(1.96 * np.std([0.5, 0.7, 0.9, 1.1], ddof=1) / 2)
    assert s["mean_steps"] == 10.0 and s["episodes"] == 4
