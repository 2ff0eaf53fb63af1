"""The eq. 13–14 parameters a scene serves: the thesis's in every kitchen by default."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import sb3_essgg  # noqa: F401  (registers ESSGG-v0)
from sb3_essgg.scenes import SPLITS, load_scene
from sb3_essgg.scenes.augment import transform_scene
from sb3_essgg.scenes.pipeline.build_thor import THESIS_VISIBILITY as BUILDER_DEFAULT
from sb3_essgg.scenes.pipeline.relations import soft_visibility, soft_visibility_distance
from sb3_essgg.scenes.visibility import (
    THESIS,
    TRAIN_RECORDING,
    VisibilityParams,
    check_visibility,
    convert_visibility,
    recorded_params,
    scene_with_visibility,
)


@pytest.mark.parametrize("name", SPLITS["train"])
def test_train_kitchens_convert_by_the_closed_form(name):
    """FloorPlan1–12 were recorded with σ 1.5, c_base 2.9: the thesis's v is
    1 / (1 + (1/v − 1)^(2/3) e^(−0.6)) of the recorded v, to 1e-12."""
    shipped = load_scene(name)
    v = shipped.vis_values
    closed = 1.0 / (1.0 + (1.0 / v - 1.0) ** (2.0 / 3.0) * np.exp(-0.6))
    thesis = scene_with_visibility(shipped, "thesis")
    assert np.abs(thesis.vis_values - closed).max() < 1e-12
    assert thesis.name == shipped.name and thesis.fingerprint != shipped.fingerprint
    assert np.array_equal(thesis.vis_objects, shipped.vis_objects)
    assert scene_with_visibility(shipped, "recorded") is shipped
    # σ 1.0 is flatter: v below 1/(1 + e^−1.8) ≈ 0.858 rises (the object is seen farther)
    low = v < 0.85
    assert np.all(thesis.vis_values[low] > v[low]) and np.all(thesis.vis_values[v > 0.86]
                                                               < v[v > 0.86])


@pytest.mark.parametrize("name", SPLITS["test"])
def test_test_kitchens_already_serve_the_thesis_values(name):
    shipped = load_scene(name)
    assert scene_with_visibility(shipped, "thesis") is shipped
    assert scene_with_visibility(shipped, "recorded") is shipped


def test_conversion_is_the_same_distance_under_other_parameters():
    """Invert eq. 13–14 with the recording's parameters, apply the thesis's: the same v."""
    rng = np.random.default_rng(0)
    v = rng.uniform(0.01, 0.99, 200)
    s = rng.uniform(0.05, 2.0, 200)
    d = soft_visibility_distance(v, s, sigma=1.5, c_base=2.9)
    want = soft_visibility(d, s, sigma=1.0, c_base=3.5)
    assert np.allclose(convert_visibility(v, s, TRAIN_RECORDING, THESIS), want, atol=1e-12)
    # k_size / s_ref differences need each object's size
    other = VisibilityParams(sigma=2.0, c_base=3.0, k_size=0.5, s_ref=0.25)
    want = soft_visibility(d, s, sigma=2.0, c_base=3.0, k_size=0.5, s_ref=0.25)
    assert np.allclose(convert_visibility(v, s, TRAIN_RECORDING, other), want, atol=1e-12)
    back = convert_visibility(convert_visibility(v, s, TRAIN_RECORDING, THESIS), s, THESIS,
                              TRAIN_RECORDING)
    assert np.allclose(back, v, atol=1e-12)
    assert convert_visibility(np.array([1.0]), np.array([0.5]), TRAIN_RECORDING, THESIS)[0] == 1


def test_recorded_parameters_by_scene_name():
    assert recorded_params("FloorPlan1") == TRAIN_RECORDING
    assert recorded_params("FloorPlan12@m1r3") == TRAIN_RECORDING
    assert recorded_params("FloorPlan13") == THESIS
    assert recorded_params("MyKitchen") == THESIS  # build_thor's default parameters
    assert BUILDER_DEFAULT == {"sigma": THESIS.sigma, "c_base": THESIS.c_base}


def test_symmetric_variants_convert_like_their_kitchen():
    shipped = load_scene("FloorPlan2")
    variant = transform_scene(shipped, True, 1)
    converted = scene_with_visibility(variant, "thesis")
    want = transform_scene(scene_with_visibility(shipped, "thesis"), True, 1)
    assert np.array_equal(converted.vis_values, want.vis_values)


def test_env_serves_the_thesis_visibility_by_default():
    env = gym.make("ESSGG-v0", scenes=["FloorPlan1", "FloorPlan13"])
    base = env.unwrapped
    assert base.visibility == "thesis"
    assert np.array_equal(base.scenes[0].vis_values,
                          scene_with_visibility(load_scene("FloorPlan1")).vis_values)
    assert base.scenes[1] is load_scene("FloorPlan13")
    recorded = gym.make("ESSGG-v0", scenes="FloorPlan1", visibility="recorded").unwrapped
    assert recorded.scenes[0] is load_scene("FloorPlan1")
    custom = gym.make("ESSGG-v0", scenes="FloorPlan1",
                      visibility={"sigma": 1.5, "c_base": 2.9}).unwrapped
    assert np.allclose(custom.scenes[0].vis_values, load_scene("FloorPlan1").vis_values,
                       atol=1e-12)
    obs, info = base.reset(seed=0, options={"scene": "FloorPlan1", "pose": (-1.0, 1.0, 180)})
    obs_r, info_r = recorded.reset(seed=0, options={"pose": (-1.0, 1.0, 180)})
    seen = obs["lssg_node_mask"].astype(bool)
    assert seen.any() and np.array_equal(seen, obs_r["lssg_node_mask"].astype(bool))
    v = obs_r["lssg_node_features"][seen, 3].astype(np.float64)
    closed = 1.0 / (1.0 + (1.0 / v - 1.0) ** (2.0 / 3.0) * np.exp(-0.6))
    assert np.allclose(obs["lssg_node_features"][seen, 3], closed, atol=1e-6)  # float32 obs
    assert not np.allclose(closed, v, atol=1e-3)


@pytest.mark.parametrize("bad, match", [
    ("thesys", "expected one of"), (3.5, "expected one of"),
    ({"sigma": 1.0}, "missing \\['c_base'\\]"), ({"sigma": 1.0, "c_base": 3.5, "k": 1}, "unknown"),
    ({"sigma": float("nan"), "c_base": 3.5}, "finite"), ({"sigma": 0.0, "c_base": 3.5}, "> 0"),
    ({"sigma": "1", "c_base": 3.5}, "finite number"),
])
def test_bad_visibility_names_the_problem(bad, match):
    with pytest.raises(ValueError, match=match):
        check_visibility(bad)
    with pytest.raises(ValueError, match="visibility"):
        gym.make("ESSGG-v0", scenes="FloorPlan1", visibility=bad)


def test_checkpoints_are_evaluated_on_the_visibility_they_trained_on():
    """A zoo config names its ``visibility``; one without it predates the thesis default, so
    its eval env gets the recorded values, and another env is refused unless allowed."""
    from types import SimpleNamespace

    from sb3_essgg.checkpoints import check_compatible, make_eval_env
    from sb3_essgg.zoo.blocks import env_kwargs

    assert env_kwargs()["visibility"] == "thesis"  # every shipped block writes it out
    old = {"env_kwargs": {"scenes": "FloorPlan1"}}
    assert make_eval_env(old).unwrapped.visibility == "recorded"
    assert make_eval_env({"env_kwargs": env_kwargs(scenes="FloorPlan1")}).unwrapped.visibility \
        == "thesis"
    env = gym.make("ESSGG-v0", scenes="FloorPlan1")
    model = SimpleNamespace(observation_space=env.observation_space)
    check_compatible(model, env, {"env_kwargs": {"visibility": "thesis"}})
    with pytest.raises(ValueError, match="trained with visibility='recorded'.*uses 'thesis'"):
        check_compatible(model, env, old)
    check_compatible(model, env, old, allow_visibility_change=True)
