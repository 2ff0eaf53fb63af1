"""Imitation pretraining: trajectory split, class weights, masking of padding, overfitting,
best checkpoint / resume / early stopping, and the ``pretrained_encoder`` warm start."""

from __future__ import annotations

import json
import shutil

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import A2C
from stable_baselines3.common.preprocessing import preprocess_obs

import sb3_essgg  # noqa: F401
from sb3_essgg.expert.generate import generate, load_demos
from sb3_essgg.features import ESSGGExtractor
from sb3_essgg.features.encoder_file import save_encoder
from sb3_essgg.imitation.dataset import (
    IGNORE_INDEX,
    PadCollate,
    TrajectoryDataset,
    class_weights,
    flat_actions,
    observation_space_for,
    pose_indices,
    split_by_trajectory,
)
from sb3_essgg.imitation.model import ImitationAgent
from sb3_essgg.imitation.pretrain import PretrainConfig, pretrain

# Tiny and fast: graph width 16 without HGT layers (training tests run ~80 forward passes; the
# HGT weights are covered by test_save_encoder_roundtrip), a 1-layer LSTM of 32 (it memorises
# in ~30 Adam steps where 2 × 16 needs ~100), trajectories truncated at 8 steps.
TINY = dict(vision="none", graph_hidden=16, graph_heads=2, graph_layers=0)
SIZES = dict(graph_hidden=16, graph_heads=2, graph_layers=0, lstm_hidden=32, lstm_layers=1,
             head_hidden=32, progress=False)


@pytest.fixture(scope="module")
def demo_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("demos")
    generate(["FloorPlan4", "FloorPlan11"], per_scene=3, out=out, seed=0, max_steps=8,
             progress=False)
    return out


@pytest.fixture(scope="module")
def demos(demo_dir):
    return load_demos(demo_dir)


@pytest.fixture(scope="module")
def space(demos):
    return observation_space_for(demos, "none")


@pytest.fixture(scope="module")
def overfit_run(demo_dir, tmp_path_factory):
    """16 epochs, lr 1e-2, batch 2: a tiny model memorises 40 steps."""
    out = tmp_path_factory.mktemp("overfit")
    metrics = pretrain(PretrainConfig(demo_dir, out, epochs=16, patience=100, batch_size=2,
                                      lr=1e-2, val_fraction=0.2, **SIZES))
    return out, metrics


def test_split_is_by_trajectory(overfit_run, demos):
    train, val = split_by_trajectory(20, 0.15, seed=3)
    assert len(val) == 3 and not set(train) & set(val) and sorted(train + val) == list(range(20))
    assert split_by_trajectory(20, 0.15, seed=3) == (train, val)  # reproducible
    out, metrics = overfit_run
    tr, va = metrics["split"]["train"], metrics["split"]["val"]
    assert va and not set(tr) & set(va) and len(tr) + len(va) == len(demos)
    # Steps counted per split are whole trajectories.
    length = {d["path"].split("/")[-1]: len(d["actions"]) for d in demos}
    assert metrics["val_steps"] == sum(length[n] for n in va)
    assert metrics["train_steps"] == sum(length[n] for n in tr)


def test_class_weights_inverse_frequency():
    labels = torch.tensor([0, 0, 0, 0, 3, 3, 7])
    w = class_weights(labels, 15)
    assert w[3] / w[0] == pytest.approx(2.0) and w[7] / w[0] == pytest.approx(4.0)
    assert w[[1, 2, 4, 14]].abs().sum() == 0  # absent classes
    assert w[labels].mean() == pytest.approx(1.0)


def test_dataset_labels_and_sb3_preprocessing(demos, space):
    ds = TrajectoryDataset(demos, space)
    assert "rgb" not in space.spaces and set(space.spaces) == set(ds[0][0])
    obs, labels = ds[0]
    np.testing.assert_array_equal(labels.numpy(), flat_actions(demos[0]["actions"]))
    batch = PadCollate(space)([ds[0], ds[1]])
    assert batch.obs["last_action"].shape == (2, batch.labels.shape[1], 16)  # one-hot
    # Step t of the batch is exactly SB3's preprocessing of that single observation.
    t = int(batch.lengths[0]) - 1
    single = preprocess_obs({k: v[t:t + 1] for k, v in obs.items()}, space)
    for k, v in single.items():
        torch.testing.assert_close(batch.obs[k][0, t:t + 1], v, msg=k)
        assert v.dtype == torch.float32


def test_pose_recovered_from_observation(demos):
    """``obs/pose`` (x, z, sin, cos) gives back each step's pose index (for cached vision)."""
    demo = demos[0]
    env = gym.make("ESSGG-v0", **demo["env_kwargs"])
    env.reset(options={"scene": demo["scene"], "pose": tuple(demo["start_pose"])})
    base = env.unwrapped
    visited = []
    for action in demo["actions"]:
        visited.append(base.pose_index)
        env.step(action)
    np.testing.assert_array_equal(pose_indices(base.scene, demo["obs"]["pose"]), visited)


