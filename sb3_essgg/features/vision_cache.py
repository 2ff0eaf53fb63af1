"""Cached frozen vision: ResNet18 features computed once per pose, on disk, as an observation.

Poses are finite (8,096 over the 13 kitchens) and renders are deterministic, so with a frozen
backbone the 512-d ResNet18 feature of every (scene, pose) can be computed once and looked up
while stepping. :class:`CachedVisionWrapper` adds it as ``rgb_features`` (float32 (512,)) and
drops ``rgb``; :class:`~sb3_essgg.features.ESSGGExtractor` with ``vision="cached"`` then applies
only its trainable projection.

Files: ``<cache_dir>/<key>/<scene>.npy`` (float32 (n_poses, 512)), written atomically. The key
hashes the scene file, the render settings (:class:`CameraConfig`) and the weights (the weights
file's SHA-256, or the seed of the random initialisation), so changing any of them builds anew.
Default ``cache_dir``: ``$ESSGG_CACHE_DIR`` or ``~/.cache/sb3_essgg/vision``.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from tqdm import tqdm

from sb3_essgg.features.extractor import (
    imagenet_normalize,
    imagenet_weights_file,
    resnet18_backbone,
)
from sb3_essgg.io import atomic_open
from sb3_essgg.scenes.drawing.render import CameraConfig, render_view
from sb3_essgg.scenes.scene import Scene

FEATURE_DIM = 512
_MEMORY: dict[tuple[str, str], np.ndarray] = {}  # (key, scene) -> features, per process


def default_cache_dir() -> Path:
    return Path(os.environ.get("ESSGG_CACHE_DIR", Path.home() / ".cache" / "sb3_essgg" / "vision"))


def _file_digest(path: str | os.PathLike) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


class VisionFeatureCache:
    """Per-pose frozen ResNet18 features of scenes, built on first use.

    Args:
        camera: render settings (must equal the env's).
        vision_weights: ResNet18 ImageNet state-dict file; default: torchvision's file in the
            torch cache if present, else a seeded random initialisation (with a warning).
        cache_dir: where ``.npy`` files live. batch_size: images per ResNet forward.
        seed: seed of the random initialisation when no weights are found.
    """

    def __init__(self, camera: CameraConfig, vision_weights: str | None = None,
                 cache_dir: str | os.PathLike | None = None, batch_size: int = 64,
                 seed: int = 0) -> None:
        self.camera, self.batch_size, self.seed = camera, int(batch_size), int(seed)
        self.cache_dir = Path(cache_dir) if cache_dir else default_cache_dir()
        # Resolved (and warned about when missing) before any build starts.
        self.weights = imagenet_weights_file(vision_weights)
        self._weights_tag = (f"sha256:{_file_digest(self.weights)}" if self.weights
                             else f"random-init:{self.seed}")
        self._backbone: torch.nn.Module | None = None

    def key(self, scene: Scene) -> str:
        """Hash of (scene file, render settings, weights)."""
        scene_tag = _file_digest(scene.source) if scene.source else repr(scene.to_arrays())
        text = f"{scene_tag}|{self.camera!r}|{self._weights_tag}|resnet18-avgpool"
        return hashlib.sha256(text.encode()).hexdigest()[:20]

    def _model(self) -> torch.nn.Module:
        if self._backbone is None:
            with torch.random.fork_rng():
                torch.manual_seed(self.seed)  # reproducible random init when no weights
                self._backbone = resnet18_backbone(self.weights).eval()
        return self._backbone

    @torch.no_grad()
    def _compute(self, scene: Scene) -> np.ndarray:
        lo, hi = scene.aabb_min, scene.aabb_max
        out = np.empty((scene.n_poses, FEATURE_DIM), dtype=np.float32)
        model = self._model()
        for start in tqdm(range(0, scene.n_poses, self.batch_size), unit="batch",
                          desc=f"ResNet18 features {scene.name}"):
            poses = range(start, min(start + self.batch_size, scene.n_poses))
            imgs = np.stack([render_view(lo, hi, scene.object_types, *scene.pose(p),
                                         self.camera)[0] for p in poses])
            x = torch.from_numpy(imgs).permute(0, 3, 1, 2).float() / 255.0
            out[start:start + len(poses)] = model(imagenet_normalize(x)).numpy()
        return out

    def features(self, scene: Scene) -> np.ndarray:
        """(n_poses, 512) float32, read-only; computed and saved if not on disk."""
        key = self.key(scene)
        cached = _MEMORY.get((key, scene.name))
        if cached is not None:
            return cached
        path = self.cache_dir / key / f"{scene.name}.npy"
        feats = None
        if path.is_file():
            try:
                feats = np.load(path, allow_pickle=False)
            except (OSError, ValueError) as exc:
                raise ValueError(f"vision cache file {path} is corrupt ({exc}); delete it to "
                                 "rebuild") from exc
            if feats.shape != (scene.n_poses, FEATURE_DIM) or feats.dtype != np.float32:
                raise ValueError(f"vision cache file {path} has shape {feats.shape} / "
                                 f"{feats.dtype}, expected ({scene.n_poses}, {FEATURE_DIM}) "
                                 "float32; delete it to rebuild")
        if feats is None:
            feats = self._compute(scene)
            with atomic_open(path, "wb") as fh:
                np.save(fh, feats)
        feats.setflags(write=False)
        _MEMORY[(key, scene.name)] = feats
        return feats


class CachedVisionWrapper(gym.ObservationWrapper):
    """Adds ``rgb_features`` (float32 (512,), frozen ResNet18 of the current view) to
    ``ESSGG-v0`` observations and removes ``rgb``. Create the env with ``observe_rgb=False`` so
    it does not render every step; features of all the env's scenes are built at construction.
    In rl-zoo hyperparams: ``"env_wrapper": "sb3_essgg.features.vision_cache.CachedVisionWrapper"``.
    """

    def __init__(self, env: gym.Env, vision_weights: str | None = None,
                 cache_dir: str | None = None, batch_size: int = 64) -> None:
        super().__init__(env)
        base = env.unwrapped
        self.cache = VisionFeatureCache(base.camera, vision_weights, cache_dir, batch_size)
        self._features = {s.name: self.cache.features(s) for s in base.scenes}
        obs_spaces = {k: v for k, v in env.observation_space.spaces.items() if k != "rgb"}
        obs_spaces["rgb_features"] = spaces.Box(-np.inf, np.inf, (FEATURE_DIM,), np.float32)
        self.observation_space = spaces.Dict(obs_spaces)

    def observation(self, observation: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        base = self.env.unwrapped
        observation.pop("rgb", None)
        observation["rgb_features"] = self._features[base.scene.name][base.pose_index].copy()
        return observation


def make_cached_vision_env(vision_weights: str | None = None, cache_dir: str | None = None,
                           batch_size: int = 64, **env_kwargs: Any) -> gym.Env:
    """The registered ``ESSGG-CachedVision-v0``: ``ESSGG-v0`` (``observe_rgb=False``) in a
    :class:`CachedVisionWrapper` — the observation layout of the shipped cached-vision configs,
    so ``A2C.load(path, env=gym.make("ESSGG-CachedVision-v0"))`` reads their checkpoints."""
    from sb3_essgg.envs.essgg_env import ESSGGEnv

    return CachedVisionWrapper(ESSGGEnv(**{"observe_rgb": False, **env_kwargs}),
                               vision_weights, cache_dir, batch_size)
