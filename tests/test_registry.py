"""The registry of named agents is the one source: hyperparams files, presets, essgg train."""

from __future__ import annotations

import copy
import os
import runpy
import subprocess
import sys
from importlib import resources
from pathlib import Path

import pytest

from sb3_essgg import ENV_ID
from sb3_essgg.envs.essgg_env import ESSGGEnv
from sb3_essgg.experiments import ablation
from sb3_essgg.features.extractor import ESSGGExtractor
from sb3_essgg.train import train_main
from sb3_essgg.zoo import cli
from sb3_essgg.zoo.registry import (
    AGENTS,
    RENAMED,
    agent_hyperparams,
    agent_spec,
    config_file_text,
    registry_hyperparams,
)

ROOT = Path(__file__).resolve().parents[1]
HYPERPARAMS = ROOT / "hyperparams"
PRESETS = sorted(p.name[:-4] for p in (resources.files("sb3_essgg.experiments") / "presets")
                 .iterdir() if p.name.endswith(".yml"))


def test_every_hyperparams_file_is_its_registry_entry_and_every_entry_has_one():
    files = {p.stem for p in HYPERPARAMS.glob("*.py")}
    assert files == set(AGENTS), (sorted(files - set(AGENTS)), sorted(set(AGENTS) - files))
    for name in sorted(files):
        path = HYPERPARAMS / f"{name}.py"
        assert path.read_text() == config_file_text(name), f"{path} is not the one-line lookup"
        assert runpy.run_path(str(path))["hyperparams"] == registry_hyperparams(name), name


def test_no_shipped_config_builds_the_vision_cache_unasked():
    for name in AGENTS:
        block = registry_hyperparams(name)[ENV_ID]
        extractor = block["policy_kwargs"].get("features_extractor_kwargs", {})
        assert extractor.get("vision", "none") == "none", name
        assert "CachedVisionWrapper" not in str(block.get("env_wrapper")), name
    cached = agent_hyperparams("a2c", vision="cached")
    assert cached["env_wrapper"].endswith("CachedVisionWrapper")


def test_every_shipped_preset_names_registry_agents_or_study_arms():
    assert "quickstart" in PRESETS and len(PRESETS) >= 9
    for name in PRESETS:
        preset = ablation.load_preset(name)
        for agent in preset["agents"]:
            assert agent in AGENTS or agent in (preset.get("arms") or {}) or \
                agent_spec(agent).name == agent, f"preset {name!r}: agent {agent!r}"


def _benchmark(preset: str) -> bool:
    p = ablation.load_preset(preset)
    changed = {"timesteps", "set", "arms", "overrides", "visibility"} & set(p)
    return all(a in AGENTS for a in p["agents"]) and not changed and \
        "max_steps" not in p["eval"]


@pytest.mark.parametrize("preset", [p for p in PRESETS if _benchmark(p)])
def test_each_benchmark_trains_its_registry_entry_as_shipped(preset):
    """What the runner trains for a benchmark preset (registry agents, nothing changed) is
    ``hyperparams/<agent>.py`` exactly (timesteps, visibility rule, step cap included), and its
    evaluation uses the entry's action mode: so ``train.py --conf-file hyperparams/<agent>.py``
    reproduces the benchmark."""
    p = ablation.load_preset(preset)
    runs, _ = ablation.plan(p)
    for run in runs:
        spec = agent_spec(run.agent)
        shipped = registry_hyperparams(run.agent)[ENV_ID]
        assert agent_hyperparams(run.agent, run.vision, run.block_overrides()) == shipped
        assert run.timesteps == shipped["n_timesteps"], preset
        assert run.eval.max_steps == shipped["env_kwargs"]["max_steps"], preset
        assert run.eval.deterministic == spec.deterministic, preset


def test_the_selected_agents_are_the_benchmarks_choices():
    thesis, strict, full = (registry_hyperparams(n)[ENV_ID] for n in
                            ("explorer_thesis", "explorer_strict", "explorer_full"))
    rho = [b["env_wrapper"][1]["sb3_essgg.envs.explorer_reward.RecallReward"]["rho"]
           for b in (thesis, strict, full)]
    assert rho == [0.003, 0.003, 0.001]
    assert [b["env_kwargs"]["visibility_update"] for b in (thesis, strict, full)] == [
        "every_step", "once_per_position", "every_step"]
    assert [b["env_kwargs"]["max_steps"] for b in (thesis, strict, full)] == [40, 40, 200]
    for setting in ("explorer_thesis", "explorer_strict", "explorer_full"):  # preset = its agent
        assert ablation.load_preset(setting)["agents"] == [setting]


