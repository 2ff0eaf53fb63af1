"""``ImitationAgent`` (thesis 6.4.2) and the ``encoder.pt`` file it hands to RL.

The agent is :class:`~sb3_essgg.features.ESSGGExtractor` per step, a 2-layer LSTM over the
episode and an MLP head over the 15 flat actions ``move * 3 + rotate``. Only the extractor
survives pretraining: :func:`save_encoder` writes its ``state_dict`` with the kwargs and the
observation keys it was trained on, and ``ESSGGExtractor(..., pretrained_encoder=PATH)`` loads it
through :func:`load_pretrained_encoder` (strict; errors name the file and every mismatch).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import torch
from gymnasium import spaces
from torch import nn
from torch.nn.utils.rnn import pack_padded_sequence, pad_packed_sequence

from sb3_essgg.envs.essgg_env import N_ACTIONS
from sb3_essgg.features.extractor import ESSGGExtractor
from sb3_essgg.io import atomic_torch_save

ENCODER_FORMAT = 1
#: Extractor kwargs that fix the shape (or meaning) of its weights; must match on load.
ARCH_KWARGS = ("vision", "vision_dim", "action_dim", "graph_hidden", "graph_heads",
               "graph_layers")
_DEFAULTS = {"vision": "finetune", "vision_dim": 512, "action_dim": 32, "graph_hidden": 256,
             "graph_heads": 4, "graph_layers": 2}


def arch_kwargs(extractor_kwargs: dict[str, Any]) -> dict[str, Any]:
    """The :data:`ARCH_KWARGS` of a kwargs dict, defaults filled in."""
    return {k: extractor_kwargs.get(k, _DEFAULTS[k]) for k in ARCH_KWARGS}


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


# -- encoder.pt -------------------------------------------------------------------------------
def _space_shape(space: spaces.Space) -> list[int]:
    """Shape recorded per observation key (Discrete: [n])."""
    if isinstance(space, spaces.Discrete):
        return [int(space.n)]
    return [int(d) for d in space.shape]


def save_encoder(path: str | os.PathLike, extractor: ESSGGExtractor,
                 extractor_kwargs: dict[str, Any], observation_space: spaces.Dict,
                 extra: dict[str, Any] | None = None) -> Path:
    """Write ``encoder.pt`` atomically: ``{"format", "state_dict", "extractor_kwargs",
    "observation_keys", "observation_shapes", **extra}`` (tensors on the CPU)."""
    path = Path(path)
    payload = {
        "format": ENCODER_FORMAT,
        "state_dict": {k: v.detach().cpu().clone() for k, v in extractor.state_dict().items()},
        "extractor_kwargs": arch_kwargs(extractor_kwargs),
        "observation_keys": sorted(observation_space.spaces),
        "observation_shapes": {k: _space_shape(s) for k, s in observation_space.spaces.items()},
        **(extra or {}),
    }
    atomic_torch_save(payload, path)
    return path


def read_encoder(path: str | os.PathLike) -> dict[str, Any]:
    """Load and check the structure of an ``encoder.pt``; errors name the file."""
    where = f"pretrained_encoder {str(path)!r}"
    if not os.path.isfile(path):
        raise FileNotFoundError(f"{where} does not exist (write it with python -m "
                                "sb3_essgg.imitation.pretrain)")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for truncated / foreign files
        raise ValueError(f"{where} is not a readable torch file ({type(exc).__name__}: {exc})"
                         ) from exc
    missing = [k for k in ("format", "state_dict", "extractor_kwargs", "observation_shapes")
               if not isinstance(payload, dict) or k not in payload]
    if missing:
        raise ValueError(f"{where} is not an encoder.pt of sb3_essgg.imitation.pretrain "
                         f"(missing {missing})")
    if payload["format"] != ENCODER_FORMAT:
        raise ValueError(f"{where} has format {payload['format']}, expected {ENCODER_FORMAT}")
    return payload


def load_pretrained_encoder(extractor: ESSGGExtractor, path: str | os.PathLike,
                            extractor_kwargs: dict[str, Any]) -> None:
    """Copy the weights of ``encoder.pt`` into ``extractor`` (in place, strict).

    Raises ValueError naming ``path`` and every mismatch: architecture kwargs, observation keys
    the encoder was trained on that are missing or differently shaped in ``extractor``'s space,
    and state-dict keys missing / unexpected / of another shape.
    """
    payload = read_encoder(path)
    where = f"pretrained_encoder {str(path)!r}"
    problems = []
    saved, wanted = payload["extractor_kwargs"], arch_kwargs(extractor_kwargs)
    problems += [f"kwarg {k}: file {saved.get(k)!r} vs extractor {wanted[k]!r}"
                 for k in ARCH_KWARGS if saved.get(k) != wanted[k]]
    obs_space = extractor._observation_space
    for key, shape in payload["observation_shapes"].items():
        if key not in obs_space.spaces:
            problems.append(f"observation {key!r} {shape}: missing from the env's space")
        elif _space_shape(obs_space[key]) != list(shape):
            problems.append(f"observation {key!r}: file {list(shape)} vs env "
                            f"{_space_shape(obs_space[key])}")
    own, state = extractor.state_dict(), payload["state_dict"]
    problems += [f"weight {k}: missing from the file" for k in own if k not in state]
    problems += [f"weight {k}: not in the extractor" for k in state if k not in own]
    problems += [f"weight {k}: file {tuple(state[k].shape)} vs extractor {tuple(v.shape)}"
                 for k, v in own.items() if k in state and state[k].shape != v.shape]
    if problems:
        raise ValueError(f"{where} does not match this ESSGGExtractor:\n  "
                         + "\n  ".join(problems))
    extractor.load_state_dict(state, strict=True)
