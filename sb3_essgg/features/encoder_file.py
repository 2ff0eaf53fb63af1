"""The ``encoder.pt`` file: a trained :class:`~sb3_essgg.features.ESSGGExtractor` handed from
imitation pretraining (:mod:`sb3_essgg.imitation.pretrain`) to RL.

Format {"format": 1, "state_dict", "extractor_kwargs" (the architecture kwargs),
"observation_keys", "observation_shapes", **extra}, tensors on the CPU, written atomically.
``ESSGGExtractor(..., pretrained_encoder=PATH)`` loads it through
:func:`load_pretrained_encoder` (strict; errors name the file and every mismatch).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import torch
from gymnasium import spaces
from torch import nn

from sb3_essgg.io import atomic_torch_save

ENCODER_FORMAT = 1
#: Extractor kwargs that fix the shape (or meaning) of its weights; must match on load.
ARCH_KWARGS = ("vision", "vision_dim", "action_dim", "graph_hidden", "graph_heads",
               "graph_layers", "node_frame")
#: Also what a file written before a kwarg existed is read as having.
_DEFAULTS = {"vision": "finetune", "vision_dim": 512, "action_dim": 32, "graph_hidden": 256,
             "graph_heads": 4, "graph_layers": 2, "node_frame": "world"}


def arch_kwargs(extractor_kwargs: dict[str, Any]) -> dict[str, Any]:
    """The :data:`ARCH_KWARGS` of a kwargs dict, defaults filled in."""
    return {k: extractor_kwargs.get(k, _DEFAULTS[k]) for k in ARCH_KWARGS}


def _space_shape(space: spaces.Space) -> list[int]:
    """Shape recorded per observation key (Discrete: [n])."""
    if isinstance(space, spaces.Discrete):
        return [int(space.n)]
    return [int(d) for d in space.shape]


def save_encoder(path: str | os.PathLike, extractor: nn.Module,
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


def load_pretrained_encoder(extractor: nn.Module, path: str | os.PathLike,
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
    saved = arch_kwargs(saved)
    problems += [f"kwarg {k}: file {saved[k]!r} vs extractor {wanted[k]!r}"
                 for k in ARCH_KWARGS if saved[k] != wanted[k]]
    obs_space = extractor._observation_space  # SB3's BaseFeaturesExtractor keeps the space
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