def test_padding_is_masked_out(demos, space):
    torch.manual_seed(0)
    ds = TrajectoryDataset(demos, space)
    short = ({k: v[:5] for k, v in ds[0][0].items()}, ds[0][1][:5])  # a batch with padding
    items = [short, ds[1]]
    assert len(ds[1][1]) > 5
    agent = ImitationAgent(space, TINY, lstm_hidden=16, head_hidden=16).eval()
    batch = PadCollate(space)(items)
    pad = ~batch.mask
    with torch.no_grad():
        logits = agent(batch.obs, batch.lengths)
        for v in batch.obs.values():  # garbage in every padded step
            v[pad] = torch.randn_like(v[pad]) * 100
        batch.labels[pad] = 5
        logits2 = agent(batch.obs, batch.lengths)
        alone = torch.cat([agent(PadCollate(space)([it]).obs, torch.tensor([len(it[1])]))
                           for it in items])
    torch.testing.assert_close(logits2, logits)
    torch.testing.assert_close(alone, logits, atol=1e-5, rtol=1e-5)
    assert logits.shape == (int(batch.lengths.sum()), 15)
    assert (batch.labels[batch.mask] != IGNORE_INDEX).all()


def test_overfits_tiny_dataset(overfit_run):
    out, metrics = overfit_run
    acc = [r["train_accuracy"] for r in metrics["history"]]
    assert max(acc[-3:]) >= acc[0] + 0.3 and max(acc[-3:]) >= 0.6
    assert metrics["history"][-1]["train_loss"] < metrics["history"][0]["train_loss"]
    saved = json.loads((out / "metrics.json").read_text())
    assert len(saved["history"]) == 16 and saved["stopped"] == "epochs"


def test_best_checkpoint_and_resume(overfit_run, demo_dir, tmp_path):
    ref_out, ref = overfit_run
    hist = ref["history"]
    best = max(hist, key=lambda r: (r["val_accuracy"], -r["val_loss"]))
    assert ref["best_epoch"] == best["epoch"]
    enc = torch.load(ref_out / "encoder.pt", weights_only=True)
    agent_best = torch.load(ref_out / "best.pt", weights_only=True)
    assert enc["epoch"] == agent_best["epoch"] == best["epoch"]
    for k, v in enc["state_dict"].items():
        torch.testing.assert_close(agent_best["agent"][f"extractor.{k}"], v)
    # Interrupted after 3 epochs, resumed to 6: the same as the first 6 uninterrupted epochs.
    kw = dict(patience=100, batch_size=2, lr=1e-2, val_fraction=0.2, **SIZES)
    pretrain(PretrainConfig(demo_dir, tmp_path, epochs=3, **kw))
    resumed = pretrain(PretrainConfig(demo_dir, tmp_path, epochs=6, resume=True, **kw))
    assert [r["epoch"] for r in resumed["history"]] == list(range(1, 7))
    for a, b in zip(resumed["history"], hist[:6], strict=True):
        for key in ("train_loss", "val_loss", "train_accuracy", "val_accuracy"):
            assert a[key] == pytest.approx(b[key], rel=1e-4, abs=1e-6), (a["epoch"], key)
    with pytest.raises(ValueError, match="other settings"):
        pretrain(PretrainConfig(demo_dir, tmp_path, epochs=6, resume=True, **{**kw, "lr": 1e-3}))


def test_early_stopping(demo_dir, tmp_path):
    # lr 0: nothing changes, so epoch 2 cannot beat epoch 1 and patience 1 stops there.
    m = pretrain(PretrainConfig(demo_dir, tmp_path, epochs=50, patience=1, lr=0.0, **SIZES))
    assert m["stopped"] == "early" and len(m["history"]) == 2 and m["best_epoch"] == 1
    again = pretrain(PretrainConfig(demo_dir, tmp_path, epochs=50, patience=1, lr=0.0,
                                    resume=True, **SIZES))
    assert len(again["history"]) == 2  # still stopped
    more = pretrain(PretrainConfig(demo_dir, tmp_path, epochs=3, patience=5, lr=0.0,
                                   resume=True, **SIZES))
    assert len(more["history"]) == 3 and more["stopped"] == "epochs"  # a larger patience goes on


def _a2c(encoder: str | None, seed: int) -> A2C:
    env = gym.make("ESSGG-v0", scenes="FloorPlan4", observe_rgb=False, max_steps=8)
    fe_kwargs = {**TINY, **({"pretrained_encoder": encoder} if encoder else {})}
    return A2C("MultiInputPolicy", env, n_steps=4, seed=seed, device="cpu",
               policy_kwargs={"features_extractor_class": ESSGGExtractor,
                              "features_extractor_kwargs": fe_kwargs,
                              "net_arch": {"pi": [16], "vf": [16]}})


