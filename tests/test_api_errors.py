"""Errors from the Python API name their cause: ``predict`` on an observation with a missing or
extra key, the explorer wrappers on another env, a weight given as a string, a results CSV
without a column (sb3_essgg.arguments.checked, SequenceActorCriticPolicy.obs_to_tensor,
sb3_essgg.envs.explorer_reward.essgg_base, sb3_essgg.io.read_csv_table)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
from test_policies import tiny_policy

import sb3_essgg  # noqa: F401  (registers ESSGG-v0)
from sb3_essgg.arguments import checked
from sb3_essgg.envs import ExplorerObservation, RecallReward
from sb3_essgg.experiments.thesis_tables import main as thesis_tables
from sb3_essgg.io import CorruptFileError
from sb3_essgg.zoo.explorer import explorer_hyperparams
from sb3_essgg.zoo.graph_explorer import graph_a2c_hyperparams, graph_explorer_hyperparams
from sb3_essgg.zoo.sb3_algos import sb3_hyperparams


def test_predict_names_a_missing_or_an_unexpected_key():
    policy = tiny_policy("lstm")
    obs = {"x": np.zeros(5, np.float32)}
    assert policy.predict(obs)[0].shape == (2,)
    with pytest.raises(ValueError, match=r"SequenceActorCriticPolicy: the observation's keys do "
                                         r"not match the policy's observation space: missing "
                                         r"\[\], unexpected \['extra'\] \(expected \['x'\]\)"):
        policy.predict({**obs, "extra": np.zeros(2)})
    with pytest.raises(ValueError, match=r"missing \['x'\], unexpected \[\]"):
        policy.predict({})
    with pytest.raises(ValueError, match=r"expected an observation dict with the keys \['x'\], "
                                         r"got ndarray"):
        policy.predict(np.zeros(5, np.float32))


def test_explorer_wrappers_on_another_env_name_the_wrapper_and_the_env():
    env = gym.make("CartPole-v1")
    with pytest.raises(ValueError, match=r"RecallReward needs an ESSGG-v0 env "
                                         r"\(sb3_essgg.envs.ESSGGEnv, in any wrappers\), got "
                                         r"CartPoleEnv \(CartPole-v1\)"):
        RecallReward(env)
    with pytest.raises(ValueError, match=r"ExplorerObservation needs an ESSGG-v0 env \(a Dict "
                                         r"observation with the keys \['pose', .*\]\), got "
                                         r"CartPoleEnv \(CartPole-v1\) with a Box observation"):
        ExplorerObservation(env)
    keys = gym.make("ESSGG-v0", scenes="FloorPlan1", observe_rgb=False).observation_space
    other = _DictEnv(keys)  # the keys, but no step cap
    with pytest.raises(ValueError, match=r"ExplorerObservation needs the env's step cap "
                                         r"max_steps \(an ESSGG-v0 setting\); _DictEnv has none"):
        ExplorerObservation(other)


class _DictEnv(gym.Env):
    def __init__(self, space):
        self.observation_space, self.action_space = space, gym.spaces.Discrete(2)


@pytest.mark.parametrize("value", ["0.01", float("nan"), float("inf"), -0.1, True, None])
def test_a_recall_weight_that_is_not_a_finite_number_is_named(value):
    env = gym.make("ESSGG-v0", scenes="FloorPlan1", observe_rgb=False)
    message = rf"rho={value!r}: expected a finite number ≥ 0".replace("(", r"\(")
    with pytest.raises(ValueError, match=message):
        RecallReward(env, rho=value)
    with pytest.raises(ValueError, match=message.replace("rho", "beta")):
        RecallReward(env, beta=value)
    configs = [lambda: explorer_hyperparams(rho=value),
               lambda: graph_explorer_hyperparams(rho=value)]
    if value is not None:  # None there: no recall reward to weigh
        configs += [lambda: graph_a2c_hyperparams(reward="recall", rho=value),
                    lambda: sb3_hyperparams("a2c", reward="recall", rho=value)]
    for config in configs:
        with pytest.raises(ValueError, match=message):
            config()
    assert RecallReward(env, rho=0, beta=0.5).rho == 0.0


def test_checked_bounds_and_whole_numbers():
    assert checked("n", 3.0, int, low=1) == 3 and isinstance(checked("n", 3.0, int), int)
    with pytest.raises(ValueError, match=r"n=2.5: expected an integer ≥ 1"):
        checked("n", 2.5, int, low=1)
    with pytest.raises(ValueError, match=r"p=0: expected a finite number in \(0, 1\]"):
        checked("p", 0, low=0, high=1, low_open=True)


def _results(path, **drop_or_set):
    row = {"who": "a2c_lstm", "kind": "agent", "split": "test", "visibility_update": "every_step",
           "seed": 0, "node_recall": 0.87, "steps": 27.0, "steps_for_score_1": 31.0}
    for key, value in drop_or_set.items():
        if value is None:
            row.pop(key)
        else:
            row[key] = value
    pd.DataFrame([row]).to_csv(path, index=False)
    return path


def test_thesis_tables_on_a_bad_csv_names_the_file_and_the_column(tmp_path, capsys):
    good = _results(tmp_path / "good.csv")
    assert len(thesis_tables([str(good)])) == 1
    before = good.read_bytes()
    cases = {"no_kind.csv": (dict(kind=None), r"missing columns \['kind'\]"),
             "text.csv": (dict(steps="many"), r"line 2: column 'steps' holds 'many', not a "
                                              r"number"),
             "empty.csv": (None, r"is truncated or corrupt \(EmptyDataError")}
    for name, (change, message) in cases.items():
        path = tmp_path / name
        if change is None:
            path.write_text("")
        else:
            _results(path, **change)
        with pytest.raises(CorruptFileError, match=rf"report results table '{path}'.*{message}"
                                                   r".*write the report again"):
            thesis_tables([str(good), str(path)])
    assert good.read_bytes() == before
