"""sb3-contrib's ``MultiInputLstmPolicy`` whose training replay runs each LSTM once per minibatch.

RecurrentPPO's update cuts the rollout into sequences that start at an episode start or at the
rollout's start and pads them to one length (``RecurrentRolloutBuffer``; padding steps have
``episode_start`` 0). Its ``_process_sequence`` then sees an episode start at the first step of
most sequences and falls back to stepping the LSTM one time step at a time over the whole
padded batch: with 40-step episodes a minibatch of 128 steps costs ~35 LSTM calls forward and
backward per LSTM, each with the fixed cost of an ``nn.LSTM`` call.

:class:`SegmentedLstmPolicy` applies the episode start of each sequence's first step to its
initial state and runs the LSTM over all steps in one call: the same arithmetic as stepping
(outputs equal, gradients to float rounding; tests/test_recurrent_ppo_policy.py). A sequence
with an episode start after its first step (not produced by sb3-contrib's buffer) is stepped as
before. Measured on ``graph_explorer_ego`` (HGT 64, LSTM 128, minibatch 128; forward + backward
of one minibatch, 1 thread, two training jobs beside it): 0.36–0.46 s → 0.31 s.
"""

from __future__ import annotations

import torch
from sb3_contrib.common.recurrent.policies import RecurrentMultiInputActorCriticPolicy
from torch import nn


class SegmentedLstmPolicy(RecurrentMultiInputActorCriticPolicy):
    """``MultiInputLstmPolicy`` (same arguments, parameters and outputs) with a one-call replay.

    Zoo name: ``"policy": "sb3_essgg.policies.recurrent_ppo.SegmentedLstmPolicy"`` with
    ``--algo ppo_lstm``.
    """

    @staticmethod
    def _process_sequence(features: torch.Tensor, lstm_states: tuple[torch.Tensor, torch.Tensor],
                          episode_starts: torch.Tensor, lstm: nn.LSTM
                          ) -> tuple[torch.Tensor, tuple[torch.Tensor, torch.Tensor]]:
        """The LSTM over padded sequences.

        Args:
            features: (n_seq · T, F), sequence-major (sequence s's step t at row s·T + t).
            lstm_states: (h, c), each (layers, n_seq, hidden): the state before each sequence.
            episode_starts: (n_seq · T,) 1.0 where an episode starts (the state is reset).
            lstm: the actor's or critic's ``nn.LSTM``.

        Returns:
            (n_seq · T, hidden) outputs in the rows of ``features``, and the states after the
            last step, as :meth:`RecurrentActorCriticPolicy._process_sequence`.
        """
        n_seq = lstm_states[0].shape[1]
        starts = episode_starts.reshape(n_seq, -1)
        if starts.shape[1] > 1 and bool(starts[:, 1:].any()):
            return RecurrentMultiInputActorCriticPolicy._process_sequence(
                features, lstm_states, episode_starts, lstm)
        keep = (1.0 - starts[:, 0]).view(1, n_seq, 1)
        sequence = features.reshape(n_seq, -1, lstm.input_size).swapaxes(0, 1)  # (T, n_seq, F)
        output, states = lstm(sequence, (keep * lstm_states[0], keep * lstm_states[1]))
        return torch.flatten(output.transpose(0, 1), start_dim=0, end_dim=1), states
