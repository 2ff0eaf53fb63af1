"""Bad input gets a clear error naming the thing, the value and what was expected."""

from __future__ import annotations

import json
import shutil

import gymnasium as gym
import numpy as np
import pytest

import sb3_essgg  # noqa: F401  (registers ESSGG-v0)
from sb3_essgg.expert.generate import DemoFormatError, generate, load_demos
from sb3_essgg.expert.generate import main as generate_main
from sb3_essgg.imitation.pretrain import PretrainConfig, pretrain
from sb3_essgg.io import CorruptFileError, atomic_savez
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
    ((-1.05, 1.0, 0), r"x=-1.05 is not on the 0.25 m grid of scene 'FloorPlan1' \(expected a "
                      r"multiple of 0.25, e.g. -1.0\)"),
    ((0.3, 1.0, 0), "x=0.3 is not on the 0.25 m grid"),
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


# -- demonstrations: load_demos, generate --resume, pretrain --resume / --out --------------------
@pytest.fixture(scope="module")
def demo_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("demos")
    generate(["FloorPlan4"], per_scene=2, out=out, seed=0, max_steps=6, progress=False)
    return out


def _rewrite(path, **changes):
    """Rewrite the demo file at ``path`` with some fields replaced (callables get the old)."""
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    for key, change in changes.items():
        arrays[key] = change(arrays[key]) if callable(change) else np.asarray(change)
    atomic_savez(path, arrays)


def _node_type_999(a):
    a = a.copy()
    a[0, 0] = 999
    return a


def _fifty_slots(tmp_demo):
    with np.load(tmp_demo) as npz:
        return {k: npz[k][:, :50] for k in npz.files if "_node_" in k}


@pytest.mark.parametrize(("case", "message"), [
    ("fifty_slots", r"field 'obs/[lg]ssg_node_\w+' has shape \(\d+, 50(, 4)?\) and dtype \w+, "
                    r"expected \(\d+, 96(, 4)?\) \w+ as its env_kwargs' env observes"),
    ("node_type", r"field 'obs/gssg_node_types' holds 1 values outside its observation space, "
                  r"e.g. 999 where \[0, 63\] was expected"),
    ("unknown_scene_kwargs", "field 'env_kwargs' does not build the env .*unknown scene "
                             "'FloorPlan99'"),
    ("unknown_scene", "field 'scene' is 'FloorPlan99', expected one of the scenes of its "
                      r"env_kwargs \['FloorPlan4'\]"),
    ("nan_reward", "field 'rewards' holds 1 NaN or infinite values"),
])
def test_load_demos_rejects_what_the_env_cannot_produce(demo_dir, tmp_path, case, message):
    shutil.copytree(demo_dir, tmp_path / "d")
    bad = tmp_path / "d" / "FloorPlan4_001.npz"
    kwargs = json.loads(str(np.load(bad)["env_kwargs"]))
    changes = {
        "fifty_slots": lambda: _fifty_slots(bad),
        "node_type": lambda: {"obs/gssg_node_types": _node_type_999},
        "unknown_scene_kwargs": lambda: {"env_kwargs": json.dumps({**kwargs,
                                                                   "scenes": ["FloorPlan99"]})},
        "unknown_scene": lambda: {"scene": "FloorPlan99"},
        "nan_reward": lambda: {"rewards": lambda r: np.where(np.arange(len(r)) == 0, np.nan, r)
                               .astype(np.float32)},
    }[case]()
    _rewrite(bad, **changes)
    with pytest.raises(DemoFormatError, match=f"demo file '{bad}': {message}"):
        load_demos(tmp_path / "d")


