"""Hand-checked ESSGG-v0 semantics on the real FloorPlan1 data."""

from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
import pytest
from reference import ALPHA, Reference

import sb3_essgg  # noqa: F401
from sb3_essgg.scenes import load_scene
from sb3_essgg.scenes.visibility import scene_with_visibility

RHO = 0.014
# From the raw recording: FloorPlan1, pose {'x': -1.0, 'z': 1.0}_0 sees only the garbage can,
# with v made by σ 1.5, c_base 2.9; the env serves the thesis's σ 1.0, c_base 3.5 by default.
GARBAGE_V_RECORDED = 0.8666228700796479
GARBAGE_V = 1 / (1 + (1 / GARBAGE_V_RECORDED - 1) ** (2 / 3) * np.exp(-0.6))
# The kitchen as the env serves it by default, for the independent reference.
SCENE = scene_with_visibility(load_scene("FloorPlan1"), "thesis")


def make(**kw) -> gym.Env:
    kw.setdefault("observe_rgb", False)
    return gym.make("ESSGG-v0", scenes=["FloorPlan1"], step_penalty=RHO, **kw)


@pytest.mark.parametrize("visibility, garbage_v", [("thesis", GARBAGE_V),
                                                   ("recorded", GARBAGE_V_RECORDED)])
def test_reset_view_and_blocked_move_by_hand(visibility, garbage_v):
    env = make(visibility=visibility)
    obs, info = env.reset(seed=0, options={"pose": (-1.0, 1.0, 0)})
    st = env.unwrapped.state
    n_obj = 68
    assert info["node_recall"] == pytest.approx(1 / n_obj)
    assert obs["gssg_node_mask"].sum() == 1 and obs["lssg_node_mask"].sum() == 1
    assert obs["gssg_node_features"][0, 3] == pytest.approx(garbage_v, abs=1e-7)
    s0 = 0.1 * (1 / n_obj + 0.5 * garbage_v) + 0.0 + 0.5 + 0.001 * 1
    assert st.score() == pytest.approx(s0, abs=1e-12)
    # +x of (-1.0, 1.0) is not reachable: MoveRight at heading 0 is blocked; the view counts again.
    obs, r, term, trunc, info = env.step(np.array([4, 0]))
    assert not info["move_success"] and info["pose"] == (-1.0, 1.0, 0)
    v1 = 1 - (1 - garbage_v) * (1 - ALPHA * garbage_v)
    assert st.V[st.node_order[0]] == pytest.approx(v1, abs=1e-12)
    assert r == pytest.approx(0.1 * 0.5 * (v1 - garbage_v) - RHO, abs=1e-12)
    assert st.diversity == 1 and not term and not trunc
    assert obs["last_action"] == 4 * 3 + 0


SEQUENCE = [(1, 0), (0, 2), (1, 0), (1, 1), (3, 0), (4, 0), (0, 2), (0, 2), (2, 2), (1, 0),
            (0, 1), (1, 0), (1, 0), (4, 1), (2, 0), (0, 2), (0, 2), (0, 2), (0, 2), (3, 2)]


@pytest.mark.parametrize("mode", ["every_step", "once_per_pose", "once_per_position"])
def test_sequence_matches_direct_calculation(mode):
    env = make(visibility_update=mode)
    obs, info = env.reset(seed=0, options={"pose": (-1.0, 1.0, 180)})
    ref = Reference(SCENE, -1.0, 1.0, 180, RHO, mode)
    st = env.unwrapped.state
    s_prev, total = ref.score(), 0.0
    assert st.score() == pytest.approx(s_prev, abs=1e-12)
    for m, rot in SEQUENCE:
        obs, r, term, trunc, info = env.step(np.array([m, rot]))
        ok = ref.step(m, rot)
        assert info["move_success"] == ok
        assert info["pose"] == (ref.x, ref.z, ref.h)
        assert info["node_recall"] == pytest.approx(ref.recall, abs=1e-12)
        assert {int(k): float(st.V[k]) for k in st.node_order} == pytest.approx(ref.V, abs=1e-12)
        assert st.diversity == len(ref.pairs)
        assert len(st.edge_order) == len(ref.edges)
        s = ref.score()
        assert r == pytest.approx(s - s_prev, abs=1e-12)
        s_prev, total = s, total + r
        # GSSG features carry V; edges refer to valid node slots.
        k = int(obs["gssg_node_mask"].sum())
        assert k == len(ref.V)
        np.testing.assert_allclose(obs["gssg_node_features"][:k, 3],
                                   [ref.V[i] for i in st.node_order], atol=1e-6)
    # Rewards telescope to S_T − S_0.
    assert total == pytest.approx(ref.score() - Reference(
        SCENE, -1.0, 1.0, 180, RHO, mode).score(), abs=1e-9)
    assert info["steps"] == len(SEQUENCE)


