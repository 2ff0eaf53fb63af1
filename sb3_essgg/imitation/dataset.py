"""Expert demonstrations (:mod:`sb3_essgg.expert.generate`) as padded sequence batches.

One dataset item is one trajectory: its observations ``(T, …)`` per key and its labels ``(T,)``
= the expert's flat action ``move * 3 + rotate`` on that observation (``obs[t]`` is what the
expert acted on at step t). :class:`PadCollate` pads a batch to the longest trajectory, keeps
the lengths and a mask, and applies SB3's own ``preprocess_obs`` with the env's observation
space, so the extractor sees exactly what it sees inside an SB3 policy (Boxes as float,
``last_action`` one-hot, ``rgb`` / 255).

Only the keys the extractor reads are kept (:func:`observation_space_for`); for
``vision="cached"`` the per-step ``rgb_features`` are looked up in the frozen ResNet18 cache
(:class:`~sb3_essgg.features.vision_cache.VisionFeatureCache`) from each step's pose, which the
demos store as ``obs/pose`` = (x, z, sin, cos of the heading).
"""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.preprocessing import preprocess_obs
from torch.nn.utils.rnn import pad_sequence
from torch.utils.data import Dataset

from sb3_essgg.envs.essgg_env import ESSGGEnv
from sb3_essgg.envs.motion import N_ACTIONS, encode_action
from sb3_essgg.envs.observation import GRAPH_KEYS
from sb3_essgg.features.extractor import VISION_MODES
from sb3_essgg.features.vision_cache import FEATURE_DIM, VisionFeatureCache
from sb3_essgg.scenes.scene import N_HEADINGS, Scene

#: Label value of padded steps (``torch.nn.functional.cross_entropy``'s default ignore_index).
IGNORE_INDEX = -100
BASE_KEYS = tuple(f"{g}_{k}" for g in ("lssg", "gssg") for k in GRAPH_KEYS) + (
    "last_action", "pose")
VISION_KEYS = {"none": (), "cached": ("rgb_features",), "frozen": ("rgb",),
               "finetune": ("rgb",)}


def flat_actions(actions: np.ndarray) -> np.ndarray:
    """(T, 2) ``(move, rotate)`` → (T,) int64 ``move * 3 + rotate`` (Stop = 0)."""
    return np.array([encode_action(m, r) for m, r in actions], dtype=np.int64)


def demo_env(demo: dict[str, Any]) -> ESSGGEnv:
    """The (unwrapped) env a demo was recorded in, rebuilt from its ``env_kwargs``."""
    return ESSGGEnv(**demo["env_kwargs"])


def _settings(demo: dict[str, Any]) -> str:
    """The demo's env kwargs except its scene list, as a comparable string."""
    return json.dumps({k: v for k, v in demo["env_kwargs"].items() if k != "scenes"},
                      sort_keys=True)


def observation_space_for(demos: list[dict[str, Any]], vision: str) -> spaces.Dict:
    """The env's Dict space restricted to the keys an extractor with ``vision`` reads
    (``rgb_features`` added for ``"cached"``, as :class:`CachedVisionWrapper` does).

    Raises ValueError if the demos come from envs with different observation spaces, or lack
    ``rgb`` for ``vision="finetune"``/``"frozen"``.
    """
    if vision not in VISION_MODES:
        raise ValueError(f"vision={vision!r}: expected one of {VISION_MODES}")
    first = _settings(demos[0])
    for demo in demos[1:]:
        if _settings(demo) != first:  # the space depends on these settings, not the scene
            raise ValueError(f"demo file {demo['path']!r} was recorded with other env settings "
                             f"than {demos[0]['path']!r} ({_settings(demo)} vs {first}); "
                             "regenerate them with the same settings")
    full = demo_env(demos[0]).observation_space
    if vision in ("finetune", "frozen") and "rgb" not in full.spaces:
        raise ValueError(f"vision={vision!r} needs rgb images in the demos: generate them with "
                         "python -m sb3_essgg.expert.generate --rgb (or use 'cached'/'none')")
    kept = {k: full[k] for k in BASE_KEYS}
    for key in VISION_KEYS[vision]:
        kept[key] = (spaces.Box(-np.inf, np.inf, (FEATURE_DIM,), np.float32)
                     if key == "rgb_features" else full[key])
    return spaces.Dict(kept)


def heading_indices(pose: np.ndarray) -> np.ndarray:
    """(T, 4) ``obs/pose`` rows (x, z, sin, cos) → (T,) heading index 0–3 (0°, 90°, …)."""
    angle = np.arctan2(pose[:, 2].astype(np.float64), pose[:, 3].astype(np.float64))
    return np.rint(angle / (np.pi / 2)).astype(np.int64) % N_HEADINGS


def pose_indices(scene: Scene, pose: np.ndarray) -> np.ndarray:
    """(T, 4) ``obs/pose`` rows of ``scene`` → (T,) pose indices ``p * 4 + k``."""
    return np.array([scene.pose_index(float(x), float(z), 90.0 * k) for (x, z), k in
                     zip(pose[:, :2], heading_indices(pose), strict=True)], dtype=np.int64)


