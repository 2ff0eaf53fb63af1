"""MapEncoder: output shape, gradients, and use inside SB3 PPO's MultiInputPolicy."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th

import sb3_essgg  # noqa: F401
from sb3_essgg.envs.explorer_obs import ExplorerObservation
from sb3_essgg.features.map_encoder import MapEncoder


def test_shapes_and_gradients(one_torch_thread):
    space = gym.spaces.Dict({"map": gym.spaces.Box(0, 1, (9, 33, 33), np.float32),
                             "scalars": gym.spaces.Box(0, 1, (22,), np.float32)})
    enc = MapEncoder(space, channels=(8, 16), map_dim=64, scalar_dim=16)
    assert enc.features_dim == 80
    obs = {"map": th.rand(5, 9, 33, 33, requires_grad=True), "scalars": th.rand(5, 22)}
    out = enc(obs)
    assert out.shape == (5, 80)
    out.sum().backward()
    assert obs["map"].grad.abs().sum() > 0


def test_rejects_space_without_map():
    with pytest.raises(ValueError, match="map"):
        MapEncoder(gym.spaces.Dict({"scalars": gym.spaces.Box(0, 1, (3,), np.float32)}))


def test_ppo_multi_input_policy(one_torch_thread):
    from stable_baselines3 import PPO

    env = ExplorerObservation(gym.make("ESSGG-v0", scenes="FloorPlan1", observe_rgb=False))
    model = PPO("MultiInputPolicy", env, n_steps=16, batch_size=16, n_epochs=1, seed=0,
                policy_kwargs={"features_extractor_class": MapEncoder})
    model.learn(32)
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs)
    assert action.shape == (2,) and env.action_space.contains(action)
