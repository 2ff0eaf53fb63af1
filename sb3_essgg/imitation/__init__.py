"""Imitation: pretraining (thesis 6.4.2), behavioural cloning of the expert demonstrations to
warm-start the feature encoder of the RL agents (``pretrained_encoder=PATH``). DAgger with the
oracle expert before PPO is an algorithm of its own: :mod:`sb3_essgg.dagger_ppo`."""

from sb3_essgg.features.encoder_file import load_pretrained_encoder, save_encoder
from sb3_essgg.imitation.dataset import (
    PadCollate,
    SequenceBatch,
    TrajectoryDataset,
    class_weights,
    split_by_trajectory,
)
from sb3_essgg.imitation.model import ImitationAgent

__all__ = ["ImitationAgent", "PadCollate", "SequenceBatch", "TrajectoryDataset",
           "class_weights", "load_pretrained_encoder", "save_encoder", "split_by_trajectory"]
