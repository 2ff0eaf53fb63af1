"""DAgger with the oracle expert before PPO (sb3_essgg.dagger_ppo)."""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv
from zoo_run import train_py

from sb3_essgg.checkpoints import make_eval_env
from sb3_essgg.dagger_ppo import DAggerPPO, dummy_envs
from sb3_essgg.expert.expert import ExpertAgent
from sb3_essgg.zoo.registry import agent_hyperparams

BLOCK = agent_hyperparams("explorer_dagger", "none", {})


def _env():
    return Monitor(make_eval_env(BLOCK, scenes=["FloorPlan4"], max_steps=12))


def _model(**kwargs):
    venv = DummyVecEnv([_env, _env])
    kw = dict(dagger_states=96, dagger_iterations=2, bc_epochs=2, bc_batch_size=32,
              imitation_steps=64, imitation_batches=2, n_steps=16, batch_size=16, n_epochs=1,
              policy_kwargs=BLOCK["policy_kwargs"], seed=0)
    return DAggerPPO("MultiInputPolicy", venv, **{**kw, **kwargs})


def test_labels_are_the_experts_actions_and_rounds_mix_in_the_learner():
    model = _model()
    metrics = model.run_dagger()
    assert [m["beta"] for m in metrics] == [1.0, 0.5] and model.dagger_steps == 96
    assert [m["states"] for m in metrics] == [48, 96]
    obs, labels, episodes = model._dataset.arrays()
    assert obs["map"].shape == (96, *model.observation_space["map"].shape)
    assert labels.shape == (96, 2) and episodes.min() == 0
    # the first label of round 0 is what a fresh expert does from that env's start state
    env = _env()
    env.reset(seed=0)
    assert labels[0].tolist() == ExpertAgent(env, seed=0).predict(None)[0].tolist()
    assert all(0.0 <= m["val_top1"] <= 1.0 or np.isnan(m["val_top1"]) for m in metrics)


def test_cloning_learns_the_expert_on_its_own_states():
    model = _model(dagger_states=200, dagger_iterations=1, bc_epochs=0)
    model.run_dagger()
    train = model._train_indices()
    before = model.top1(train)
    optimizer = __import__("torch").optim.Adam(model.policy.parameters(), lr=1e-3)
    model._clone(optimizer, 40)
    assert model.top1(train) > max(0.6, before + 0.2)


def test_learn_counts_the_dagger_steps_and_decays_the_cloning_term(tmp_path):
    model = _model()
    model.learn(160)
    assert model.dagger_steps == 96 and 160 <= model.num_timesteps < 160 + 32
    assert model.imitation_weight() == 0.0  # 64 PPO steps after DAgger: fully decayed
    model.num_timesteps = model.dagger_steps + 16
    assert model.imitation_weight() == pytest.approx(0.75)
    model.save(tmp_path / "m.zip")
    loaded = DAggerPPO.load(tmp_path / "m.zip")
    assert [m["states"] for m in loaded.dagger_metrics] == [48, 96] and loaded._dataset is None
    assert loaded.imitation_weight() == 0.0  # no dataset after loading: plain PPO


def test_needs_a_dummy_vec_env():
    venv = SubprocVecEnv([_env], start_method="fork")
    try:
        with pytest.raises(ValueError, match="DummyVecEnv"):
            dummy_envs(venv)
    finally:
        venv.close()
    with pytest.raises(ValueError, match="dagger_beta"):
        _model(dagger_beta=2.0)


def test_trains_through_the_zoo(tmp_path):
    proc = train_py(
        tmp_path, "dagger_ppo",
        "from sb3_essgg.zoo.registry import registry_hyperparams\n"
        "hyperparams = registry_hyperparams('explorer_dagger')\n"
        "hyperparams['ESSGG-v0'].update(n_envs=2, n_steps=16, batch_size=16, n_epochs=1,\n"
        "    dagger_states=64, dagger_iterations=2, bc_epochs=1)\n"
        "hyperparams['ESSGG-v0']['env_kwargs'].update(scenes=['FloorPlan4'], max_steps=12)\n",
        128, "--verbose", "1")
    assert "DAgger round 1" in proc.stdout
    model = DAggerPPO.load(tmp_path / "logs" / "dagger_ppo" / "ESSGG-v0_1" / "ESSGG-v0.zip")
    assert model.dagger_steps == 64 and model.num_timesteps >= 128