def add_cached_features(demos: list[dict[str, Any]], vision_weights: str | None = None,
                        cache_dir: str | None = None) -> None:
    """Add ``obs["rgb_features"]`` (T, 512) float32 to each demo, in place: the cached frozen
    ResNet18 feature of each step's (scene, pose) (built on first use, see
    :class:`VisionFeatureCache`; same camera as the env the demo was recorded in)."""
    caches: dict[Any, VisionFeatureCache] = {}
    envs: dict[str, ESSGGEnv] = {}
    for demo in demos:
        key = json.dumps(demo["env_kwargs"], sort_keys=True)
        env = envs.get(key) or envs.setdefault(key, demo_env(demo))
        cache = caches.setdefault(env.camera, VisionFeatureCache(env.camera, vision_weights,
                                                                 cache_dir))
        scene = env._by_name[demo["scene"]]
        feats = cache.features(scene)
        demo["obs"]["rgb_features"] = feats[pose_indices(scene, demo["obs"]["pose"])].copy()


class TrajectoryDataset(Dataset):
    """Demos as items ``(obs {key: (T, …) tensor}, labels (T,) long)``, one per trajectory,
    restricted to the keys of ``observation_space``."""

    def __init__(self, demos: list[dict[str, Any]], observation_space: spaces.Dict) -> None:
        self.observation_space = observation_space
        keys = list(observation_space.spaces)
        self.names = [str(d["path"]) for d in demos]
        self.obs: list[dict[str, torch.Tensor]] = []
        self.labels: list[torch.Tensor] = []
        for demo in demos:
            missing = [k for k in keys if k not in demo["obs"]]
            if missing:
                raise ValueError(f"demo file {demo['path']!r} lacks observations {missing}")
            self.obs.append({k: torch.from_numpy(np.ascontiguousarray(demo["obs"][k]))
                             for k in keys})
            self.labels.append(torch.from_numpy(flat_actions(demo["actions"])))

    def __len__(self) -> int:
        return len(self.labels)

    def __getitem__(self, i: int) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
        return self.obs[i], self.labels[i]

    def subset_labels(self, indices: list[int]) -> torch.Tensor:
        """(Σ T,) labels of the trajectories ``indices``."""
        return torch.cat([self.labels[i] for i in indices])


@dataclass
class SequenceBatch:
    """A padded batch. ``obs``: {key: (B, T, …)} preprocessed (float); ``labels``: (B, T) long,
    :data:`IGNORE_INDEX` at padding; ``lengths``: (B,) long; ``mask``: (B, T) bool, True on
    valid steps (``mask[b, t] = t < lengths[b]``)."""

    obs: dict[str, torch.Tensor]
    labels: torch.Tensor
    lengths: torch.Tensor
    mask: torch.Tensor

    def to(self, device: torch.device | str) -> SequenceBatch:
        return SequenceBatch({k: v.to(device) for k, v in self.obs.items()},
                             self.labels.to(device), self.lengths, self.mask.to(device))


class PadCollate:
    """``collate_fn``: pad trajectories to the longest one (zeros; labels
    :data:`IGNORE_INDEX`) and preprocess them the way SB3 does for ``observation_space``."""

    def __init__(self, observation_space: spaces.Dict, normalize_images: bool = True) -> None:
        self.observation_space = observation_space
        self.normalize_images = normalize_images

    def __call__(self, items: list[tuple[dict[str, torch.Tensor], torch.Tensor]]
                 ) -> SequenceBatch:
        lengths = torch.tensor([len(labels) for _, labels in items], dtype=torch.long)
        raw = {k: pad_sequence([obs[k] for obs, _ in items], batch_first=True)
               for k in items[0][0]}
        labels = pad_sequence([lab for _, lab in items], batch_first=True,
                              padding_value=IGNORE_INDEX)
        mask = torch.arange(labels.shape[1])[None, :] < lengths[:, None]
        # SB3's own preprocessing: element-wise, so (B, T, …) works like its (B, …).
        obs = preprocess_obs(raw, self.observation_space, self.normalize_images)
        return SequenceBatch(obs, labels, lengths, mask)


def split_by_trajectory(n: int, val_fraction: float = 0.15, seed: int = 0
                        ) -> tuple[list[int], list[int]]:
    """Shuffle ``n`` trajectory indices with ``seed``; the last ``round(val_fraction · n)``
    (at least 1 when ``n ≥ 2`` and ``val_fraction > 0``) validate, so a trajectory is wholly
    in one split. Returns sorted (train, val)."""
    if n < 2:
        raise ValueError(f"need at least 2 trajectories to split, got {n}")
    n_val = round(val_fraction * n)
    n_val = min(n - 1, max(1 if val_fraction > 0 else 0, n_val))
    order = np.random.default_rng(seed).permutation(n).tolist()
    return sorted(order[:n - n_val]), sorted(order[n - n_val:])


def class_weights(labels: torch.Tensor, n_classes: int = N_ACTIONS) -> torch.Tensor:
    """(n_classes,) float weights ∝ 1 / frequency of each class in ``labels`` (N,), scaled so
    the mean weight per training sample is 1; classes absent from ``labels`` get 0 (they
    carry no training signal, and 1/0 has no value)."""
    counts = torch.bincount(labels, minlength=n_classes).double()
    present = counts > 0
    weights = torch.zeros(n_classes, dtype=torch.float64)
    weights[present] = labels.numel() / (present.sum() * counts[present])
    return weights.float()


def label_counts(labels: torch.Tensor) -> dict[int, int]:
    """{flat action: count}, for the report."""
    return dict(sorted(Counter(labels.tolist()).items()))
