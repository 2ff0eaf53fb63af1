"""The length the thesis reward pays for: returns after k steps and the best stop per ρ."""

import gymnasium as gym
import numpy as np
import pytest

from sb3_essgg import ENV_ID
from sb3_essgg.agents import RandomWalkAgent
from sb3_essgg.experiments.episodes import run_episodes
from sb3_essgg.experiments.optimal_length import best_lengths, measure, return_after_k


def test_records_carry_each_steps_reward_and_they_sum_to_the_return():
    env = gym.make(ENV_ID, scenes=["FloorPlan14"], max_steps=8, observe_rgb=False)
    records = run_episodes(env, RandomWalkAgent(stop_prob=0.2, seed=1), 3, seed=0)
    for r in records:
        assert len(r["rewards"]) == r["steps"] == len(r["recalls"]) - 1
        assert sum(r["rewards"]) == pytest.approx(r["return"])
    env.close()


def test_best_length_of_known_returns():
    # gains 0.5, 0.3, 0.1, 0.05 per step; the second episode stopped after 2 steps
    records = [{"rewards": [0.5, 0.3, 0.1, 0.05]}, {"rewards": [0.5, 0.3]}]
    returns, lengths = return_after_k(records, max_steps=4)
    assert np.allclose(returns, [[0, 0.5, 0.8, 0.9, 0.95], [0, 0.5, 0.8, 0.8, 0.8]])
    assert lengths.tolist() == [4, 2]
    table = best_lengths(returns, lengths, [0.0, 0.2, 0.4, 1.0]).set_index("rho")
    assert table.loc[0.0, "best_fixed_length"] == 4  # free steps: go to the cap
    assert table.loc[0.2, "best_fixed_length"] == 2  # the third step gains 0.1 < 0.2
    assert table.loc[0.4, "best_fixed_length"] == 1
    assert table.loc[1.0, "best_fixed_length"] == 0  # no step is worth its cost
    # the stopped episode pays no cost after its end: at rho 0.2 and k = 4 it keeps 0.8 - 0.4
    assert table.loc[0.2, "return_at_full_length"] == pytest.approx(((0.95 - 0.8) + 0.4) / 2)
    assert table.loc[0.2, "mean_best_stop"] == 2.0


def test_a_larger_step_cost_never_pays_for_a_longer_episode():
    table = measure("random", [0.0, 0.014, 0.071, 1.0], scenes="FloorPlan14", episodes=4,
                    max_steps=12)
    lengths = table["best_fixed_length"].tolist()
    assert lengths == sorted(lengths, reverse=True) and lengths[-1] == 0
    assert lengths[0] > lengths[2]
    assert (np.diff(table["mean_return_at_best"]) <= 1e-12).all()
