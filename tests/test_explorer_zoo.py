"""The explorer preset end to end: train.py through rl-zoo, then the evaluate CLI rebuilds the
env with the run's env_wrapper (ExplorerObservation) and scores the checkpoint."""

from __future__ import annotations

from zoo_run import train_py

from sb3_essgg import evaluate
from sb3_essgg.zoo.explorer import explorer_hyperparams


def test_preset_variants():
    base = explorer_hyperparams()["ESSGG-v0"]
    assert base["env_kwargs"]["scenes"] == "train" and len(base["env_wrapper"]) == 2
    thesis = explorer_hyperparams(reward="thesis")["ESSGG-v0"]
    assert len(thesis["env_wrapper"]) == 1  # only the observation wrapper


def test_train_and_evaluate(tmp_path):
    train_py(
        tmp_path, "ppo",
        "from sb3_essgg.zoo.explorer import explorer_hyperparams\n"
        "hyperparams = explorer_hyperparams(radius=6)\n"
        "hyperparams['ESSGG-v0'].update(n_envs=2, n_steps=32, batch_size=32, n_epochs=1)\n"
        "hyperparams['ESSGG-v0']['env_kwargs'].update(scenes=['FloorPlan4'], max_steps=12)\n",
        64)
    results = evaluate.main(["--algo", "ppo", "-f", str(tmp_path / "logs"), "--scenes",
                             "FloorPlan14", "--episodes", "2"])
    overall = results["every_step"]["ppo"]["summary"]["overall"]
    assert overall["episodes"] == 2 and 0.0 < overall["node_recall_mean"] <= 1.0
    # evaluated under the training cap (12), not evaluate's former fixed 40
    assert len(results["every_step"]["ppo"]["recall_curve"]) == 13
    assert overall["steps_mean"] <= 12


def test_explorer_env_id_is_the_wrapped_layout_and_loads_a_checkpoint(tmp_path):
    """``gym.make("ESSGG-Explorer-v0")`` has the observation of the zoo's env_wrapper for the
    explorers, so a checkpoint loads on it without hand wrapping and acts the same."""
    import gymnasium as gym
    import numpy as np
    from rl_zoo3.utils import get_wrapper_class
    from stable_baselines3 import PPO

    from sb3_essgg import EXPLORER_ENV_ID
    from sb3_essgg.envs import ESSGGEnv
    from sb3_essgg.zoo.registry import registry_hyperparams

    block = registry_hyperparams("explorer_thesis")["ESSGG-v0"]
    zoo_env = get_wrapper_class(block)(ESSGGEnv(scenes=["FloorPlan4"], observe_rgb=False))
    env = gym.make(EXPLORER_ENV_ID, scenes=["FloorPlan4"])
    assert env.observation_space == zoo_env.observation_space
    assert gym.make(EXPLORER_ENV_ID, radius=6).observation_space["map"].shape == (9, 13, 13)
    model = PPO("MultiInputPolicy", zoo_env, n_steps=16, batch_size=16, n_epochs=1, seed=0,
                policy_kwargs=block["policy_kwargs"], device="cpu")
    model.learn(16)
    model.save(tmp_path / "explorer.zip")
    loaded = PPO.load(tmp_path / "explorer.zip", env=env, device="cpu")
    obs, _ = env.reset(seed=3)
    zoo_obs, _ = zoo_env.reset(seed=3)
    for key in obs:
        np.testing.assert_array_equal(obs[key], zoo_obs[key])
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0],
                                  model.predict(zoo_obs, deterministic=True)[0])
