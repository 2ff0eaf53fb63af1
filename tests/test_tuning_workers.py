"""Several ``train.py -optimize`` worker processes on one study, in sqlite and in PostgreSQL
(the ``storage_url`` fixture): two concurrent workers share it without duplicate trial numbers
or lost results, and a worker killed with SIGKILL mid-trial leaves a FAIL trial (heartbeat)
whose params a restarted worker retries."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest
from optuna.trial import TrialState

from sb3_essgg.tuning import report
from sb3_essgg.tuning.storage import open_study_storage

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
CONF = '''from sb3_essgg.features import ESSGGExtractor
hyperparams = {"ESSGG-v0": {
    "policy": "MultiInputPolicy", "n_timesteps": 1000, "n_envs": 2, "n_steps": 4,
    "learning_rate": 1e-4, "ent_coef": 0.03, "vf_coef": 1.0, "max_grad_norm": 0.5,
    "policy_kwargs": {"features_extractor_class": ESSGGExtractor,
                      "features_extractor_kwargs": {"vision": "none", "graph_hidden": 8,
                                                    "graph_heads": 2},
                      "net_arch": [8]},
    "env_kwargs": {"scenes": ["FloorPlan4"], "observe_rgb": False, "max_steps": 8,
                   "step_penalty": 0.014},
}}
'''


def worker(tmp_path: Path, url: str, n_steps: int, n_trials: int) -> subprocess.Popen:
    conf = tmp_path / "tiny_a2c.py"
    conf.write_text(CONF)
    cmd = [sys.executable, str(ROOT / "train.py"), "--algo", "a2c", "--env", "ESSGG-v0",
           "--conf-file", str(conf), "-n", str(n_steps), "-f", str(tmp_path / "logs"),
           "-optimize", "--n-trials", str(n_trials), "--n-evaluations", "2",
           "--eval-episodes", "2", "--sampler", "random", "--pruner", "none", "--seed", "0",
           "--num-threads", "1", "--storage", url, "--study-name", "shared",
           "--heartbeat-interval", "1", "--grace-period", "3"]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    return subprocess.Popen(cmd, cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def finish(proc: subprocess.Popen) -> str:
    out, _ = proc.communicate(timeout=400)
    assert proc.returncode == 0, out[-4000:]
    return out


def test_two_concurrent_workers_share_one_study(tmp_path, storage_url):
    procs = [worker(tmp_path, storage_url, 48, 2) for _ in range(2)]
    for p in procs:
        finish(p)
    trials = optuna.load_study(study_name="shared", storage=storage_url).trials
    assert sorted(t.number for t in trials) == [0, 1, 2, 3]
    assert all(t.state == TrialState.COMPLETE for t in trials)
    assert all({"node_recall", "mean_steps", "length_factor"} <= set(t.user_attrs)
               for t in trials)
    # same --seed, different processes: the workers' samplers still propose different ρ
    assert len({t.params["step_penalty"] for t in trials}) == 4
    summary = report.main(["--storage", storage_url, "--study-name", "shared", "--out",
                           str(tmp_path / "report")])
    assert summary["counts"]["COMPLETE"] == 4 and summary["storage"] == storage_url


def test_killed_worker_trial_fails_by_heartbeat_and_is_retried(tmp_path, storage_url):
    proc = worker(tmp_path, storage_url, 1200, 1)
    deadline = time.monotonic() + 300
    running = []
    while not running and time.monotonic() < deadline:
        time.sleep(0.5)
        try:
            # the worker may be creating the schema right now: open_study_storage waits it out
            study = optuna.load_study(study_name="shared",
                                      storage=open_study_storage(storage_url))
            running = study.get_trials(states=[TrialState.RUNNING])
        except (FileNotFoundError, KeyError):  # no sqlite file / no study yet
            pass
    assert running and proc.poll() is None, "the worker never ran a trial"
    time.sleep(2)  # mid-trial: it has sent heartbeats
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    study = optuna.load_study(study_name="shared", storage=storage_url)
    # reloaded after the kill: the snapshot above can predate the sampler's suggestions
    killed = study.trials[running[0].number]
    assert killed.state == TrialState.RUNNING  # stuck until detected
    assert set(killed.params) == {"step_penalty", "vf_coef", "ent_coef"}
    time.sleep(4)  # > grace period
    finish(worker(tmp_path, storage_url, 1200, 1))
    trials = optuna.load_study(study_name="shared", storage=storage_url).trials
    assert trials[killed.number].state == TrialState.FAIL
    retried = [t for t in trials if t.system_attrs.get("failed_trial") == killed.number]
    assert len(retried) == 1 and retried[0].state == TrialState.COMPLETE
    assert retried[0].params == killed.params and "node_recall" in retried[0].user_attrs