def test_renamed_names_say_what_they_are_now():
    assert not set(RENAMED) & set(AGENTS)
    with pytest.raises(ablation.PresetError, match="'explorer' was renamed: use 'explorer_thesis'"):
        ablation.load_preset("explorer")
    with pytest.raises(ValueError, match="'explorer_rho003' was renamed: use explorer_thesis"):
        agent_spec("explorer_rho003")
    with pytest.raises(ValueError, match="'explorer' was renamed.*explorer_rho005"):
        agent_hyperparams("explorer")
    with pytest.raises(ValueError, match="unknown agent 'ppo_gru': expected a registry agent"):
        agent_spec("ppo_gru")


def test_agent_flag_becomes_algo_and_a_lookup_config(tmp_path):
    argv = cli.with_agent_config(["--agent", "explorer_thesis", "-n", "10"], tmp_path)
    assert argv[:4] == ["--algo", "ppo", "--env", ENV_ID] and argv[-2] == "--conf-file"
    assert runpy.run_path(argv[-1])["hyperparams"] == registry_hyperparams("explorer_thesis")
    argv = cli.with_agent_config(["--agent=a2c_lstm", "--algo=recurrent_a2c"], tmp_path)
    assert argv[:3] == ["--env", ENV_ID, "--algo=recurrent_a2c"]
    # without --agent / --conf-file: the default entry of --algo
    argv = cli.with_agent_config(["--algo", "reinforce", "--env", "ESSGG-v0"], tmp_path)
    assert Path(argv[-1]).name == "reinforce_lstm.py"
    assert cli.with_agent_config(["--algo", "a2c", "--conf-file", "x.py"], tmp_path)[-1] == "x.py"
    assert cli.with_agent_config(["--algo=a2c", "--conf-file=x.py"], tmp_path) == [
        "--algo=a2c", "--conf-file=x.py"]
    with pytest.raises(ValueError, match="trained with --algo ppo, not --algo a2c"):
        cli.with_agent_config(["--agent", "explorer_thesis", "--algo", "a2c"], tmp_path)
    with pytest.raises(ValueError, match="--env ESSGG-Explorer-v0: the registry's configs"):
        cli.with_agent_config(["--agent", "explorer_thesis", "--env", "ESSGG-Explorer-v0"],
                              tmp_path)
    with pytest.raises(ValueError, match="give one"):
        cli.with_agent_config(["--agent", "a2c", "--conf-file", "x.py"], tmp_path)
    with pytest.raises(ValueError, match="renamed: use a2c_lstm"):
        cli.with_agent_config(["--agent", "recurrent_a2c"], tmp_path)
    with pytest.raises(SystemExit, match="'hyperparams/reinforce.py': no such file .*"
                                         "renamed: use reinforce_lstm"):
        train_main(["--algo", "reinforce", "--conf-file", "hyperparams/reinforce.py"])


def _train(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    """``essgg train ARGS`` (the console script's function) in ``cwd``."""
    code = ("import sys; from sb3_essgg.scripts import essgg; "
            "sys.argv = ['essgg', 'train', *sys.argv[1:]]; essgg()")
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-c", code, *args], cwd=cwd, capture_output=True,
                          text=True, timeout=300, env=env)


def test_help_lists_the_agent_and_tuning_flags(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["train.py"])
    with pytest.raises(SystemExit) as done:
        train_main(["--help"])
    assert done.value.code == 0
    out = capsys.readouterr().out
    for flag in ("--conf-file", "--agent NAME", "--seeds-per-trial", "--length-window",
                 "--step-penalty-range"):
        assert flag in out, flag


@pytest.mark.slow
def test_essgg_train_agent_from_another_folder(tmp_path):
    proc = _train(["--agent", "explorer_quick", "-n", "32", "-f", "logs", "--seed", "0",
                   "--eval-freq", "-1", "-params", "n_envs:1", "n_steps:32", "batch_size:32",
                   "n_epochs:1"], tmp_path)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-3000:]
    run = tmp_path / "logs" / "ppo" / "ESSGG-v0_1"
    assert (run / "ESSGG-v0.zip").is_file()
    config = (run / "ESSGG-v0" / "config.yml").read_text()
    assert "MapEncoder" in config and "RecallReward" in config and "0.003" in config


def test_default_agents_are_registry_entries_of_their_algorithm():
    from sb3_essgg.zoo.defaults import DEFAULT_AGENT

    for algo, name in DEFAULT_AGENT.items():
        assert agent_spec(name).algo == algo, (algo, name)


