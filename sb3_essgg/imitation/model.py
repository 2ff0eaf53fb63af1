"""``ImitationAgent`` (thesis 6.4.2): the model behavioural cloning trains.

The agent is :class:`~sb3_essgg.features.ESSGGExtractor` per step, a 2-layer LSTM over the
episode and an MLP head over the 15 flat actions ``move * 3 + rotate``. Only the extractor
survives pretraining, as an ``encoder.pt`` (:mod:`sb3_essgg.features.encoder_file`).
"""

from __future__ import annotations

from typing import Any

import torch
from gymnasium import spaces
from torch import nn
from torch.nn.utils.rnn import pack_padded_sequence, pad_packed_sequence

from sb3_essgg.envs.motion import N_ACTIONS
from sb3_essgg.features.extractor import ESSGGExtractor


class ImitationAgent(nn.Module):
    """Extractor → LSTM → MLP head, trained to predict the expert's flat action.

    Args:
        observation_space: the (filtered) Dict space of the demos, see
            :func:`sb3_essgg.imitation.dataset.observation_space_for`.
        extractor_kwargs: :class:`ESSGGExtractor` kwargs (``vision``, ``graph_hidden``, …).
        lstm_hidden / lstm_layers: the sequence core (thesis 512 / 2).
        head_hidden: width of the head's hidden layer (thesis 512).
        n_actions: output classes (15).
    """

    def __init__(self, observation_space: spaces.Dict, extractor_kwargs: dict[str, Any],
                 lstm_hidden: int = 512, lstm_layers: int = 2, head_hidden: int = 512,
                 n_actions: int = N_ACTIONS) -> None:
        super().__init__()
        self.extractor_kwargs = dict(extractor_kwargs)
        self.extractor = ESSGGExtractor(observation_space, **self.extractor_kwargs)
        self.lstm = nn.LSTM(self.extractor.features_dim, lstm_hidden, num_layers=lstm_layers,
                            batch_first=True)
        self.head = nn.Sequential(nn.Linear(lstm_hidden, head_hidden), nn.ReLU(),
                                  nn.Linear(head_hidden, n_actions))

    def forward(self, obs: dict[str, torch.Tensor], lengths: torch.Tensor) -> torch.Tensor:
        """Logits of every valid step.

        Args:
            obs: preprocessed observations, each (B, T, …) with padding after step
                ``lengths[b] - 1`` of trajectory b (its content is never read).
            lengths: (B,) long, valid steps per trajectory (≥ 1).

        Returns:
            (N, n_actions) with N = lengths.sum(), in the row-major order of the (B, T) mask
            (trajectory 0's steps, then trajectory 1's, …): the order of ``labels[mask]``.
        """
        first = next(iter(obs.values()))
        b, t = first.shape[:2]
        mask = torch.arange(t, device=first.device)[None, :] < lengths.to(first.device)[:, None]
        # Only valid steps enter the extractor: padding can then not reach BatchNorm
        # statistics of a fine-tuned ResNet, nor cost time.
        feats = self.extractor({k: v[mask] for k, v in obs.items()})  # (N, F)
        seq = feats.new_zeros(b, t, feats.shape[-1])
        seq[mask] = feats
        packed = pack_padded_sequence(seq, lengths.cpu(), batch_first=True,
                                      enforce_sorted=False)
        out, _ = self.lstm(packed)
        hidden, _ = pad_packed_sequence(out, batch_first=True, total_length=t)  # (B, T, H)
        return self.head(hidden[mask])