def test_spin_loophole_depends_on_visibility_mode():
    finals = {}
    for mode in ("every_step", "once_per_pose", "once_per_position"):
        env = make(visibility_update=mode)
        env.reset(seed=0, options={"pose": (-1.0, 1.0, 180)})
        after_one_turn = None
        for i in range(8):  # two full turns in place
            env.step(np.array([0, 2]))
            if i == 3:
                after_one_turn = env.unwrapped.state.V.copy()
        finals[mode] = (after_one_turn, env.unwrapped.state.V.copy())
    turn1, turn2 = finals["every_step"]
    assert np.all(turn2 >= turn1) and np.any(turn2 > turn1)  # repeated views count again
    turn1, turn2 = finals["once_per_pose"]
    np.testing.assert_array_equal(turn1, turn2)  # revisited poses give nothing
    # Strict: one credit per position, so one turn gives at most the first-sighting value.
    strict = finals["once_per_position"][1]
    assert np.all(strict <= finals["once_per_pose"][1] + 1e-12)
    scene = SCENE
    first_v = {}
    for k in (2, 3, 0, 1):  # headings in the order the spin visits them, from 180°
        objs, vals = scene.visible(scene.pose_index(-1.0, 1.0, 90 * k))
        for o, v in zip(objs.tolist(), vals.tolist(), strict=True):
            first_v.setdefault(o, v)
    assert {o: strict[o] for o in first_v} == pytest.approx(first_v, abs=1e-15)


def test_moves_are_relative_to_heading():
    env = make()
    cases = [((-1.0, 1.0, 0), (1, 0), (-1.0, 1.25, 0)),  # ahead at 0° is +z
             ((-1.0, 1.0, 90), (4, 0), (-1.0, 0.75, 90)),  # right at 90° is −z
             ((-1.0, 1.0, 0), (3, 0), (-1.25, 1.0, 0)),  # left at 0° is −x
             ((-1.0, 1.0, 0), (2, 1), (-1.0, 0.75, 270)),  # back, then rotate left
             ((-1.0, 1.0, 270), (0, 2), (-1.0, 1.0, 0))]  # rotate right wraps to 0°
    for start, action, end in cases:
        env.reset(options={"pose": start})
        _, _, _, _, info = env.step(np.array(action))
        assert info["pose"] == end, (start, action)
        assert info["move_success"]


def test_stop_and_step_cap_end_episodes():
    env = make(max_steps=5)
    env.reset(seed=1, options={"pose": (-1.0, 1.0, 0)})
    _, r, term, trunc, info = env.step(np.array([0, 0]))
    assert term and not trunc and info["steps"] == 1
    m = info["episode_metrics"]
    assert m["steps"] == 1 and "steps_for_score_1" not in m  # eq. 22 is on means only
    with pytest.raises(RuntimeError):
        env.step(np.array([0, 0]))
    env.reset(seed=1, options={"pose": (-1.0, 1.0, 0)})
    for i in range(5):
        _, _, term, trunc, info = env.step(np.array([0, 2]))
        assert not term and trunc == (i == 4)
    m = info["episode_metrics"]
    assert m["steps"] == 5 and m["path_length"] == 0.0 and m["move_success_rate"] == 1.0


def test_episode_metrics_path_and_move_rate():
    env = make()
    env.reset(options={"pose": (-1.0, 1.0, 0)})
    env.step(np.array([4, 0]))  # blocked
    env.step(np.array([1, 0]))  # ahead, ok
    _, _, term, _, info = env.step(np.array([0, 0]))
    m = info["episode_metrics"]
    assert term and m["path_length"] == 0.25 and m["move_success_rate"] == 0.5


def test_observations_are_snapshots():
    env = make(observe_rgb=True, image_size=32)
    obs0, _ = env.reset(seed=3, options={"pose": (-1.0, 1.0, 180)})
    keep = copy.deepcopy(obs0)
    obs1, *_ = env.step(np.array([1, 0]))
    keep1 = copy.deepcopy(obs1)
    for _ in range(6):
        obs, *_ = env.step(np.array([1, 2]))
        for k in obs:  # mutating a returned observation must not leak into the env
            if obs[k].ndim:
                obs[k][...] = 0
    for k in keep:
        np.testing.assert_array_equal(obs0[k], keep[k], err_msg=k)
        np.testing.assert_array_equal(obs1[k], keep1[k], err_msg=k)
    obs2, *_ = env.step(np.array([0, 1]))
    assert obs2["gssg_node_mask"].sum() >= keep1["gssg_node_mask"].sum()


