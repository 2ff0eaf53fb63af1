"""The schematic render agrees with AI2-THOR's recorded visibility on real kitchens."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import sb3_essgg  # noqa: F401
from sb3_essgg.scenes import load_scene
from sb3_essgg.scenes.drawing.render import CameraConfig, render_view

CAMERA = CameraConfig(width=112, height=112)


def _appears(scene, pose: int, obj: int, base: np.ndarray, lo, hi) -> bool:
    """Does removing the object change the image, i.e. is some pixel of it drawn?"""
    keep = np.ones(scene.n_objects, dtype=bool)
    keep[obj] = False
    x, z, h = scene.pose(pose)
    img, _ = render_view(lo[keep], hi[keep], scene.object_types[keep], x, z, h, CAMERA)
    return bool(np.any(img != base))


@pytest.mark.slow
def test_recorded_visible_objects_appear_in_render():
    rng = np.random.default_rng(0)
    pairs = shown = 0
    pose_fractions = []
    for name in ("FloorPlan1", "FloorPlan4", "FloorPlan14"):
        s = load_scene(name)
        lo, hi = s.aabb_min, s.aabb_max
        poses = [p for p in rng.permutation(s.n_poses) if len(s.visible(p)[0])][:15]
        for p in poses:
            x, z, h = s.pose(p)
            base, _ = render_view(lo, hi, s.object_types, x, z, h, CAMERA)
            hits = [_appears(s, p, int(o), base, lo, hi) for o in s.visible(p)[0]]
            pairs, shown = pairs + len(hits), shown + sum(hits)
            pose_fractions.append(np.mean(hits))
    # Measured: 0.79 of (pose, visible object) pairs over all 13 kitchens (40 poses each).
    # Misses are mostly contents of hollow receptacles (shelves, side tables, sinks) whose
    # solid AABB encloses them, and thin objects below one pixel.
    assert shown / pairs >= 0.7, shown / pairs
    assert np.mean(np.array(pose_fractions) >= 0.5) >= 0.8


def test_image_changes_when_agent_moves_and_turns():
    env = gym.make("ESSGG-v0", scenes="FloorPlan1", image_size=64, observe_rgb=True,
                   render_mode="rgb_array")
    obs, _ = env.reset(options={"pose": (-1.0, 1.0, 180)})
    frame = env.render()
    assert frame.shape == (64, 64, 3) and frame.dtype == np.uint8
    np.testing.assert_array_equal(frame.transpose(2, 0, 1), obs["rgb"])
    moved, *_ = env.step(np.array([1, 0]))
    turned, *_ = env.step(np.array([0, 2]))
    assert np.mean(moved["rgb"] != obs["rgb"]) > 0.05
    assert np.mean(turned["rgb"] != moved["rgb"]) > 0.05
    env.reset(options={"pose": (-1.0, 1.0, 180)})
    again = env.render()
    np.testing.assert_array_equal(again, frame)  # deterministic per pose
