"""Bad input gets a clear error naming the thing, the value and what was expected."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import sb3_essgg  # noqa: F401  (registers ESSGG-v0)
from sb3_essgg.io import atomic_savez
from sb3_essgg.scenes import SPLITS, SceneFormatError, load_scene
from sb3_essgg.scenes.catalog import SUFFIX


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"step_penalty": float("nan")}, "step_penalty=nan: expected a finite number"),
    ({"lambda_d": float("inf")}, "lambda_d=inf: expected a finite number"),
    ({"alpha": 1.5}, r"alpha=1.5: expected a weight in \[0, 1\]"),
    ({"seen_threshold": 0.0}, r"seen_threshold=0.0: expected \(0, 1\]"),
    ({"step_penalty": "0.01"}, "step_penalty='0.01': expected a finite number"),
    ({"lssg_cache_poses": 0}, "lssg_cache_poses=0: expected a positive integer"),
])
def test_env_numbers_are_checked_at_construction(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gym.make("ESSGG-v0", scenes="FloorPlan4", observe_rgb=False, **kwargs)


# -- scenes: files, the cache, the scenes argument ---------------------------------------------
def _scene_file(tmp_path, name="FloorPlan4", **changes):
    """A copy of a shipped scene's arrays with ``changes`` applied, saved under tmp_path."""
    arrays = dict(load_scene(name).to_arrays())
    arrays.update({k: np.asarray(v) for k, v in changes.items()})
    return atomic_savez(tmp_path / f"{name}{SUFFIX}", arrays)


def _negative_box():
    size = load_scene("FloorPlan4").aabb_size.copy()
    size[3, 1] = -0.1
    return size


@pytest.mark.parametrize(("changes", "message"), [
    ({"aabb_size": _negative_box()},
     r"field 'aabb_size': expected non-negative box sizes \(m\), got 1 negative"),
    ({"grid_size": np.float64(0.0)}, "field 'grid_size': expected a positive number .*got 0.0"),
    ({"grid_size": np.float64(-0.25)}, "field 'grid_size': expected a positive .*got -0.25"),
    ({"object_ids": np.array([], dtype="U8")}, "field 'object_ids': expected at least one object"),
    ({"grid_xz": np.zeros((0, 2), np.float32)},
     "field 'grid_xz': expected at least one reachable position"),
])
def test_inconsistent_scene_is_rejected_at_load_naming_the_field(tmp_path, changes, message):
    path = _scene_file(tmp_path, **changes)
    with pytest.raises(SceneFormatError, match=f"{path.name}.*{message}"):
        load_scene(path)


def test_scene_file_replaced_on_disk_is_read_again(tmp_path):
    path = _scene_file(tmp_path)
    first = load_scene(path)
    assert load_scene(path) is first  # unchanged file: the cached object
    _scene_file(tmp_path, n_dropped_wall_edges=np.int64(99))  # atomic replace, same path
    assert load_scene(path).n_dropped_wall_edges == 99


def test_scenes_argument_accepts_split_lists_and_paths_and_names_bad_values(tmp_path):
    env = gym.make("ESSGG-v0", scenes=["train", "test"], observe_rgb=False).unwrapped
    assert [s.name for s in env.scenes] == list(SPLITS["train"] + SPLITS["test"])
    path = _scene_file(tmp_path, "FloorPlan5")
    env = gym.make("ESSGG-v0", scenes=str(path), observe_rgb=False).unwrapped
    assert env.scenes[0].source == str(path.resolve())
    for bad, message in ((None, "scenes=None: expected a split name"),
                         (5, "scenes=5: expected a split name"),
                         ([5], "entry 5 is not a name or path"),
                         ([], r"scenes=\[\] is empty"),
                         (str(tmp_path), "is a folder: expected a scene name or a path"),
                         ("FloorPlan99", "unknown scene 'FloorPlan99': available scenes")):
        with pytest.raises(ValueError, match=message):
            gym.make("ESSGG-v0", scenes=bad, observe_rgb=False)


# -- reset poses ---------------------------------------------------------------------------------
@pytest.mark.parametrize(("pose", "message"), [
    ((-1.05, 1.0, 0), r"x=-1.05 is not on scene 'FloorPlan1'.s 0.25 m grid \(expected a multiple"),
    ((0.3, 1.0, 0), "x=0.3 is not on scene"),
    ((-1.0, float("nan"), 0), r"z=nan: expected \(x, z, heading_deg\) as three finite numbers"),
    (("a", 1.0, 0), r"x='a': expected \(x, z, heading_deg\)"),
    ("-1,1,0", r"reset pose '-1,1,0': expected \(x, z, heading_deg\)"),
    ((-1.0, 1.0), "has 2 entries"),
    ((-1.0, 1.0, 45), "not a multiple of 90"),
    ((-0.75, 1.0, 0), r"position \(x=-0.75, z=1.0\) is not reachable"),
])
def test_bad_reset_pose_is_a_clear_value_error(pose, message):
    env = gym.make("ESSGG-v0", scenes="FloorPlan1", observe_rgb=False)
    with pytest.raises(ValueError, match=message):
        env.reset(options={"pose": pose})
    obs, info = env.reset(options={"pose": (-1.0, 1.0, 0)})  # a good pose still works
    assert info["pose"] == (-1.0, 1.0, 0)
