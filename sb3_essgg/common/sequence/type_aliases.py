"""Batches the sequence buffers hand to training (like SB3's ``common/type_aliases.py``).

``SeqState``, a core's memory (a tuple of tensors with the batch in dim 1), is defined with the
cores in :mod:`sb3_essgg.policies.cores` and re-exported here.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch

from sb3_essgg.policies.cores import SeqState

__all__ = ["EpisodeBatch", "SeqState", "SequenceSamples"]


class SequenceSamples(NamedTuple):
    """A rollout of T steps × B envs; per-step arrays flattened time-major (N = T·B)."""

    observations: dict[str, torch.Tensor]  # (N, *shape)
    actions: torch.Tensor  # (N, action_dim) long
    episode_starts: torch.Tensor  # (T, B)
    old_values: torch.Tensor  # (N,)
    old_log_prob: torch.Tensor  # (N,)
    old_entropy: torch.Tensor  # (N,)
    advantages: torch.Tensor  # (N,)
    returns: torch.Tensor  # (N,)
    initial_state: SeqState  # memory before step 0, batch dim 1 = B


class EpisodeBatch(NamedTuple):
    """N complete episodes, padded to (T, N); per-step arrays hold the M = Σ T_i valid steps in
    row-major order of the (T, N) layout (step 0 of every episode, then step 1, …)."""

    observations: dict[str, torch.Tensor]  # (M, *shape)
    actions: torch.Tensor  # (M, action_dim) long
    mask: torch.Tensor  # (T, N) bool
    episode_starts: torch.Tensor  # (T, N), 1 at step 0
    returns: torch.Tensor  # (M,) discounted Monte-Carlo returns G_t
    old_log_prob: torch.Tensor  # (M,) rollout-time values, for checks
    old_entropy: torch.Tensor  # (M,)
    lengths: np.ndarray  # (N,)
    episode_returns: np.ndarray  # (N,) undiscounted sums of rewards