def test_encoder_warm_starts_sb3_a2c(overfit_run):
    out, _ = overfit_run
    path = str(out / "encoder.pt")
    saved = torch.load(path, weights_only=True)["state_dict"]
    warm, warm2, cold = _a2c(path, seed=1), _a2c(path, seed=2), _a2c(None, seed=1)
    for model in (warm, warm2):
        own = model.policy.features_extractor.state_dict()
        assert own.keys() == saved.keys()
        for k, v in saved.items():
            torch.testing.assert_close(own[k], v, msg=k)  # SB3's ortho_init did not touch it
    assert any(not torch.equal(cold.policy.features_extractor.state_dict()[k], v)
               for k, v in saved.items())
    # The head is fresh: seed-dependent, and SB3's orthogonal init (gain 0.01) ran on it.
    w = warm.policy.action_net.weight.detach()
    assert not torch.equal(w, warm2.policy.action_net.weight)
    torch.testing.assert_close(w @ w.T, 1e-4 * torch.eye(w.shape[0]), atol=1e-7, rtol=0)
    warm.learn(8)  # trains with the loaded extractor


def test_warm_started_checkpoint_loads_after_the_encoder_file_moved(overfit_run, tmp_path):
    from sb3_essgg.checkpoints import load_checkpoint

    out, _ = overfit_run
    moving = tmp_path / "encoder.pt"
    shutil.copy(out / "encoder.pt", moving)
    model = _a2c(str(moving), seed=1)
    model.learn(8)
    model.save(tmp_path / "warm.zip")
    moving.unlink()
    with pytest.raises(FileNotFoundError):  # what plain SB3 loading does
        A2C.load(tmp_path / "warm.zip", device="cpu")
    loaded = load_checkpoint(A2C, tmp_path / "warm.zip")
    for (k, a), b in zip(model.policy.state_dict().items(),
                         loaded.policy.state_dict().values(), strict=True):
        torch.testing.assert_close(b, a, msg=k)
    with pytest.raises(ValueError, match="not an SB3 model zip"):
        load_checkpoint(A2C, out / "encoder.pt")


def test_mismatched_encoder_gives_clear_error(overfit_run, space, tmp_path):
    out, _ = overfit_run
    path = str(out / "encoder.pt")
    with pytest.raises(ValueError, match=r"encoder\.pt.*\n.*graph_hidden: file 16 vs "
                                         r"extractor 8") as err:
        ESSGGExtractor(space, **{**TINY, "graph_hidden": 8, "graph_layers": 1},
                       pretrained_encoder=path)
    assert "graph_layers: file 0 vs extractor 1" in str(err.value)
    # A file whose weights do not fit (one missing, one reshaped) names them.
    payload = torch.load(path, weights_only=True)
    name = next(k for k in payload["state_dict"] if k.startswith("gssg."))
    del payload["state_dict"][name]
    payload["state_dict"]["action_embedding.weight"] = torch.zeros(3, 3)
    bad = tmp_path / "bad.pt"
    torch.save(payload, bad)
    with pytest.raises(ValueError, match="bad.pt") as err:
        ESSGGExtractor(space, **TINY, pretrained_encoder=str(bad))
    assert f"weight {name}: missing from the file" in str(err.value)
    assert "action_embedding.weight: file (3, 3)" in str(err.value)
    with pytest.raises(FileNotFoundError, match="nope.pt"):
        ESSGGExtractor(space, **TINY, pretrained_encoder=str(tmp_path / "nope.pt"))
    # Observation spaces must agree on the keys the encoder was trained on.
    other = gym.make("ESSGG-v0", scenes="FloorPlan4", observe_rgb=False,
                     max_nodes=100).observation_space
    with pytest.raises(ValueError, match="lssg_node_types"):
        ESSGGExtractor(other, **TINY, pretrained_encoder=path)


def test_save_encoder_roundtrip(demos, space, tmp_path):
    torch.manual_seed(0)
    hgt = {**TINY, "graph_layers": 1}
    ext = ESSGGExtractor(space, **hgt)
    save_encoder(tmp_path / "e.pt", ext, hgt, space)
    torch.manual_seed(1)
    loaded = ESSGGExtractor(space, **hgt, pretrained_encoder=str(tmp_path / "e.pt"))
    assert any(".convs.0." in k for k in loaded.state_dict())
    obs = {k: torch.as_tensor(demos[0]["obs"][k][:3]) for k in space.spaces}
    x = preprocess_obs(obs, space)
    torch.testing.assert_close(loaded(x), ext(x), rtol=0, atol=0)
