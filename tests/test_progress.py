"""The runner's bar over env steps reads the run folders of runs training in other processes."""

from __future__ import annotations

import json

from sb3_essgg.experiments.progress import StepsBar, run_steps
from sb3_essgg.experiments.specs import RunSpec


def _run(tmp_path, name, lengths):
    run = tmp_path / "runs" / name
    exp = run / "logs" / "ppo" / "ESSGG-v0_1"
    exp.mkdir(parents=True)
    (run / "progress.json").write_text(json.dumps(
        {"segments": [{"experiment": "logs/ppo/ESSGG-v0_1", "offset": 0}]}))
    rows = "".join(f"0.5,{n},{i}.0\n" for i, n in enumerate(lengths))
    (exp / "0.monitor.csv").write_text('#{"t_start": 0.0, "env_id": "ESSGG-v0"}\nr,l,t\n'
                                       + rows)
    return run


def test_steps_are_the_finished_episodes_of_each_run_capped_and_whole_when_done(tmp_path):
    running = _run(tmp_path, "a-every_step-s0", [10, 5, 7])
    assert run_steps(running, 100) == 22
    assert run_steps(running, 20) == 20
    assert run_steps(tmp_path / "runs" / "not-started", 100) == 0
    other = running / "logs" / "ppo" / "ESSGG-v0_1" / "1.monitor.csv"
    other.write_text("half a header")  # mid-write: counted as nothing yet, not an error
    assert run_steps(running, 100) == 0
    other.unlink()
    done = _run(tmp_path, "b-every_step-s0", [3])
    (done / "result.json").write_text("{}")
    assert run_steps(done, 50) == 50


def test_the_bar_sums_the_runs_of_the_plan(tmp_path):
    specs = [RunSpec(agent="explorer_quick", seed=s, visibility_update="every_step",
                     timesteps=100) for s in (0, 1)]
    _run(tmp_path, specs[0].run_id, [30, 40])
    bar = StepsBar([*specs, "a baseline spec"], tmp_path)
    assert bar.bar.total == 200 and bar.refresh() == 70
    _run(tmp_path, specs[1].run_id, [50])
    assert bar.refresh() == 120
    bar.close()
