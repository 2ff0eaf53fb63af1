"""The ablation runner end to end on the smoke preset: runs, skips, resumes, reports."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from sb3_essgg.experiments import ablation
from sb3_essgg.experiments.schema import PresetError
from sb3_essgg.experiments.segments import latest_checkpoint
from sb3_essgg.experiments.thesis_tables import THESIS
from sb3_essgg.zoo.registry import agent_hyperparams

ROOT = Path(__file__).resolve().parents[1]
THESIS_AGENTS = list(THESIS)  # the thesis's four, by registry name


def test_presets_load_and_plan_every_agent_seed_and_rule():
    for name in ("thesis", "fast", "smoke", "explorer_thesis", "explorer_rho002", "explorer_strict",
                 "explorer_strict_rho005", "explorer_full", "explorer_full_ablation", "quickstart",
                 "thesis_ablation_visibility", "thesis_ablation_update", "thesis_ablation_head",
                 "graph_explorer", "graph_explorer_400k", "graph_ablation"):
        preset = ablation.load_preset(name)
        runs, baselines = ablation.plan(preset)
        rules = preset.get("visibility_update", ["every_step"])
        assert len(runs) == len(preset["agents"]) * len(preset["seeds"]) * len(rules)
        assert len(baselines) == len(preset["seeds"]) * len(rules)
        assert len({r.run_id for r in runs}) == len(runs)
    thesis = ablation.load_preset("thesis")
    assert sorted(thesis["agents"]) == sorted(THESIS_AGENTS)
    assert len(thesis["seeds"]) == 10
    assert thesis["episodes"] == 10_000 and thesis["eval"]["episodes"] == 300
    assert thesis["eval"]["train_window"] == 2000  # the thesis's last 200 macro-episodes
    runs, _ = ablation.plan(thesis)
    assert {r.episodes for r in runs} == {10_000} and {r.visibility for r in runs} == {"thesis"}
    arms = {name: ablation.plan(ablation.load_preset(f"thesis_ablation_{name}"))[0][0]
            for name in ("visibility", "update", "head")}
    base = runs[0].train_settings()["hyperparams"]  # a2c_lstm seed 0 of the thesis preset
    assert arms["visibility"].visibility == "recorded"
    assert arms["update"].train_settings()["hyperparams"] == {**base, "n_episodes": None}
    head = arms["head"].train_settings()["hyperparams"]
    assert head["policy_kwargs"] == {**base["policy_kwargs"], "joint_action": False}
    with pytest.raises(PresetError, match="'thesis_10envs' was retired: .*SB3-style"):
        ablation.load_preset("thesis_10envs")


def test_bad_presets_and_shards_name_the_problem(tmp_path):
    with pytest.raises(ValueError, match="unknown preset 'nope'"):
        ablation.load_preset("nope")
    bad = tmp_path / "bad.yml"
    bad.write_text("agents: [a2c_lstm]\nseeds: [0]\ntimesteps: 10\ncolour: red\n")
    with pytest.raises(ValueError, match=r"unknown keys \['colour'\]"):
        ablation.load_preset(str(bad))
    bad.write_text("agents: [ppo_gru]\nseeds: [0]\ntimesteps: 10\n")
    with pytest.raises(ValueError, match="unknown agent 'ppo_gru'"):
        ablation.load_preset(str(bad))
    items = list(range(10))
    assert ablation.shard(items, "1/4") == [1, 5, 9]
    assert sorted(sum((ablation.shard(items, f"{i}/3") for i in range(3)), [])) == items
    with pytest.raises(ValueError, match="expected 0 ≤ i < n"):
        ablation.shard(items, "4/4")


def test_agent_blocks_keep_the_thesis_values_and_apply_overrides():
    block = agent_hyperparams("a2c_lstm", vision="none",
                              overrides={"env_kwargs": {"visibility_update": "once_per_pose"},
                                         "policy_kwargs": {"hidden_dim": 64}})
    assert block["env_kwargs"]["step_penalty"] == 0.014  # Table 2, A2C-LSTM
    assert block["env_kwargs"]["visibility_update"] == "once_per_pose"
    assert block["policy_kwargs"]["hidden_dim"] == 64 and block["vf_coef"] == 1.0
    reinforce = agent_hyperparams("reinforce_transformer", overrides={
        "policy_kwargs": {"net_arch": {"pi": [8], "vf": [8]}}})
    assert reinforce["env_kwargs"]["step_penalty"] == 0.037
    assert reinforce["policy_kwargs"]["net_arch"] == {"pi": [8]}  # actor-only


def _run(out: Path, *extra: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "sb3_essgg.experiments.ablation", "--preset", "smoke",
           "--out", str(out), *extra]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=ROOT,
                          env={**os.environ, "OMP_NUM_THREADS": "1"})


@pytest.mark.slow
def test_smoke_preset_end_to_end_then_rerun_skips(tmp_path):
    out = tmp_path / "smoke"
    done = _run(out, "--workers", "2")
    assert done.returncode == 0, done.stderr[-3000:]
    report = out / "report"
    for name in ("report.md", "results.csv", "recall_after_k_test_every_step.png",
                 "training_every_step.png", "verdicts.csv", "learning_curve_every_step.png",
                 "learning_curves.csv", "symmetry.csv", "thesis.csv", "pairs.csv"):
        assert (report / name).is_file(), name
    curves = pd.read_csv(report / "learning_curves.csv")  # every checkpoint of every agent
    assert set(curves["agent"]) == set(THESIS_AGENTS)
    for _, part in curves.groupby("agent"):
        assert sorted(set(part["env_steps"])) == [100, 200] and len(part) == 4  # × 2 splits
    text = (report / "report.md").read_text()
    assert "## Learning curves" in text and "## Checkpoint chosen on the train kitchens" in text
    results = pd.read_csv(report / "results.csv")
    thesis_agents = THESIS_AGENTS
    for agent in thesis_agents:
        for who in (agent, f"random_eq@{agent}", f"frontier_eq@{agent}"):
            assert set(results.loc[results["who"] == who, "split"]) >= {"train", "test"}, who
    assert {"random40", "spin", "oracle"} <= set(results["who"])
    verdicts = pd.read_csv(report / "verdicts.csv")
    # agents × (random, frontier) × splits (train, test, test-d4)
    assert len(verdicts) == len(thesis_agents) * 2 * 3
    symmetry = pd.read_csv(report / "symmetry.csv")  # test-d4 minus test, per agent
    assert sorted(symmetry["agent"]) == sorted(thesis_agents)
    assert set(symmetry["symmetric"]) == {"test-d4"} and "## Layout symmetry" in text
    assert set(verdicts["verdict"]) <= {"better", "not distinguishable", "worse"}
    thesis = pd.read_csv(report / "thesis.csv")  # each thesis agent beside Tables 3–7
    assert sorted(thesis["agent"]) == sorted(2 * list(thesis_agents))
    assert set(thesis["split"]) == {"train", "test"} and "## Against the thesis" in text
    pairs = pd.read_csv(report / "pairs.csv")  # 4 agents: 6 pairs on each evaluated split
    assert len(pairs) == 6 * 3 and "## Agents against each other" in text
    # each run is a zoo experiment the evaluate CLI reads
    run = out / "runs" / "a2c_lstm-every_step-s0"
    assert (run / "logs" / "recurrent_a2c" / "ESSGG-v0_1" / "ESSGG-v0.zip").is_file()
    stamp = (run / "result.json").stat().st_mtime_ns
    again = _run(out)
    assert again.returncode == 0, again.stderr[-3000:]
    assert "5 of 5 runs finished (5 already done)" in again.stdout
    assert (run / "result.json").stat().st_mtime_ns == stamp


@pytest.mark.slow
def test_killed_run_resumes_from_its_last_checkpoint(tmp_path):
    out = tmp_path / "kill"
    args = [sys.executable, "-m", "sb3_essgg.experiments.ablation", "--preset", "smoke",
            "--out", str(out), "--agents", "a2c_lstm", "--timesteps", "1500", "--no-report"]
    proc = subprocess.Popen(args, cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, env={**os.environ, "OMP_NUM_THREADS": "1"})
    run = out / "runs" / "a2c_lstm-every_step-s0"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and latest_checkpoint(run)[1] < 200:
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    _, at_kill = latest_checkpoint(run) if (run / "progress.json").is_file() else (None, 0)
    assert 200 <= at_kill < 1500, at_kill  # killed mid-training, after a checkpoint
    assert not (run / "result.json").exists()
    done = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=600,
                          env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert done.returncode == 0, done.stderr[-3000:]
    progress = json.loads((run / "progress.json").read_text())
    assert len(progress["segments"]) == 2
    assert progress["segments"][1]["offset"] == at_kill  # continued, not restarted
    result = json.loads((run / "result.json").read_text())
    assert result["steps"] >= 1500


@pytest.mark.slow
def test_ray_backend_and_shards_land_in_one_folder(tmp_path):
    pytest.importorskip("ray")
    out = tmp_path / "dist"
    two = ["--agents", "a2c_lstm", "reinforce_lstm", "--no-report"]
    first = _run(out, *two, "--shard", "0/2")  # baselines + reinforce_lstm
    assert first.returncode == 0, first.stderr[-3000:]
    assert "2 of 2 runs finished (0 already done)" in first.stdout
    second = _run(out, *two, "--backend", "ray", "--workers", "2")  # a local 2-CPU Ray
    assert second.returncode == 0, second.stderr[-3000:]
    assert "3 of 3 runs finished (2 already done)" in second.stdout
    assert sorted(p.name for p in (out / "runs").iterdir()) == [
        "a2c_lstm-every_step-s0", "reinforce_lstm-every_step-s0"]
    assert all((p / "result.json").is_file() for p in (out / "runs").iterdir())


def test_resumed_segments_never_reuse_another_seeds_seed():
    from sb3_essgg.experiments.runs import segment_seed

    seeds = {(s, k): segment_seed(s, k) for s in range(50) for k in range(8)}
    assert all(seeds[(s, 0)] == s for s in range(50))  # a run that never stopped: its seed
    assert len(set(seeds.values())) == len(seeds)  # seed 1's 2nd segment is not seed 2's 1st
    assert segment_seed(3, 2) == segment_seed(3, 2) and 0 <= segment_seed(3, 2) < 2**31
