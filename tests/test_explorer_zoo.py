"""The explorer preset end to end: train.py through rl-zoo, then the evaluate CLI rebuilds the
env with the run's env_wrapper (ExplorerObservation) and scores the checkpoint."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from sb3_essgg import evaluate
from sb3_essgg.zoo.explorer import explorer_hyperparams

ROOT = Path(__file__).resolve().parents[1]


def test_preset_variants():
    base = explorer_hyperparams()["ESSGG-v0"]
    assert base["env_kwargs"]["scenes"] == "train" and len(base["env_wrapper"]) == 2
    thesis = explorer_hyperparams(reward="thesis")["ESSGG-v0"]
    assert len(thesis["env_wrapper"]) == 1  # only the observation wrapper


def test_train_and_evaluate(tmp_path):
    conf = tmp_path / "tiny_explorer.py"
    conf.write_text(
        "from sb3_essgg.zoo.explorer import explorer_hyperparams\n"
        "hyperparams = explorer_hyperparams(radius=6)\n"
        "hyperparams['ESSGG-v0'].update(n_envs=2, n_steps=32, batch_size=32, n_epochs=1)\n"
        "hyperparams['ESSGG-v0']['env_kwargs']['scenes'] = ['FloorPlan4']\n")
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, str(ROOT / "train.py"), "--algo", "ppo", "--env", "ESSGG-v0",
           "--conf-file", str(conf), "-n", "64", "-f", str(tmp_path / "logs"), "--seed", "0",
           "--eval-freq", "-1"]
    proc = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=300,
                          env=env)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    results = evaluate.main(["--algo", "ppo", "-f", str(tmp_path / "logs"), "--scenes",
                             "FloorPlan14", "--episodes", "2"])
    overall = results["every_step"]["ppo"]["summary"]["overall"]
    assert overall["episodes"] == 2 and 0.0 < overall["node_recall_mean"] <= 1.0