def test_generate_resume_validates_values_not_only_presence(demo_dir, tmp_path):
    out = tmp_path / "d"
    shutil.copytree(demo_dir, out)
    _rewrite(out / "FloorPlan4_000.npz",
             rewards=lambda r: np.full_like(r, np.nan))  # loads, but NaN rewards
    _rewrite(out / "FloorPlan4_001.npz", **{"obs/lssg_node_types": _node_type_999})
    summary = generate(["FloorPlan4"], per_scene=2, out=out, seed=0, max_steps=6, resume=True,
                       progress=False)
    assert (summary["written"], summary["skipped"]) == (2, 0)
    for fresh, original in zip(load_demos(out), load_demos(demo_dir), strict=True):
        assert fresh["sha256"] == original["sha256"]  # regenerated exactly


def test_generate_cli_takes_split_lists_and_scene_paths(tmp_path, capsys):
    path = _scene_file(tmp_path, "FloorPlan5")
    out = tmp_path / "demos"
    generate_main(["--scenes", "test", str(path), "FloorPlan4", "--per-scene", "1",
                   "--max-steps", "3", "--out", str(out)])
    demos = load_demos(out)  # each rebuilds its env from the recorded env_kwargs
    assert sorted(d["scene"] for d in demos) == ["FloorPlan13", "FloorPlan14", "FloorPlan15",
                                                 "FloorPlan4", "FloorPlan5"]
    by_scene = {d["scene"]: d for d in demos}
    assert by_scene["FloorPlan5"]["env_kwargs"]["scenes"] == [str(path.resolve())]
    assert by_scene["FloorPlan4"]["env_kwargs"]["scenes"] == ["FloorPlan4"]
    for flags, message in ((["--seed", "-1"], "--seed -1: expected an integer ≥ 0"),
                           (["--per-scene", "0"], "--per-scene 0: expected an integer ≥ 1")):
        with pytest.raises(SystemExit):
            generate_main(["--scenes", "FloorPlan4", "--out", str(out), *flags])
        assert message in capsys.readouterr().err


TINY_PRETRAIN = dict(graph_hidden=16, graph_heads=2, graph_layers=0, lstm_hidden=16,
                     lstm_layers=1, head_hidden=16, batch_size=2, progress=False)


def test_pretrain_resume_refuses_other_demos_of_the_same_names(demo_dir, tmp_path):
    other = tmp_path / "other"  # same file names, other trajectories (another seed)
    generate(["FloorPlan4"], per_scene=2, out=other, seed=1, max_steps=6, progress=False)
    assert sorted(p.name for p in other.glob("*.npz")) == sorted(
        p.name for p in demo_dir.glob("*.npz"))
    out = tmp_path / "run"
    pretrain(PretrainConfig(demo_dir, out, epochs=1, **TINY_PRETRAIN))
    with pytest.raises(ValueError, match=r"--resume: 2 of 2 demo files differ in content from "
                                         r"those .*state.pt was trained on"):
        pretrain(PretrainConfig(other, out, epochs=2, resume=True, **TINY_PRETRAIN))
    again = pretrain(PretrainConfig(demo_dir, out, epochs=2, resume=True, **TINY_PRETRAIN))
    assert [r["epoch"] for r in again["history"]] == [1, 2]  # the same demos still resume


