"""A small features extractor for :class:`~sb3_essgg.envs.explorer_obs.ExplorerObservation`.

A conv stack reads the egocentric memory map, an MLP the scalars; their outputs are
concatenated. Sized so that SB3 PPO runs at thousands of env steps per second on one CPU thread
(about 0.1 M parameters with the defaults), unlike the thesis-size HGT extractor.
"""

from __future__ import annotations

import gymnasium as gym
import torch as th
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn


class MapEncoder(BaseFeaturesExtractor):
    """``map`` (B, C, S, S) → conv(3×3, stride 2) × len(channels) → flatten → Linear →
    ``map_dim``; ``scalars`` (B, K) → Linear → ``scalar_dim``; output (B, map_dim +
    scalar_dim), ReLU throughout. ``features_dim`` is that sum.

    Args:
        observation_space: ``Dict`` with ``map`` (C, S, S) and ``scalars`` (K,) Boxes.
        channels: output channels of each conv layer (3×3, stride 2, padding 1).
        map_dim / scalar_dim: widths of the two branches' outputs.
    """

    def __init__(self, observation_space: gym.spaces.Dict, channels: tuple[int, ...] = (16, 32, 32),
                 map_dim: int = 128, scalar_dim: int = 32) -> None:
        spaces = getattr(observation_space, "spaces", {})
        for key, ndim in (("map", 3), ("scalars", 1)):
            if key not in spaces or len(spaces[key].shape) != ndim:
                raise ValueError(f"MapEncoder needs a Dict space with {key!r} of {ndim} "
                                 f"dimensions; got {observation_space}")
        if not channels:
            raise ValueError("channels=(): expected at least one conv layer")
        super().__init__(observation_space, features_dim=int(map_dim) + int(scalar_dim))
        c, s, _ = spaces["map"].shape
        layers: list[nn.Module] = []
        for out in channels:
            layers += [nn.Conv2d(c, int(out), 3, stride=2, padding=1), nn.ReLU()]
            c = int(out)
        layers.append(nn.Flatten())
        self.cnn = nn.Sequential(*layers)
        with th.no_grad():
            n_flat = self.cnn(th.zeros(1, *spaces["map"].shape)).shape[1]
        self.map_head = nn.Sequential(nn.Linear(n_flat, int(map_dim)), nn.ReLU())
        self.scalar_head = nn.Sequential(
            nn.Linear(spaces["scalars"].shape[0], int(scalar_dim)), nn.ReLU())

    def forward(self, observations: dict[str, th.Tensor]) -> th.Tensor:
        m = self.map_head(self.cnn(observations["map"].float()))
        return th.cat([m, self.scalar_head(observations["scalars"].float())], dim=1)
