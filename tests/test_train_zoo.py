"""End to end: rl-zoo training via train.py, checkpoint, TensorBoard metrics, evaluation."""

from __future__ import annotations

import json
import os
import runpy
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from sb3_essgg import evaluate
from sb3_essgg.checkpoints import experiment_dir
from sb3_essgg.zoo import cli

ROOT = Path(__file__).resolve().parents[1]
CONF = '''
from sb3_essgg.features import ESSGGExtractor
hyperparams = {"ESSGG-v0": {
    "policy": "MultiInputPolicy", "n_timesteps": 1000, "n_envs": 2, "n_steps": 10,
    "learning_rate": 1e-4, "ent_coef": 0.03, "vf_coef": 1.0, "max_grad_norm": 0.5,
    "policy_kwargs": {"features_extractor_class": ESSGGExtractor,
                      "features_extractor_kwargs": {"vision": "none", "graph_hidden": 32},
                      "net_arch": [64]},
    "env_kwargs": {"scenes": ["FloorPlan4", "FloorPlan11"], "observe_rgb": False,
                   "step_penalty": 0.014},
    "callback": "sb3_essgg.callbacks.EpisodeMetricsCallback",
    "monitor_kwargs": {"info_keywords": ("node_recall", "steps")},
}}
'''


def test_conf_file_without_value_is_an_argparse_error(tmp_path):
    with pytest.raises(SystemExit):
        cli.with_agent_config(["--algo", "a2c", "--conf-file"], tmp_path)


def test_eval_env_gets_the_config_env_kwargs(tmp_path):
    conf = tmp_path / "tiny_a2c.py"
    conf.write_text(CONF)
    argv = cli.with_eval_env_kwargs(["--algo", "a2c", "--conf-file", str(conf)])
    i = argv.index("--eval-env-kwargs")
    assert argv[i + 1:] == ["scenes:['FloorPlan4', 'FloorPlan11']", "observe_rgb:False",
                            "step_penalty:0.014"]
    assert "--eval-env-kwargs" not in cli.with_eval_env_kwargs(
        ["--conf-file", str(conf), "--env-kwargs", "observe_rgb:False"])


@pytest.mark.slow
def test_optimize_keeps_the_extractor(tmp_path):
    """-optimize with this project's sampler: trials build the ESSGGExtractor policy and the
    zoo's evaluation env reads the config's env kwargs (both broke with the zoo defaults)."""
    conf = tmp_path / "tiny_a2c.py"
    conf.write_text(CONF)
    cmd = [sys.executable, str(ROOT / "train.py"), "--algo", "a2c", "--env", "ESSGG-v0",
           "--conf-file", str(conf), "-n", "100", "-f", str(tmp_path / "opt"), "-optimize",
           "--n-trials", "2", "--n-jobs", "1", "--n-evaluations", "1", "--eval-episodes", "2",
           "--sampler", "random", "--pruner", "none", "--seed", "0"]
    proc = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    assert "Trial 1 finished" in proc.stdout + proc.stderr
    assert "vf_coef" in proc.stdout and list((tmp_path / "opt" / "a2c").glob("report_*"))


