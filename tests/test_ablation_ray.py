"""The ablation runner on a Ray cluster of two nodes on this machine (``ray start --head`` and
``ray start --address``, one CPU each): the node running a run is killed mid-run, Ray retries
the task on the other node, the run resumes from its folder, and the report equals the local
backend's.

Ray's nodes advertise and listen on the machine's own address, not only on 127.0.0.1, so the
cluster runs in a private network namespace (``unshare --net`` with only the loopback device up):
the test re-runs itself there, and no packet of it can leave the machine.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml
from ray_cluster import LocalRayCluster

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
RUN = "a2c_lstm-every_step-s0"
# A driver that holds the head's only CPU until it is killed (at most 5 min), so that the
# runner's tasks go to the second node, the one that is killed.
HOLD_CPU = """import pathlib, sys, time
import ray
ray.init(address=sys.argv[1])
@ray.remote(num_cpus=1, resources={"head": 1})
def hold(flag):
    pathlib.Path(flag).touch()
    time.sleep(300)
ray.get(hold.remote(sys.argv[2]))
"""


def tiny_preset(path: Path) -> Path:
    """The smoke preset with one agent, 5 evaluation episodes and a one-episode learning curve
    (about two seconds of evaluation after training: the window in which the node is
    killed)."""
    from importlib import resources

    smoke = yaml.safe_load((resources.files("sb3_essgg.experiments") / "presets" / "smoke.yml")
                           .read_text())
    smoke["agents"] = ["a2c_lstm"]
    smoke["eval"].update(episodes=5, curve_episodes=1)
    path.write_text(yaml.safe_dump(smoke))
    return path


def runner(out: Path, preset: Path, env: dict[str, str], *extra: str) -> subprocess.Popen:
    out.mkdir(parents=True)
    with open(out / "runner.log", "w") as log:  # the runner writes its own copy of the fd
        return subprocess.Popen([sys.executable, "-m", "sb3_essgg.experiments.ablation",
                                 "--preset", str(preset), "--out", str(out), *extra], cwd=ROOT,
                                env=env, stdout=log, stderr=subprocess.STDOUT)


def finish(proc: subprocess.Popen, out: Path, timeout_s: float = 150) -> None:
    proc.wait(timeout=timeout_s)
    assert proc.returncode == 0, (out / "runner.log").read_text()[-4000:]


def wait_for(condition, what: str, timeout_s: float, *alive: subprocess.Popen) -> None:
    """Poll ``condition()`` every 0.1 s; fail after ``timeout_s`` or if a process in ``alive``
    exits first."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        assert all(p.poll() is None for p in alive), f"a process exited before {what}"
        time.sleep(0.1)


#: Set in the private network namespace the test re-runs itself in.
IN_PRIVATE_NETWORK = "ESSGG_TEST_PRIVATE_NETWORK"


def rerun_in_private_network(test_id: str, tmp_path: Path) -> None:
    """Run ``test_id`` again with pytest in a new network namespace holding only ``lo``
    (needs root, as CI has; elsewhere the test is skipped, and under ``CI=true`` it fails)."""
    probe = subprocess.run(["unshare", "--net", "true"], capture_output=True, text=True)
    if probe.returncode != 0:
        reason = f"no private network namespace for the Ray cluster: {probe.stderr.strip()}"
        if os.environ.get("CI") == "true":
            pytest.fail(reason)
        pytest.skip(reason)
    script = 'ip link set lo up && exec "$0" "$@"'
    proc = subprocess.run(
        ["unshare", "--net", "sh", "-c", script, sys.executable, "-m", "pytest", test_id, "-q",
         "-p", "no:cacheprovider", "--basetemp", str(tmp_path / "inner")],
        cwd=ROOT, env={**os.environ, IN_PRIVATE_NETWORK: "1"}, capture_output=True, text=True,
        timeout=600)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-6000:]
    assert re.search(r"^1 passed", proc.stdout, re.M), proc.stdout[-2000:]


def test_node_killed_mid_run_resumes_and_the_report_equals_the_local_one(tmp_path, request):
    pytest.importorskip("ray")
    if os.environ.get(IN_PRIVATE_NETWORK) != "1":
        rerun_in_private_network(request.node.nodeid, tmp_path)
        return
    preset = tiny_preset(tmp_path / "tiny.yml")
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
           "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    procs: list[subprocess.Popen] = []
    try:
        local = runner(tmp_path / "local", preset, env)  # meanwhile the cluster starts
        procs.append(local)
        with LocalRayCluster(cpus=1, env=env) as cluster:
            cluster.start_node(resources={"head": 1})
            flag = tmp_path / "head_cpu_held"
            procs.append(subprocess.Popen([sys.executable, "-c", HOLD_CPU, cluster.address,
                                           str(flag)], env=cluster.env))
            cluster.start_node()
            wait_for(flag.exists, "the head's CPU to be held", 60, procs[-1])
            out = tmp_path / "ray"
            # the cluster's address from RAY_ADDRESS, as --address would give it
            ray_run = runner(out, preset, {**cluster.env, "RAY_ADDRESS": cluster.address},
                             "--backend", "ray")
            procs.append(ray_run)
            run = out / "runs" / RUN
            # trained (the final model is saved), evaluating: kill the node it runs on
            wait_for(lambda: any(run.glob("logs/*/ESSGG-v0_1/ESSGG-v0.zip")),
                     "the run's training to finish", 120, ray_run)
            assert not (run / "result.json").exists(), "evaluation ended before the kill"
            assert cluster.kill_node(1) >= 3  # ray start, raylet, the task's worker, …
            assert not (run / "result.json").exists()
            procs[1].kill()  # frees the head's CPU for the retry
            finish(ray_run, out)
        finish(local, tmp_path / "local")
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait(timeout=30)
    result = pd.read_json(run / "result.json", typ="series")
    assert result["status"] == "done" and result["steps"] == 200
    progress = pd.read_json(run / "progress.json", typ="series")
    assert len(progress["segments"]) == 1  # the retry found the training done
    for name in ("results.csv", "verdicts.csv", "learning_curves.csv"):
        ray_table = pd.read_csv(out / "report" / name)
        pd.testing.assert_frame_equal(ray_table, pd.read_csv(tmp_path / "local" / "report"
                                                             / name), obj=name)
        assert len(ray_table), name
