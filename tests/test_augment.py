"""D4 scene augmentation: exact (same episode, same recall), valid scenes, test kitchens refused;
the variant files are keyed by the scene's content and a stale or damaged one is rebuilt."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import sb3_essgg  # noqa: F401
from sb3_essgg.scenes import SPLITS, load_scene, resolve_scenes
from sb3_essgg.scenes.augment import (
    D4,
    symmetric_variant_paths,
    symmetry_tag,
    transform_action,
    transform_heading,
    transform_scene,
    transform_xz,
)
from sb3_essgg.scenes.catalog import augmented_scene_paths
from sb3_essgg.scenes.scene import read_scene_file, save_scene


def _episode(path, pose, actions):
    env = gym.make("ESSGG-v0", scenes=[str(path)], observe_rgb=False)
    _, info = env.reset(options={"pose": pose})
    trace = [(info["node_recall"], info["edge_recall"])]
    for a in actions:
        _, _, term, trunc, info = env.step(a)
        trace.append((info["node_recall"], info["edge_recall"], info["move_success"]))
        if term or trunc:
            break
    return trace, env.unwrapped.state.V.copy()


@pytest.mark.parametrize("mirror,turns", [g for g in D4 if g != (False, 0)])
def test_transformed_episode_is_identical(mirror, turns, tmp_path):
    scene = load_scene("FloorPlan3")
    new_path = save_scene(transform_scene(scene, mirror, turns), tmp_path / "t.scene.npz")
    rng = np.random.default_rng(turns + 4 * mirror)
    actions = np.stack([rng.integers(1, 5, 30), rng.integers(0, 3, 30)], axis=1)
    x, z, h = scene.pose(int(rng.integers(scene.n_poses)))
    nx, nz = transform_xz(np.float64(x), np.float64(z), mirror, turns)
    nh = 90 * transform_heading(h // 90, mirror, turns)
    a, va = _episode(scene.source, (x, z, h), actions)
    b, vb = _episode(new_path, (float(nx), float(nz), nh), transform_action(actions, mirror))
    assert a == b and np.array_equal(va, vb)
    assert a[-1][0] > a[0][0]  # the walk saw something new: the comparison is not vacuous


def test_geometry_and_visibility_tables():
    scene = load_scene("FloorPlan4")
    new = transform_scene(scene, True, 1)  # mirror then one quarter turn: (x, z) → (z, x)
    assert new.name == "FloorPlan4@m1r1"
    np.testing.assert_allclose(new.grid_xz, scene.grid_xz[:, ::-1])
    np.testing.assert_allclose(new.positions[:, [0, 2]], scene.positions[:, [2, 0]])
    np.testing.assert_allclose(new.aabb_size, scene.aabb_size[:, [2, 1, 0]])
    # Pose (p, heading 0: +z) of the original is (p, heading 90: +x) of the new scene.
    for p in (0, 7, scene.n_positions - 1):
        o, vo = scene.visible(4 * p)
        n, vn = new.visible(4 * p + 1)
        assert np.array_equal(o, n) and np.array_equal(vo, vn)
    assert transform_scene(scene, False, 0) is scene


def test_mirror_swaps_left_and_right():
    a = np.array([[3, 1], [4, 2], [1, 0], [0, 0]])
    assert transform_action(a, True).tolist() == [[4, 2], [3, 1], [1, 0], [0, 0]]
    assert transform_action(a, False).tolist() == a.tolist()


def test_paths_written_once_and_loadable(tmp_path):
    paths = augmented_scene_paths("FloorPlan11", out_dir=tmp_path)
    assert len(paths) == 8 and len({load_scene(p).name for p in paths}) == 8
    mtimes = [tmp_path.joinpath(p).stat().st_mtime_ns for p in paths[1:]]
    assert augmented_scene_paths("FloorPlan11", out_dir=tmp_path) == paths
    assert [tmp_path.joinpath(p).stat().st_mtime_ns for p in paths[1:]] == mtimes
    env = gym.make("ESSGG-v0", scenes=paths, observe_rgb=False)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="test kitchens"):
        augmented_scene_paths("test", out_dir=tmp_path)


def test_symmetric_test_split_is_an_evaluation_split_of_24_layouts(tmp_path, monkeypatch):
    monkeypatch.setenv("ESSGG_CACHE_DIR", str(tmp_path))
    scenes = resolve_scenes("test-d4")
    names = [s.name for s in scenes]
    tags = [symmetry_tag(m, r) for m, r in D4 if (m, r) != (False, 0)]
    assert names == [n for k in SPLITS["test"] for n in [k] + [f"{k}@{t}" for t in tags]]
    assert scenes[0] is load_scene("FloorPlan13")  # the originals are the shipped files
    # each layout is its kitchen transformed: same objects and relations, same reachable count
    for scene in scenes:
        base = load_scene(scene.name.split("@")[0])
        assert scene.n_positions == base.n_positions and len(scene.edges) == len(base.edges)
        assert sorted(scene.vis_values.tolist()) == sorted(base.vis_values.tolist())
    env = gym.make("ESSGG-v0", scenes="test-d4", observe_rgb=False)
    assert [s.name for s in env.unwrapped.scenes] == names
    with pytest.raises(ValueError, match="test kitchens"):  # still never for training
        augmented_scene_paths("test")


def test_a_stale_or_damaged_variant_file_is_rebuilt_with_a_warning(tmp_path):
    scene = load_scene("FloorPlan11")
    paths = symmetric_variant_paths([scene], tmp_path)
    first = Path(paths[1])
    want = first.read_bytes()
    save_scene(transform_scene(scene, True, 2), first)  # a valid scene, but another layout
    with pytest.warns(UserWarning, match=rf"augmented scene file '{first}' is not the "
                                         r"FloorPlan11@\w+ transform of its source scene "
                                         r"\(stale.*rebuilding it"):
        assert symmetric_variant_paths([scene], tmp_path) == paths
    assert read_scene_file(first).fingerprint == transform_scene(scene, *D4[1]).fingerprint
    first.write_bytes(want[:100])  # torn
    with pytest.warns(UserWarning, match=rf"'{first}' is unreadable .*rebuilding it"):
        symmetric_variant_paths([scene], tmp_path)
    assert read_scene_file(first).fingerprint == transform_scene(scene, *D4[1]).fingerprint


def test_a_scene_changed_under_its_name_gets_its_own_variants(tmp_path):
    scene = load_scene("FloorPlan11")
    centers = scene.aabb_center.copy()
    centers[0, 1] += 0.25
    for source in (None, scene.source):  # in memory, or its file replaced after a first use
        a = dataclasses.replace(scene, source=source)
        b = dataclasses.replace(scene, aabb_center=centers, source=source)
        old = symmetric_variant_paths([a], tmp_path)
        new = symmetric_variant_paths([b], tmp_path)
        assert set(old[1:]).isdisjoint(new[1:])
        for (mirror, turns), path in zip(D4[1:], new[1:], strict=True):
            assert (read_scene_file(path).fingerprint
                    == transform_scene(b, mirror, turns).fingerprint)
