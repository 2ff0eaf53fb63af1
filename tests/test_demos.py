"""Expert demonstrations: (observation, action) alignment, resume, and corrupt-file errors."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import sb3_essgg  # noqa: F401
from sb3_essgg.envs.motion import START_ACTION, encode_action
from sb3_essgg.expert.expert import ExpertAgent
from sb3_essgg.expert.generate import (
    DemoFormatError,
    demo_path,
    generate,
    load_demo,
    load_demos,
    main,
    save_demo,
)

SCENES = ["FloorPlan4", "FloorPlan11"]


@pytest.fixture(scope="module")
def demo_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("demos")
    summary = generate(SCENES, per_scene=2, out=out, seed=0, max_steps=40, progress=False)
    assert summary["written"] == 4 and summary["skipped"] == 0
    return out


def test_observations_and_actions_are_aligned(demo_dir):
    """Replay every trajectory in a fresh env: obs[t] is what the expert saw before actions[t],
    and the expert, asked on that observation, chooses actions[t]."""
    demos = load_demos(demo_dir)
    assert [d["scene"] for d in demos] == ["FloorPlan11"] * 2 + ["FloorPlan4"] * 2
    for demo in demos:
        env = gym.make("ESSGG-v0", **demo["env_kwargs"])
        obs, info = env.reset(options={"scene": demo["scene"],
                                       "pose": tuple(demo["start_pose"])})
        agent = ExpertAgent(env, seed=demo["seed"])
        actions, T = demo["actions"], len(demo["actions"])
        assert demo["terminated"] and tuple(actions[-1]) == (0, 0) and T <= 40
        assert demo["node_recall"][0] == info["node_recall"]
        for t in range(T):
            for key, stored in demo["obs"].items():
                np.testing.assert_array_equal(stored[t], obs[key], err_msg=f"{key} at t={t}")
            assert tuple(agent.predict(obs, deterministic=True)[0]) == tuple(actions[t])
            obs, reward, terminated, truncated, info = env.step(actions[t])
            assert reward == pytest.approx(demo["rewards"][t], abs=1e-6)
            assert info["node_recall"] == demo["node_recall"][t + 1]
        assert terminated and demo["node_recall"][-1] == 1.0
        # last_action in obs[t] is the label of step t − 1 (never the label of step t).
        last = demo["obs"]["last_action"]
        assert last[0] == START_ACTION
        assert last[1:].tolist() == [encode_action(*a) for a in actions[:-1]]


def test_graph_only_by_default_and_compact(demo_dir):
    demo = load_demo(demo_path(demo_dir, "FloorPlan4", 0))
    assert "rgb" not in demo["obs"] and demo["env_kwargs"]["observe_rgb"] is False
    assert demo_path(demo_dir, "FloorPlan4", 0).stat().st_size < 100_000


@pytest.mark.slow
def test_resume_keeps_valid_files_and_redoes_the_rest(tmp_path, demo_dir):
    out = tmp_path / "d"
    generate(SCENES, per_scene=2, out=out, seed=0, progress=False)
    broken = demo_path(out, "FloorPlan4", 1)
    broken.write_bytes(broken.read_bytes()[:200])  # truncated, as after a crash
    kept = demo_path(out, "FloorPlan11", 0)
    mtime = kept.stat().st_mtime_ns
    summary = generate(SCENES, per_scene=3, out=out, seed=0, resume=True, progress=False)
    assert summary["skipped"] == 3 and summary["written"] == 3  # broken + two new indices
    assert kept.stat().st_mtime_ns == mtime
    ref = {(d["scene"], d["index"]): d for d in load_demos(demo_dir)}
    for d in load_demos(out):  # resumed files equal an uninterrupted run's
        if (d["scene"], d["index"]) in ref:
            np.testing.assert_array_equal(d["actions"], ref[d["scene"], d["index"]]["actions"])
    assert not list(out.glob(".*.tmp"))
    # Other settings (here max_steps) do not match: everything is regenerated.
    again = generate(SCENES, per_scene=3, out=out, seed=0, max_steps=30, resume=True,
                     progress=False)
    assert again["skipped"] == 0 and again["written"] == 6


def test_corrupt_files_name_the_file_and_field(tmp_path, demo_dir):
    good = load_demo(demo_path(demo_dir, "FloorPlan4", 0))
    src = demo_path(demo_dir, "FloorPlan4", 0)
    arrays = dict(np.load(src))

    def write(name: str, **changes) -> str:
        a = {k: v for k, v in arrays.items() if changes.get(k, 0) is not None}
        a.update({k: v for k, v in changes.items() if v is not None})
        return str(save_demo(tmp_path / name, a))

    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(src.read_bytes()[:300])
    with pytest.raises(DemoFormatError, match=r"truncated\.npz.*truncated or corrupt"):
        load_demo(truncated)
    with pytest.raises(DemoFormatError, match=r"missing\.npz.*missing field 'actions'"):
        load_demo(write("missing.npz", actions=None))
    with pytest.raises(DemoFormatError, match=r"short\.npz.*'obs/pose'"):
        load_demo(write("short.npz", **{"obs/pose": arrays["obs/pose"][:-1]}))
    with pytest.raises(DemoFormatError, match=r"range\.npz.*'actions'.*MultiDiscrete"):
        load_demo(write("range.npz", actions=arrays["actions"] + 5))
    with pytest.raises(DemoFormatError, match=r"version\.npz.*'format_version'"):
        load_demo(write("version.npz", format_version=np.array(99)))
    with pytest.raises(DemoFormatError, match=r"recall\.npz.*'node_recall'"):
        load_demo(write("recall.npz", node_recall=arrays["node_recall"][:2]))
    with pytest.raises(DemoFormatError, match=r"nopose\.npz.*'obs/pose'"):
        load_demo(write("nopose.npz", **{"obs/pose": None}))
    with pytest.raises(DemoFormatError, match="does not exist"):
        load_demo(tmp_path / "absent.npz")
    (tmp_path / "empty").mkdir()
    with pytest.raises(DemoFormatError, match="holds no .npz"):
        load_demos(tmp_path / "empty")
    with pytest.raises(FileNotFoundError):
        load_demos(tmp_path / "nowhere")
    assert len(good["actions"]) == len(good["obs"]["pose"])


def test_cli_with_rgb(tmp_path, capsys):
    summary = main(["--scenes", "FloorPlan14", "--per-scene", "1", "--out", str(tmp_path),
                    "--rgb", "--image-size", "24", "--seed", "3"])
    assert summary["written"] == 1 and "1 written" in capsys.readouterr().out
    demo = load_demos(tmp_path)[0]
    assert demo["obs"]["rgb"].shape == (len(demo["actions"]), 3, 24, 24)
    assert demo["obs"]["rgb"].dtype == np.uint8 and demo["obs"]["rgb"].any()