def test_truncated_pretrain_state_names_the_file_and_the_fix(demo_dir, tmp_path):
    out = tmp_path / "run"
    pretrain(PretrainConfig(demo_dir, out, epochs=1, **TINY_PRETRAIN))
    state = out / "state.pt"
    state.write_bytes(state.read_bytes()[: state.stat().st_size // 2])  # killed mid-copy
    with pytest.raises(CorruptFileError, match=rf"pretraining resume state '{state}' is "
                                               r"truncated or corrupt \(\w+: .*\); delete it "
                                               r"\(or drop --resume\)"):
        pretrain(PretrainConfig(demo_dir, out, epochs=2, resume=True, **TINY_PRETRAIN))


def test_pretrain_out_is_checked_before_any_work(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    # The demo folder does not exist either: the --out check must come first.
    with pytest.raises(ValueError, match=f"--out '{blocker}/run' is not a writable folder"):
        pretrain(PretrainConfig(tmp_path / "no-demos", blocker / "run", **TINY_PRETRAIN))


# -- the vision feature cache ------------------------------------------------------------------
def _corrupt_cache(path, kind):
    data = path.read_bytes()
    if kind in ("empty", "random", "truncated"):
        path.write_bytes({"empty": b"", "random": np.random.default_rng(0).bytes(len(data)),
                          "truncated": data[: len(data) // 2]}[kind])
        return
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    feats = arrays["features"].copy()
    if kind == "nan_row":
        feats[5] = np.nan
    elif kind == "shifted":
        feats = np.roll(feats, 1, axis=0)  # same bytes, other poses: only the checksum knows
    elif kind == "other_shape":
        feats = feats[:3]
    arrays["features"] = feats
    atomic_savez(path, arrays, compressed=False)


@pytest.mark.filterwarnings("ignore:ResNet18 ImageNet weights")
@pytest.mark.parametrize(("kind", "reason"), [
    ("empty", "is truncated or corrupt"),
    ("random", "is truncated or corrupt"),
    ("truncated", "is truncated or corrupt"),
    ("nan_row", "field 'features' holds 512 NaN or infinite values"),
    ("shifted", "field 'features' does not match its SHA-256 checksum"),
    ("other_shape", r"field 'features' has shape \(3, 512\) and dtype float32, expected"),
])
def test_vision_cache_file_that_does_not_verify_is_rebuilt_with_a_warning(
        tmp_path, monkeypatch, kind, reason):
    from sb3_essgg.features import vision_cache
    from sb3_essgg.features.vision_cache import VisionFeatureCache

    scene = load_scene("FloorPlan4")
    truth = np.random.default_rng(1).normal(size=(scene.n_poses, 512)).astype(np.float32)
    built = []
    monkeypatch.setattr(VisionFeatureCache, "_compute",
                        lambda self, s, label="": built.append(s.name) or truth.copy())
    camera = gym.make("ESSGG-v0", scenes="FloorPlan4", observe_rgb=False,
                      image_size=32).unwrapped.camera
    cache = VisionFeatureCache(camera, cache_dir=tmp_path)
    monkeypatch.setattr(vision_cache, "_MEMORY", {})
    cache.features(scene)
    path = tmp_path / cache.key(scene) / "FloorPlan4.npz"
    _corrupt_cache(path, kind)
    monkeypatch.setattr(vision_cache, "_MEMORY", {})
    with pytest.warns(UserWarning, match=f"vision cache file '{path}'.*{reason}.*; rebuilding it"):
        feats = cache.features(scene)
    np.testing.assert_array_equal(feats, truth)
    assert built == ["FloorPlan4", "FloorPlan4"]
    monkeypatch.setattr(vision_cache, "_MEMORY", {})
    np.testing.assert_array_equal(cache.features(scene), truth)  # the rebuilt file verifies
    assert len(built) == 2


# -- checkpoints and the evaluation CLI ----------------------------------------------------------
@pytest.fixture(scope="module")
def cartpole_zips(tmp_path_factory):
    """Tiny A2C and PPO checkpoints (the checks are about the zip, not the env)."""
    from stable_baselines3 import A2C, PPO

    folder = tmp_path_factory.mktemp("zips")
    env = gym.make("CartPole-v1")
    A2C("MlpPolicy", env, n_steps=8, seed=0).save(folder / "a2c.zip")
    PPO("MlpPolicy", env, n_steps=8, batch_size=8, seed=0).save(folder / "ppo.zip")
    return folder


def test_checkpoint_layout_mismatch_names_keys_and_shapes_in_a_few_lines():
    from types import SimpleNamespace

    from sb3_essgg.checkpoints import check_compatible

    trained = gym.make("ESSGG-v0", scenes="FloorPlan4", observe_rgb=False)
    model = SimpleNamespace(observation_space=trained.observation_space)
    env = gym.make("ESSGG-v0", scenes="FloorPlan4", observe_rgb=False, max_nodes=128)
    with pytest.raises(ValueError) as err:
        check_compatible(model, env, {"env_kwargs": {}})
    text = str(err.value)
    assert len(text) < 1500 and len(text.splitlines()) <= 10
    assert ("'gssg_node_features': checkpoint Box(96, 4) float32 in [-50, 50], env Box(128, 4) "
            "float32 in [-50, 50]") in text
    assert "'lssg_edge_index': checkpoint Box(2, 192) int64 in [0, 95]" in text


def test_corrupt_or_truncated_checkpoint_says_so(cartpole_zips, tmp_path):
    import zipfile

    from stable_baselines3 import A2C

    from sb3_essgg.checkpoints import load_checkpoint

    data = bytearray((cartpole_zips / "a2c.zip").read_bytes())
    info = zipfile.ZipFile(cartpole_zips / "a2c.zip").getinfo("policy.pth")
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    data[start + info.compress_size // 2] ^= 0xFF  # one byte inside policy.pth's data
    (tmp_path / "crc.zip").write_bytes(bytes(data))
    with pytest.raises(ValueError, match=f"checkpoint '{tmp_path / 'crc.zip'}' is corrupt: "
                                         "(member 'policy.pth' fails its CRC-32 check|a member "
                                         "does not decompress)"):
        load_checkpoint(A2C, tmp_path / "crc.zip")
    (tmp_path / "cut.zip").write_bytes(bytes(data[:1000]))
    with pytest.raises(ValueError, match="'.*cut.zip' is not a readable zip file .*truncated"):
        load_checkpoint(A2C, tmp_path / "cut.zip")


def test_checkpoint_of_another_algorithm_is_refused(cartpole_zips, tmp_path):
    from stable_baselines3 import A2C, PPO

    from sb3_essgg.checkpoints import load_checkpoint, load_model

    run = tmp_path / "logs" / "ppo" / "ESSGG-v0_1"
    run.mkdir(parents=True)
    shutil.copy(cartpole_zips / "a2c.zip", run / "ESSGG-v0.zip")  # an a2c run under ppo/
    with pytest.raises(ValueError, match=r"ESSGG-v0.zip' was not saved by PPO: its data lacks "
                                         r"\['batch_size', 'clip_range', .*; it was saved by A2C "
                                         r"\(--algo a2c\)"):
        load_model("ppo", tmp_path / "logs")
    with pytest.raises(ValueError, match=r"was not saved by A2C: its data has \['batch_size'.*"
                                         r"saved by PPO \(--algo ppo\)"):
        load_checkpoint(A2C, cartpole_zips / "ppo.zip")
    assert isinstance(load_checkpoint(PPO, cartpole_zips / "ppo.zip"), PPO)
    assert isinstance(load_checkpoint(A2C, cartpole_zips / "a2c.zip"), A2C)


@pytest.mark.parametrize(("flags", "message"), [
    (["--episodes", "0"], "--episodes 0: expected an integer ≥ 1"),
    (["--seed", "-1"], "--seed -1: expected an integer ≥ 0"),
    (["--out", "{blocker}/eval"], "--out '{blocker}/eval' is not a writable folder"),
])
def test_evaluate_flags_fail_before_any_episode(tmp_path, monkeypatch, capsys, flags, message):
    from sb3_essgg import evaluate

    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setattr(evaluate, "run_episodes",
                        lambda *a, **k: pytest.fail("episodes ran before the flags were checked"))
    with pytest.raises(SystemExit) as exit_info:
        evaluate.main(["--agent", "random", "--scenes", "FloorPlan4",
                       *[f.format(blocker=blocker) for f in flags]])
    assert exit_info.value.code == 2
    assert message.format(blocker=blocker) in capsys.readouterr().err
