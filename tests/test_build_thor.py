"""The AI2-THOR scene builder, driven by a controller stand-in that answers from a recording."""

from __future__ import annotations

import subprocess
import sys
import types
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from shared_data import RAW, needs_raw
from thor_standin import RecordedController, StandinInterrupt

import sb3_essgg  # noqa: F401  (registers ESSGG-v0)
from sb3_essgg.scenes import load_scene
from sb3_essgg.scenes.pipeline.build_thor import (
    Frames,
    ThorUnavailableError,
    build_scene,
    main,
    make_controller,
)
from sb3_essgg.scenes.pipeline.relations import recorded_visibility_params
from sb3_essgg.scenes.scene import read_scene_file

PACKAGE = Path(sb3_essgg.__file__).parent


def standin(name: str, **kwargs) -> RecordedController:
    return RecordedController(RAW / f"{name}.json.gz", **kwargs)


def build(name: str, out: Path, **kwargs):
    kwargs.setdefault("vis_params", recorded_visibility_params(name))
    return build_scene(kwargs.pop("controller", None) or standin(name), name, out,
                       progress=False, **kwargs)


def assert_same_scene(a, b, vis_atol=1e-9):
    arrays_a, arrays_b = a.to_arrays(), b.to_arrays()
    assert arrays_a.keys() == arrays_b.keys()
    for key in arrays_a:
        if key == "vis_values":
            np.testing.assert_allclose(arrays_a[key], arrays_b[key], rtol=0, atol=vis_atol)
        else:
            np.testing.assert_array_equal(arrays_a[key], arrays_b[key], err_msg=key)


@pytest.fixture(scope="module")
def built_floorplan1(tmp_path_factory):
    out = tmp_path_factory.mktemp("built")
    return build("FloorPlan1", out, frames=True)


@needs_raw
def test_building_floorplan1_gives_the_shipped_scene(built_floorplan1):
    """Objects, grid, per-pose visibility and — the extractor reproduces FloorPlan1 exactly —
    relations (same order) and the dropped Wall edges."""
    res = built_floorplan1
    shipped = load_scene("FloorPlan1")
    assert_same_scene(res.scene, shipped)
    assert_same_scene(read_scene_file(res.scene_path), shipped)
    assert res.failed_positions == () and res.dropped_types == ()
    assert not any(p.name.endswith(".partial") for p in res.scene_path.parent.iterdir())


@needs_raw
def test_frames_round_trip(built_floorplan1):
    res = built_floorplan1
    frames = Frames(res.frames_path)
    scene = res.scene
    assert frames.scene == "FloorPlan1" and frames.format == "png"
    assert len(frames) == scene.n_poses
    np.testing.assert_array_equal(frames.pose_index, np.arange(scene.n_poses))
    ctrl = standin("FloorPlan1")
    for pose in (0, 7, scene.n_poses - 1):
        x, z, h = scene.pose(pose)
        ctrl.step(action="Teleport", position={"x": x, "y": 0.9, "z": z},
                  rotation={"x": 0, "y": h, "z": 0}, horizon=0, standing=True)
        expected = ctrl.step(action="Pass").frame
        np.testing.assert_array_equal(frames[pose], expected)  # PNG is lossless
    assert not np.array_equal(frames[0], frames[1])


@pytest.mark.slow
@needs_raw
def test_resume_after_interruption(tmp_path, built_floorplan1):
    first = standin("FloorPlan1", fail_after_passes=100)
    with pytest.raises(StandinInterrupt):
        build("FloorPlan1", tmp_path, controller=first, frames=True)
    partial = tmp_path / ".FloorPlan1.partial"
    assert len(list(partial.glob("pose_*.json"))) == 100
    assert len(list(partial.glob("pose_*.png"))) == 100
    assert not (tmp_path / "FloorPlan1.scene.npz").exists()
    with pytest.raises(FileExistsError, match="--resume"):
        build("FloorPlan1", tmp_path, frames=True)
    with pytest.raises(ValueError, match="other settings"):
        build("FloorPlan1", tmp_path, frames=False, resume=True)
    (partial / "pose_00003_1.json").write_text('{"ok": tr')  # a pose torn by a crash: redone
    second = standin("FloorPlan1")
    res = build("FloorPlan1", tmp_path, controller=second, frames=True, resume=True)
    assert second.n_passes == res.scene.n_poses - 100 + 1
    assert_same_scene(res.scene, built_floorplan1.scene, vis_atol=0)
    a, b = Frames(res.frames_path), Frames(built_floorplan1.frames_path)
    assert all(np.array_equal(a[p], b[p]) for p in range(0, res.scene.n_poses, 37))
    assert not partial.exists()


@needs_raw
def test_cli_with_a_controller_factory(tmp_path, capsys):
    made = {}

    def factory(**kwargs):
        made.update(kwargs)
        made["controller"] = standin("FloorPlan11", frame_shape=(kwargs["height"],
                                                                 kwargs["width"]))
        return made["controller"]

    res = main(["--scene", "FloorPlan11", "--out", str(tmp_path), "--frames", "--frame-format",
                "jpg", "--width", "40", "--height", "24", "--sigma", "1.5", "--c-base", "2.9"],
               controller_factory=factory)
    assert made["scene"] == "FloorPlan11" and made["visibility_distance"] == 50.0
    assert made["controller"].stopped
    assert "wrote" in capsys.readouterr().out
    assert_same_scene(read_scene_file(tmp_path / "FloorPlan11.scene.npz"),
                      load_scene("FloorPlan11"))
    frames = Frames(res.frames_path)
    assert frames.format == "jpg" and frames[5].shape == (24, 40, 3)


