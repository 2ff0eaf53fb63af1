"""Cached frozen vision: ResNet18 features computed once per pose, on disk, as an observation.

Poses are finite (8,096 over the 13 kitchens) and renders are deterministic, so with a frozen
backbone the 512-d ResNet18 feature of every (scene, pose) can be computed once and looked up
while stepping. :class:`CachedVisionWrapper` adds it as ``rgb_features`` (float32 (512,)) and
drops ``rgb``; :class:`~sb3_essgg.features.ESSGGExtractor` with ``vision="cached"`` then applies
only its trainable projection.

Files: ``<cache_dir>/<key>/<scene>.npz`` (:data:`CACHE_SCHEMA`: ``features`` float32
(n_poses, 512), their SHA-256, the key and the scene name), written atomically. The key hashes
what is rendered of the scene (:func:`rendered_digest`: its boxes, types and poses, whatever
file they came from, so a scene file replaced after it was read cannot file its old features
under its new content), the render settings (:class:`CameraConfig`) and the weights (the
weights file's SHA-256, or the seed of the random initialisation), so changing any of them
builds anew. A file that does not verify on load
(empty, truncated, random bytes, NaN rows, rows changed or shifted so the checksum fails,
another shape, key or scene) is rebuilt, with a warning naming the file and the reason: the
features are derived data, so rebuilding loses nothing but time.
Default ``cache_dir``: ``$ESSGG_CACHE_DIR`` or ``~/.cache/sb3_essgg/vision``.
"""

from __future__ import annotations

import hashlib
import os
import warnings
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
from sb3_essgg.io import NpzSchema, atomic_savez
from sb3_essgg.scenes.drawing.render import CameraConfig, render_view
from sb3_essgg.scenes.scene import Scene

FEATURE_DIM = 512
#: The cache file format; ``features`` must be finite and match ``sha256``.
CACHE_SCHEMA = NpzSchema("vision cache file", 1, {"features": ("f", 2), "sha256": ("U", 0),
                                                  "key": ("U", 0), "scene": ("U", 0)},
                         finite=("features",))
