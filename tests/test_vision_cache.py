"""Cached frozen vision: features equal the backbone on the render, disk cache keyed (by the
scene's content, render settings and weights) and atomic."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3.common.preprocessing import preprocess_obs

import sb3_essgg  # noqa: F401
from sb3_essgg.features import ESSGGExtractor
from sb3_essgg.features.extractor import imagenet_normalize
from sb3_essgg.features.vision_cache import CachedVisionWrapper, VisionFeatureCache
from sb3_essgg.scenes import load_scene
from sb3_essgg.scenes.drawing.render import CameraConfig, render_view
from sb3_essgg.scenes.scene import read_scene_file, save_scene

pytestmark = pytest.mark.filterwarnings("ignore:ResNet18 ImageNet weights")


def _env(tmp_path, size=32):
    base = gym.make("ESSGG-v0", scenes="FloorPlan4", observe_rgb=False, image_size=size)
    return CachedVisionWrapper(base, cache_dir=str(tmp_path), batch_size=128)


def test_features_are_the_frozen_backbone_of_the_render(tmp_path):
    env = _env(tmp_path)
    obs, _ = env.reset(seed=0)
    assert "rgb" not in obs and obs["rgb_features"].shape == (512,)
    assert env.observation_space.contains(obs)
    base = env.unwrapped
    scene, pose = base.scene, base.pose_index
    lo, hi = scene.aabb_min, scene.aabb_max
    img, _ = render_view(lo, hi, scene.object_types, *scene.pose(pose), base.camera)
    x = torch.from_numpy(img).permute(2, 0, 1)[None].float() / 255
    with torch.no_grad():
        expected = env.cache._model()(imagenet_normalize(x))[0].numpy()
    np.testing.assert_allclose(obs["rgb_features"], expected, atol=1e-4)
    obs2, *_ = env.step(np.array([0, 2]))
    assert not np.allclose(obs2["rgb_features"], obs["rgb_features"])


def test_disk_cache_is_reused_and_keyed_by_render_settings(tmp_path, monkeypatch):
    from sb3_essgg.features import vision_cache

    monkeypatch.setattr(vision_cache, "_MEMORY", {})  # forget what earlier tests computed
    _env(tmp_path)
    files = list(tmp_path.rglob("FloorPlan4.npz"))
    assert len(files) == 1 and not list(tmp_path.rglob("*.tmp"))
    monkeypatch.setattr(vision_cache, "_MEMORY", {})
    monkeypatch.setattr(VisionFeatureCache, "_compute",
                        lambda self, scene, label="": pytest.fail("recomputed from scratch"))
    env = _env(tmp_path)
    np.testing.assert_array_equal(env._features["FloorPlan4"], np.load(files[0])["features"])
    cam = env.unwrapped.camera
    other = gym.make("ESSGG-v0", scenes="FloorPlan4", observe_rgb=False,
                     image_size=48).unwrapped.camera
    scene = load_scene("FloorPlan4")
    assert VisionFeatureCache(cam).key(scene) != VisionFeatureCache(other).key(scene)
    assert VisionFeatureCache(cam, seed=1).key(scene) != VisionFeatureCache(cam).key(scene)


def test_extractor_uses_cached_features(tmp_path):
    env = _env(tmp_path)
    obs, _ = env.reset(seed=1)
    ext = ESSGGExtractor(env.observation_space, vision="cached")
    assert ext.features_dim == 1568 and not hasattr(ext, "backbone")
    batch = preprocess_obs({k: torch.as_tensor(np.asarray(v))[None] for k, v in obs.items()},
                           env.observation_space)
    assert ext(batch).shape == (1, 1568)
    with pytest.raises(ValueError, match="CachedVisionWrapper"):
        ESSGGExtractor(env.unwrapped.observation_space, vision="cached")


def test_a_build_is_announced_with_its_cost_and_weights_and_a_cached_one_is_not(tmp_path,
                                                                                 monkeypatch):
    from sb3_essgg.features import vision_cache

    monkeypatch.setattr(vision_cache, "_MEMORY", {})
    with pytest.warns(UserWarning, match=r"building the frozen ResNet18 feature cache of 1 "
                                         r"kitchen\(s\), [\d,]+ poses, once: about \d+ min .*"
                                         r"RANDOMLY INITIALISED weights .*vision_weights=PATH"):
        env = _env(tmp_path)
    other = load_scene("FloorPlan5")  # FloorPlan4 is on disk now: only FloorPlan5 counts
    with pytest.warns(UserWarning, match="cache of 1 kitchen"):
        assert f"{other.n_poses:,} poses" in env.cache.announce([load_scene("FloorPlan4"),
                                                                 other])
    assert [s.name for s in env.cache.missing([load_scene("FloorPlan4"),
                                               load_scene("FloorPlan5")])] == ["FloorPlan5"]
    monkeypatch.setattr(vision_cache, "_MEMORY", {})  # on disk now: nothing to announce
    assert env.cache.announce([load_scene("FloorPlan4")]) is None


def test_a_scene_changed_in_memory_or_on_disk_is_built_anew_not_served_stale(tmp_path,
                                                                             monkeypatch):
    from sb3_essgg.features import vision_cache

    cache = VisionFeatureCache(CameraConfig(width=32, height=32), cache_dir=tmp_path)
    scene = load_scene("FloorPlan4")
    centers = scene.aabb_center.copy()
    centers[len(centers) // 2, 0] += 1e-6  # below what a printed summary of the array shows
    changed = dataclasses.replace(scene, aabb_center=centers, source=None)
    assert cache.key(changed) != cache.key(dataclasses.replace(scene, source=None))
    values = scene.vis_values * 0.5  # not rendered: the same features
    assert cache.key(dataclasses.replace(scene, vis_values=values)) == cache.key(scene)
    path = tmp_path / "FloorPlan4.scene.npz"
    save_scene(scene, path)
    read = read_scene_file(path)
    key = cache.key(read)
    save_scene(changed, path)  # the file replaced after the scene was read
    assert cache.key(read) == key != cache.key(read_scene_file(path))
    built = []

    def compute(self, s, label=""):
        built.append(s)
        return np.full((s.n_poses, 512), len(built), np.float32)

    monkeypatch.setattr(vision_cache, "_MEMORY", {})
    monkeypatch.setattr(VisionFeatureCache, "_compute", compute)
    first = cache.features(read)
    assert not np.array_equal(cache.features(read_scene_file(path)), first)
    assert built == [read, built[1]] and built[1].fingerprint == changed.fingerprint