@needs_raw
def test_readme_parameters_change_v_but_not_the_rest(tmp_path):
    res = build("FloorPlan11", tmp_path, vis_params={"sigma": 1.0, "c_base": 3.5})
    shipped = load_scene("FloorPlan11")
    np.testing.assert_array_equal(res.scene.vis_objects, shipped.vis_objects)
    assert np.abs(res.scene.vis_values - shipped.vis_values).max() > 0.05


@needs_raw
def test_failed_teleports_drop_the_position(tmp_path):
    ctrl = standin("FloorPlan11")
    bad = ctrl.step(action="GetReachablePositions").metadata["actionReturn"][2]
    real_step = ctrl.step

    def step(action=None, **kw):
        if action == "Teleport" and kw["position"]["x"] == bad["x"] \
                and kw["position"]["z"] == bad["z"] and kw["rotation"]["y"] == 180:
            return types.SimpleNamespace(metadata={"lastActionSuccess": False,
                                                   "errorMessage": "blocked"}, frame=None)
        return real_step(action, **kw)

    ctrl.step = step
    res = build("FloorPlan11", tmp_path, controller=ctrl)
    assert res.failed_positions == ((bad["x"], bad["z"]),)
    assert res.scene.n_positions == load_scene("FloorPlan11").n_positions - 1
    assert res.scene.position_index(bad["x"], bad["z"]) == -1


@needs_raw
def test_unknown_object_types_are_dropped(tmp_path):
    ctrl = standin("FloorPlan11")
    victim = next(o for o in ctrl._meta.values() if o["objectType"] == "Toaster")
    victim["objectType"] = "Television"  # not in OBJECT_TYPES
    res = build("FloorPlan11", tmp_path, controller=ctrl)
    assert res.dropped_types == ("Television",)
    assert victim["objectId"] not in res.scene.object_ids.tolist()
    assert res.scene.n_objects == load_scene("FloorPlan11").n_objects - 1


@needs_raw
def test_gym_env_loads_and_steps_a_built_scene(built_floorplan1):
    env = gym.make("ESSGG-v0", scenes=[str(built_floorplan1.scene_path)], observe_rgb=False)
    try:
        obs, info = env.reset(seed=0)
        assert env.observation_space.contains(obs)
        total = 0.0
        for _ in range(5):
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            assert env.observation_space.contains(obs) and np.isfinite(reward)
            total += reward
            if terminated or truncated:
                break
    finally:
        env.close()
    assert env.unwrapped.scenes[0].source == str(built_floorplan1.scene_path.resolve())


def test_bad_arguments(tmp_path):
    with pytest.raises(ValueError, match="0.25 m grid"):
        build_scene(object(), "FloorPlan1", tmp_path, grid=0.1)
    with pytest.raises(ValueError, match="frame_format"):
        build_scene(object(), "FloorPlan1", tmp_path, frame_format="bmp")


def test_clear_error_without_ai2thor(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "ai2thor", None)  # makes `import ai2thor…` fail
    monkeypatch.setitem(sys.modules, "ai2thor.controller", None)
    with pytest.raises(ThorUnavailableError, match=r"pip install 'sb3-essgg\[thor\]'"):
        make_controller("FloorPlan20")
    with pytest.raises(SystemExit) as exit_info:
        main(["--scene", "FloorPlan20", "--out", "unused"])
    assert exit_info.value.code == 2
    assert "ai2thor==5.0.0" in capsys.readouterr().err


def test_clear_error_when_the_controller_cannot_start(monkeypatch):
    seen = {}

    class BrokenController:
        def __init__(self, **kwargs):
            seen.update(kwargs)
            raise OSError("no DISPLAY")

    package = types.ModuleType("ai2thor")
    controller_module = types.ModuleType("ai2thor.controller")
    controller_module.Controller = BrokenController
    package.controller = controller_module
    monkeypatch.setitem(sys.modules, "ai2thor", package)
    monkeypatch.setitem(sys.modules, "ai2thor.controller", controller_module)
    with pytest.raises(ThorUnavailableError, match="could not start.*no DISPLAY"):
        make_controller("FloorPlan20", visibility_distance=50.0)
    assert seen["scene"] == "FloorPlan20" and seen["visibilityDistance"] == 50.0
    assert seen["gridSize"] == 0.25 and seen["fieldOfView"] == 90.0


def test_only_the_builder_imports_ai2thor():
    importers = [p.relative_to(PACKAGE).as_posix() for p in PACKAGE.rglob("*.py")
                 if "import ai2thor" in p.read_text() or "from ai2thor" in p.read_text()]
    assert importers == ["scenes/pipeline/build_thor.py"]
    code = ("import sys, sb3_essgg.scenes.pipeline.build_thor, thor_standin; "
            "assert 'ai2thor' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60,
                   cwd=Path(__file__).parent)