def test_lssg_cache_is_bounded_and_changes_nothing():
    def walk(cap: int) -> tuple[list[dict], int]:
        env = make(max_steps=200, lssg_cache_poses=cap)
        obs, _ = env.reset(seed=5)
        rng, out, peak = np.random.default_rng(5), [], 0
        for _ in range(60):
            obs, *_ = env.step(np.array([rng.integers(1, 5), rng.integers(0, 3)]))
            out.append({k: v for k, v in obs.items() if k.startswith("lssg_")})
            peak = max(peak, len(env.unwrapped._lssg))
        return out, peak

    small, peak_small = walk(3)
    large, peak_large = walk(10_000)
    assert peak_small == 3 and peak_large > 10  # the walk visits many poses
    for a, b in zip(small, large, strict=True):
        for k in a:
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_seed_reproducibility():
    def rollout(seed):
        env = make(scene_sampling="random")
        obs, info = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        out = [info["pose"]]
        for _ in range(10):
            obs, r, term, trunc, info = env.step(rng.integers([0, 0], [5, 3]))
            out.append((info["pose"], r))
            if term or trunc:
                obs, info = env.reset()
        return out

    assert rollout(7) == rollout(7)
    assert rollout(7) != rollout(8)


@pytest.mark.parametrize("action", [np.array([5, 0]), np.array([0, 3]), np.array([-1, 0]),
                                    np.array([1, 0, 0]), np.array([1.0, 0.0]), 3])
def test_bad_actions_raise(action):
    env = make()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="MultiDiscrete|move must be"):
        env.step(action)


def test_bad_reset_options_raise():
    env = make()
    with pytest.raises(ValueError, match="not reachable"):
        env.reset(options={"pose": (100.0, 0.0, 0)})
    with pytest.raises(ValueError, match="multiple of 90"):
        env.reset(options={"pose": (-1.0, 1.0, 45)})
    with pytest.raises(ValueError, match="not in this env's scenes"):
        env.reset(options={"scene": "FloorPlan2"})
    with pytest.raises(ValueError, match="unknown"):
        env.reset(options={"start": 1})
    with pytest.raises(ValueError, match="visibility_update"):
        make(visibility_update="sometimes")
    with pytest.raises(ValueError, match="unknown scene 'FloorPlan99'.*FloorPlan1"):
        gym.make("ESSGG-v0", scenes="FloorPlan99")
    with pytest.raises(ValueError, match="max_nodes"):
        make(max_nodes=10)


def test_check_env_gymnasium_and_sb3():
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make("ESSGG-v0", scenes=["FloorPlan1", "FloorPlan14"], image_size=64,
                   observe_rgb=True, render_mode="rgb_array").unwrapped
    check_env(env)
    with pytest.warns(UserWarning, match="unconventional shape"):
        sb3_check_env(env)


@pytest.mark.parametrize("sampling", ["fixed", "cycle"])
def test_scene_sampling_rounds(sampling):
    """Each kitchen once per round: in the given order (the thesis's macro-episodes) or
    shuffled per round."""
    names = ["FloorPlan1", "FloorPlan2", "FloorPlan3", "FloorPlan4"]
    env = gym.make("ESSGG-v0", scenes=names, scene_sampling=sampling)
    played = []
    for i in range(12):
        _, info = env.reset(seed=3 if i == 0 else None)
        played.append(info["scene"])
    rounds = [played[i:i + 4] for i in range(0, 12, 4)]
    assert all(sorted(r) == names for r in rounds)
    if sampling == "fixed":
        assert rounds == [names] * 3
    else:
        assert any(r != names for r in rounds)
    with pytest.raises(ValueError, match="scene_sampling='ordered': expected one of"):
        gym.make("ESSGG-v0", scenes=names, scene_sampling="ordered")


def test_credit_start_view_moves_the_start_recall_into_step_one():
    """The thesis's env takes S_0 with R_node = R_edge = 0: the first reward also pays for what
    the start pose shows; later rewards and S_T are unchanged."""
    pose = {"pose": (-1.0, 1.0, 180)}
    plain, thesis = make(), make(credit_start_view=True)
    plain.reset(seed=0, options=pose)
    thesis.reset(seed=0, options=pose)
    st = plain.unwrapped.state
    start_terms = 0.1 * st.node_recall + st.edge_recall
    assert start_terms > 0
    for i, (m, rot) in enumerate(SEQUENCE[:5]):
        _, r0, *_ = plain.step(np.array([m, rot]))
        _, r1, *_ = thesis.step(np.array([m, rot]))
        assert r1 == pytest.approx(r0 + (start_terms if i == 0 else 0.0), abs=1e-12)