@pytest.mark.slow
def test_train_py_trains_saves_logs_and_evaluates(tmp_path):
    conf = tmp_path / "tiny_a2c.py"
    conf.write_text(CONF)
    cmd = [sys.executable, str(ROOT / "train.py"), "--algo", "a2c", "--env", "ESSGG-v0",
           "-n", "300", "-f", str(tmp_path / "logs"), "--seed", "0", "--conf-file", str(conf),
           "-tb", str(tmp_path / "tb"), "--log-interval", "1"]
    proc = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    run = experiment_dir(tmp_path / "logs", "a2c")
    assert (run / "ESSGG-v0.zip").is_file()
    monitor = (run / "0.monitor.csv").read_text().splitlines()
    assert monitor[1] == "r,l,t,node_recall,steps" and len(monitor) > 3  # the task's metric

    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(next((tmp_path / "tb").rglob("events.out.tfevents.*")).parent))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    assert {"essgg/node_recall", "essgg/steps", "essgg/steps_for_score_1"} <= tags, tags
    recall = [e.value for e in events.Scalars("essgg/node_recall")]
    assert all(0.0 <= r <= 1.0 for r in recall)

    results = evaluate.main(["--algo", "a2c", "-f", str(tmp_path / "logs"), "--scenes",
                             "FloorPlan14", "--episodes", "3", "--out", str(tmp_path / "ev"),
                             "--compare-random"])
    assert set(results["every_step"]) == {"a2c", "random"}
    summary = results["every_step"]["a2c"]["summary"]["overall"]
    assert summary["episodes"] == 3 and 0.0 <= summary["node_recall_mean"] <= 1.0
    saved = json.loads((tmp_path / "ev" / "metrics.json").read_text())
    assert saved["every_step"]["random"]["summary"]["overall"]["episodes"] == 3
    csv_lines = (tmp_path / "ev" / "metrics.csv").read_text().splitlines()
    assert csv_lines[0].startswith("agent,") and len(csv_lines) == 1 + 2 * 2
    assert list((tmp_path / "ev" / "a2c_every_step").glob("*.png"))
    with pytest.raises(FileNotFoundError, match="best_model"):
        evaluate.main(["--algo", "a2c", "-f", str(tmp_path / "logs"), "--load-best"])
    enjoy = subprocess.run([sys.executable, str(ROOT / "enjoy.py"), "--algo", "a2c", "--env",
                            "ESSGG-v0", "-f", str(tmp_path / "logs"), "-n", "45", "--no-render"],
                           cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert enjoy.returncode == 0, enjoy.stderr[-3000:]
    assert "Mean episode length" in enjoy.stdout and "Node Recall" in enjoy.stdout
    video = subprocess.run([sys.executable, str(ROOT / "record_video.py"), "--algo", "a2c",
                            "--env", "ESSGG-v0", "-f", str(tmp_path / "logs"), "-n", "12",
                            "-o", str(tmp_path / "videos")],
                           cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert video.returncode == 0, video.stderr[-3000:]
    assert list((tmp_path / "videos").glob("*.mp4"))
    base = ["--algo", "a2c", "-f", str(tmp_path / "logs"), "--scenes", "FloorPlan14",
            "--episodes", "1", "--visibility-update", "once_per_pose"]
    with pytest.raises(ValueError, match="trained with visibility_update='every_step'"):
        evaluate.main(base)
    assert evaluate.main([*base, "--allow-visibility-change"])["once_per_pose"]["a2c"]

    from sb3_essgg.checkpoints import check_compatible, load_model, make_eval_env

    model, config, _ = load_model("a2c", tmp_path / "logs")
    with pytest.raises(ValueError, match="'gssg_node_types': checkpoint Box.*96.*env Box.*128"):
        check_compatible(model, make_eval_env(config, max_nodes=128), config)
    with pytest.raises(ValueError, match="'rgb' only in the env"):
        check_compatible(model, make_eval_env(config, observe_rgb=True, image_size=32), config)


@pytest.mark.parametrize("conf", sorted((ROOT / "hyperparams").glob("*.py")), ids=lambda p: p.stem)
def test_repo_hyperparams_build_and_learn(conf, tmp_path):
    """Each shipped config gives valid kwargs for its zoo algorithm (shrunk to run quickly),
    and its checkpoint loads with the algorithm's class on the one env id of every registry
    agent, ``gym.make("ESSGG-Agent-v0", agent=NAME)``."""
    import gymnasium as gym
    from rl_zoo3 import ALGOS

    from sb3_essgg.zoo import register_zoo

    register_zoo()
    from rl_zoo3.utils import get_class_by_name, get_wrapper_class

    from sb3_essgg.features import ESSGGExtractor
    from sb3_essgg.zoo import CACHED_VISION
    from sb3_essgg.zoo.registry import agent_spec

    hp = dict(runpy.run_path(str(conf))["hyperparams"]["ESSGG-v0"])
    algo = ALGOS[agent_spec(conf.stem).algo]
    assert hp["monitor_kwargs"]["info_keywords"][0] == "node_recall"  # zoo Monitor CSVs
    wrapper = hp.pop("env_wrapper", None)  # the cached-vision one is tested on its own below
    wrap = get_wrapper_class({"env_wrapper": wrapper}) if wrapper not in (None,
                                                                           CACHED_VISION) else None
    for key in ("n_timesteps", "n_envs", "callback", "monitor_kwargs"):
        hp.pop(key, None)
    env_kwargs = {**hp.pop("env_kwargs"), "scenes": "FloorPlan4"}
    assert env_kwargs["observe_rgb"] is False
    pk = dict(hp.pop("policy_kwargs"))
    if pk.get("features_extractor_class", ESSGGExtractor) is ESSGGExtractor:
        pk["features_extractor_kwargs"] = {**pk.get("features_extractor_kwargs", {}),
                                           "vision": "none", "graph_hidden": 16}
    pk["net_arch"] = {k: [16] for k in pk.get("net_arch", {"pi": 0, "vf": 0})}
    if "lstm_hidden_size" in pk:
        pk["lstm_hidden_size"] = 16
    if "hidden_dim" in pk:  # SequencePolicy (recurrent_a2c, reinforce)
        pk.update(hidden_dim=16, ff_dim=16, trunk_arch=[16])
    if hp.get("n_episodes") is not None:  # updates on complete episodes: end them within 8
        hp["n_episodes"] = 1
        env_kwargs["max_steps"] = 8
    if "n_steps" in hp:
        hp["n_steps"] = 8
    if "batch_size" in hp:
        hp["batch_size"] = 8
    dagger = 8 if "dagger_states" in hp else 0  # DAggerPPO: 8 expert-labelled steps first
    if dagger:
        hp.update(dagger_states=dagger, dagger_iterations=1, bc_epochs=1)
    env = gym.make("ESSGG-v0", **env_kwargs)
    policy = hp.pop("policy")
    if "." in policy:  # a class by import path, resolved as the zoo's ExperimentManager does
        policy = get_class_by_name(policy)
    model = algo(policy, wrap(env) if wrap else env, policy_kwargs=pk,
                 device="cpu", seed=0, **hp)
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(16 + dagger)
    assert model.num_timesteps >= 16 + dagger and model._n_updates >= 1
    assert any(not torch.equal(a, b) for a, b in zip(before, model.policy.parameters(),
                                                      strict=True)), "no parameter changed"
    model.save(tmp_path / "model.zip")
    agent_env = gym.make("ESSGG-Agent-v0", agent=conf.stem, scenes="FloorPlan4")
    loaded = algo.load(tmp_path / "model.zip", env=agent_env, device="cpu")
    assert loaded.observation_space == model.observation_space


CACHED_CONF = '''
from sb3_essgg.zoo.registry import agent_hyperparams
hp = {"ESSGG-v0": agent_hyperparams("a2c", vision="cached")}
block = hp["ESSGG-v0"]
block.update(n_envs=1, n_steps=8)
block["env_kwargs"].update(scenes=["FloorPlan4"], image_size=32)
block["policy_kwargs"]["features_extractor_kwargs"].update(graph_hidden=16, vision_dim=16)
block["policy_kwargs"]["net_arch"] = {"pi": [16], "vf": [16]}
hyperparams = hp
'''


@pytest.mark.slow
def test_shipped_cached_vision_config_trains_through_train_py(tmp_path, monkeypatch):
    """The registry's a2c with vision "cached" (frozen ResNet18 features cached per pose
    through CachedVisionWrapper), shrunk to one kitchen and 32×32 renders."""
    conf = tmp_path / "cached_a2c.py"
    conf.write_text(CACHED_CONF)
    cache = tmp_path / "cache"
    env = {**os.environ, "ESSGG_CACHE_DIR": str(cache), "OMP_NUM_THREADS": "1"}
    cmd = [sys.executable, str(ROOT / "train.py"), "--algo", "a2c", "--env", "ESSGG-v0",
           "-n", "32", "-f", str(tmp_path / "logs"), "--seed", "0", "--conf-file", str(conf)]
    proc = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=600,
                          env=env)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    assert [p.name for p in cache.rglob("*.npz")] == ["FloorPlan4.npz"]
    run = experiment_dir(tmp_path / "logs", "a2c")
    config = (run / "ESSGG-v0" / "config.yml").read_text()
    assert "CachedVisionWrapper" in config and "cached" in config
    monkeypatch.setenv("ESSGG_CACHE_DIR", str(cache))
    results = evaluate.main(["--algo", "a2c", "-f", str(tmp_path / "logs"), "--scenes",
                             "FloorPlan4", "--episodes", "2"])
    assert results["every_step"]["a2c"]["summary"]["overall"]["episodes"] == 2
    # plain SB3 loading with the registered id of this observation layout
    import gymnasium as gym
    from stable_baselines3 import A2C

    env = gym.make("ESSGG-CachedVision-v0", scenes=["FloorPlan4"], image_size=32)
    model = A2C.load(run / "ESSGG-v0.zip", env=env, device="cpu")
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs)
    assert env.action_space.contains(action)