_MEMORY: dict[tuple[str, str], np.ndarray] = {}  # (key, scene) -> features, per process
#: Render + ResNet18 forward per pose on a CPU, for the announcement of a build: the ten training
#: kitchens (6,116 poses) took 15.5 min on the project's 2-core CPU VM.
SECONDS_PER_POSE = 0.15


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
        cache_dir: where ``.npz`` files live. batch_size: images per ResNet forward.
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
        """Hash of (what is rendered of the scene, render settings, weights):
        :func:`rendered_digest`, not the file the scene was read from (which may have changed
        since) nor a summary of its arrays."""
        text = f"{rendered_digest(scene)}|{self.camera!r}|{self._weights_tag}|resnet18-avgpool"
        return hashlib.sha256(text.encode()).hexdigest()[:20]

    def _model(self) -> torch.nn.Module:
        if self._backbone is None:
            with torch.random.fork_rng():
                torch.manual_seed(self.seed)  # reproducible random init when no weights
                self._backbone = resnet18_backbone(self.weights).eval()
        return self._backbone

    @torch.no_grad()
    def _compute(self, scene: Scene, label: str = "") -> np.ndarray:
        lo, hi = scene.aabb_min, scene.aabb_max
        out = np.empty((scene.n_poses, FEATURE_DIM), dtype=np.float32)
        model = self._model()
        for start in tqdm(range(0, scene.n_poses, self.batch_size), unit="batch",
                          desc=f"ResNet18 features {label}{scene.name}"):
            poses = range(start, min(start + self.batch_size, scene.n_poses))
            imgs = np.stack([render_view(lo, hi, scene.object_types, *scene.pose(p),
                                         self.camera)[0] for p in poses])
            x = torch.from_numpy(imgs).permute(0, 3, 1, 2).float() / 255.0
            out[start:start + len(poses)] = model(imagenet_normalize(x)).numpy()
        return out

    def missing(self, scenes: list[Scene]) -> list[Scene]:
        """The scenes whose features are neither in memory nor on disk (to be built)."""
        return [s for s in scenes if (self.key(s), s.name) not in _MEMORY
                and not (self.cache_dir / self.key(s) / f"{s.name}.npz").exists()]

    def announce(self, scenes: list[Scene]) -> str | None:
        """Warn before a build what it costs and with which weights; the message, or None
        when every scene is cached already."""
        todo = self.missing(scenes)
        if not todo:
            return None
        poses = sum(s.n_poses for s in todo)
        weights = (f"ImageNet weights {self.weights}" if self.weights else
                   "RANDOMLY INITIALISED weights (no ImageNet file found: pass "
                   "vision_weights=PATH to resnet18-f37072fd.pth, or put it in the torch hub "
                   "cache's checkpoints/)")
        message = (f"building the frozen ResNet18 feature cache of {len(todo)} kitchen(s), "
                   f"{poses:,} poses, once: about {poses * SECONDS_PER_POSE / 60:.0f} min on a "
                   f"2-core CPU, with {weights}; stored in {self.cache_dir}")
        warnings.warn(message, stacklevel=3)
        return message

    def features(self, scene: Scene, label: str = "") -> np.ndarray:
        """(n_poses, 512) float32, read-only; computed and saved if not on disk (or if the file
        on disk does not verify: then with a warning naming it and why). ``label`` prefixes
        the progress bar, e.g. ``"kitchen 3/10 "``."""
        key = self.key(scene)
        cached = _MEMORY.get((key, scene.name))
        if cached is not None:
            return cached
        path = self.cache_dir / key / f"{scene.name}.npz"
        feats = None
        if path.exists():
            try:
                feats = self._load_verified(path, key, scene)
            except ValueError as exc:
                warnings.warn(f"{exc}; rebuilding it", stacklevel=2)
        if feats is None:
            feats = self._compute(scene, label)
            atomic_savez(path, {"features": feats, "sha256": np.array(_array_digest(feats)),
                                "key": np.array(key), "scene": np.array(scene.name),
                                "format_version": np.array(CACHE_SCHEMA.version)},
                         compressed=False)
        feats.setflags(write=False)
        _MEMORY[(key, scene.name)] = feats
        return feats

    @staticmethod
    def _load_verified(path: Path, key: str, scene: Scene) -> np.ndarray:
        """The features of a cache file after checking its format, finiteness, shape, key,
        scene and checksum; ValueError naming the file and what failed otherwise."""
        arrays = CACHE_SCHEMA.load(path)
        feats, where = arrays["features"], f"vision cache file {str(path)!r}"
        expected = (scene.n_poses, FEATURE_DIM)
        if feats.shape != expected or feats.dtype != np.float32:
            raise ValueError(f"{where}: field 'features' has shape {feats.shape} and dtype "
                             f"{feats.dtype}, expected {expected} float32")
        for field, want in (("key", key), ("scene", scene.name)):
            if str(arrays[field]) != want:
                raise ValueError(f"{where}: field {field!r} is {str(arrays[field])!r}, "
                                 f"expected {want!r}")
        if _array_digest(feats) != str(arrays["sha256"]):
            raise ValueError(f"{where}: field 'features' does not match its SHA-256 checksum "
                             "(rows changed, shifted or damaged)")
        return feats


def rendered_digest(scene: Scene) -> str:
    """SHA-256 of every input of the scene's renders: the object boxes and types and the
    poses (position and heading of each), exactly; the visibility table and relations, which
    no render shows, are left out (a scene under other visibility parameters shares its
    features)."""
    poses = np.array([scene.pose(p) for p in range(scene.n_poses)], dtype=np.float64)
    return hashlib.sha256(b"".join(_array_digest(a).encode() for a in (
        scene.aabb_min, scene.aabb_max, np.asarray(scene.object_types), poses))).hexdigest()


def _array_digest(a: np.ndarray) -> str:
    """SHA-256 of an array's bytes (C order)."""
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()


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
        n = len(base.scenes)
        self.cache.announce(list(base.scenes))
        self._features = {s.name: self.cache.features(s, f"kitchen {i}/{n} ")
                          for i, s in enumerate(base.scenes, 1)}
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