def test_the_zoos_own_command_without_conf_file_gets_one_line_naming_it():
    from sb3_essgg.zoo.defaults import zoo_command_problem

    ids = ("ESSGG-v0", "ESSGG-Explorer-v0")
    line = zoo_command_problem(["--gym-packages", "sb3_essgg", "--algo", "a2c", "--env",
                                "ESSGG-v0"], ids)
    assert "\n" not in line and "--conf-file hyperparams/a2c.py" in line
    assert "essgg train --agent a2c" in line and "MlpPolicy" in line
    assert (HYPERPARAMS / "a2c.py").is_file()
    line = zoo_command_problem(["--algo=recurrent_a2c", "--env=ESSGG-Explorer-v0"], ids)
    assert "hyperparams/a2c_lstm.py" in line
    assert "--algo ppo" in zoo_command_problem(["--algo", "sac", "--env", "ESSGG-v0"], ids)
    assert zoo_command_problem(["--algo", "a2c", "--env", "ESSGG-v0", "-conf", "x.py"],
                               ids) is None
    assert zoo_command_problem(["--algo", "a2c", "--env", "CartPole-v1"], ids) is None


@pytest.mark.slow
def test_plain_zoo_train_without_conf_file_stops_with_that_line(tmp_path):
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-m", "rl_zoo3.train", "--gym-packages", "sb3_essgg",
                           "--algo", "a2c", "--env", "ESSGG-v0", "-n", "10", "-f", "logs"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300, env=env)
    assert proc.returncode == 1
    assert proc.stderr.strip().splitlines() == [
        "error: " + zoo_problem_line()], proc.stderr[-2000:]
    assert not (tmp_path / "logs").exists()


def zoo_problem_line() -> str:
    from sb3_essgg.zoo.defaults import zoo_command_problem

    return zoo_command_problem(["--algo", "a2c", "--env", "ESSGG-v0"], ("ESSGG-v0",))


def test_a_wrapper_override_merges_into_a_chain_of_wrappers():
    reward = "sb3_essgg.envs.explorer_reward.RecallReward"
    chain = agent_hyperparams("graph_explorer_scalars")["env_wrapper"]
    block = agent_hyperparams("graph_explorer_scalars",
                              overrides={"env_wrapper": {reward: {"rho": 0.004}}})
    assert block["env_wrapper"][0] == chain[0]  # the observation wrapper stays
    assert block["env_wrapper"][1] == {reward: {"rho": 0.004, "beta": 0.1}}
    # the same block as the knob: a preset's set: {rho: 0.004}
    runs, _ = ablation.plan(ablation.load_preset("graph_explorer_scalars_rho004"))
    assert {repr(r.agent_spec().block()) for r in runs} == {repr(block)}
    with pytest.raises(ValueError, match="the agent's wrappers are"):
        agent_hyperparams("graph_explorer_scalars",
                          overrides={"env_wrapper": {"some.Wrapper": {"x": 1}}})


def test_the_a2c_node_frame_rung_changes_only_the_node_frame():
    """graph_a2c_gssg_ego is rung 2C with egocentric node features, and the knob leaves the other
    A2C rungs' settings (and so their archived runs' hashes) without a node_frame key."""
    ego = agent_hyperparams("graph_a2c_gssg_ego", "none", {})
    coefs = agent_hyperparams("graph_a2c_lstm_gssg_coefs", "none", {})
    kwargs = ego["policy_kwargs"]["features_extractor_kwargs"]
    assert kwargs["node_frame"] == "egocentric"
    assert "node_frame" not in coefs["policy_kwargs"]["features_extractor_kwargs"]
    rest = copy.deepcopy(ego)
    del rest["policy_kwargs"]["features_extractor_kwargs"]["node_frame"]
    assert rest == coefs
    space = ESSGGEnv(scenes="FloorPlan2", observe_rgb=False).observation_space
    built = ESSGGExtractor(space, **kwargs)
    world = ESSGGExtractor(space, **coefs["policy_kwargs"]["features_extractor_kwargs"])
    assert (built.node_frame, world.node_frame) == ("egocentric", "world")


def test_batch_one_tools_take_one_torch_thread_unless_told():
    assert cli.with_default_threads(["--algo", "ppo"]) == ["--algo", "ppo", "--num-threads", "1"]
    assert cli.with_default_threads(["--num-threads", "-1"]) == ["--num-threads", "-1"]
    assert cli.with_default_threads(["--num-threads=2"]) == ["--num-threads=2"]
    from sb3_essgg import evaluate

    assert evaluate._parse([]).num_threads == 1
    assert evaluate._parse(["--num-threads", "-1"]).num_threads == -1