@pytest.mark.slow
def test_plain_rl_zoo_train_with_eval_and_enjoy(tmp_path):
    """The zoo's own entry points with only --gym-packages sb3_essgg: training with an
    evaluation env (built from the env's defaults, which match the configs' layout), then
    the zoo's enjoy and SB3's plain load on gym.make("ESSGG-v0")."""
    conf = tmp_path / "tiny_a2c.py"
    conf.write_text(CONF)
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    train = subprocess.run(
        [sys.executable, "-m", "rl_zoo3.train", "--gym-packages", "sb3_essgg", "--algo", "a2c",
         "--env", "ESSGG-v0", "--conf-file", str(conf), "-n", "120", "--eval-freq", "60",
         "--eval-episodes", "2", "-f", str(tmp_path / "logs"), "--seed", "0"],
        cwd=tmp_path, capture_output=True, text=True, timeout=600, env=env)
    assert train.returncode == 0, train.stdout[-2000:] + train.stderr[-3000:]
    run = experiment_dir(tmp_path / "logs", "a2c")
    assert (run / "best_model.zip").is_file() and (run / "evaluations.npz").is_file()
    enjoy = subprocess.run(
        [sys.executable, "-m", "rl_zoo3.enjoy", "--gym-packages", "sb3_essgg", "--algo", "a2c",
         "--env", "ESSGG-v0", "-f", str(tmp_path / "logs"), "-n", "30", "--no-render"],
        cwd=tmp_path, capture_output=True, text=True, timeout=600, env=env)
    assert enjoy.returncode == 0, enjoy.stderr[-3000:]

    import gymnasium as gym
    from stable_baselines3 import A2C

    model = A2C.load(run / "ESSGG-v0.zip", env=gym.make("ESSGG-v0"), device="cpu")
    obs = model.env.reset()
    assert model.predict(obs)[0].shape == (1, 2)


def test_enjoy_prints_node_recall_and_steps_per_episode(capsys):
    import gymnasium as gym
    import numpy as np
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = cli.EpisodeMetricsPrinter(DummyVecEnv([lambda: gym.make(
        "ESSGG-v0", scenes=["FloorPlan4"], max_steps=3, observe_rgb=False)]))
    venv.reset()
    for _ in range(6):  # two 3-step episodes: (move 0, rotate 1) turns in place, never Stop
        venv.step(np.array([[0, 1]]))
    venv.close()
    out = capsys.readouterr().out.splitlines()
    assert len(venv.recalls) == 2 and venv.steps == [3, 3]
    assert out[:2] == [f"Node Recall {r:.3f} in 3 steps" for r in venv.recalls]
    assert out[2] == f"2 episodes: mean Node Recall {sum(venv.recalls) / 2:.3f}, mean steps 3.00"


def test_evaluate_keeps_an_existing_output_folder(tmp_path, capsys):
    out = tmp_path / "ev"
    out.mkdir()
    (out / "report.md").write_text("another command's output")
    base = ["--agent", "random", "--scenes", "FloorPlan14", "--episodes", "1", "--plots", "0"]
    evaluate.main([*base, "--out", str(out)])
    assert (out / "report.md").read_text() == "another command's output"
    assert sorted(p.name for p in out.iterdir()) == ["report.md"]
    assert (tmp_path / "ev-2" / "metrics.json").is_file()
    assert "writing to" in capsys.readouterr().out
    evaluate.main([*base, "--out", str(out), "--overwrite"])
    assert (out / "metrics.json").is_file() and (out / "report.md").is_file()
