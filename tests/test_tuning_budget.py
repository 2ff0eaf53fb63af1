"""``--max-total-trials`` counts live trials only: a dead worker's RUNNING trial (its heartbeat
stopped) is failed before the budget check, so the next worker runs the trial it left."""

from __future__ import annotations

import time

import optuna
from optuna.trial import TrialState

from sb3_essgg.tuning.manager import run_trials
from sb3_essgg.tuning.storage import make_storage


def test_a_dead_workers_running_trial_does_not_use_up_the_budget(tmp_path, capsys):
    storage = make_storage(f"sqlite:///{tmp_path}/study.db", heartbeat_interval=1,
                           grace_period=2, max_retry=1)
    study = optuna.create_study(storage=storage, study_name="s", direction="maximize")
    dead = study.ask({"x": optuna.distributions.FloatDistribution(0, 1)})
    storage.record_heartbeat(dead._trial_id)  # then its worker was killed
    time.sleep(3.5)  # > grace period + 1 s (sqlite's clock has whole seconds): stale
    ran = []
    run_trials(study, lambda trial: ran.append(trial.number) or 1.0, n_jobs=1, n_trials=None,
               max_total_trials=1)
    states = {t.number: t.state for t in study.trials}
    assert states[dead.number] == TrialState.FAIL  # failed, not counted
    assert len(ran) == 1 and states[ran[0]] == TrialState.COMPLETE  # its params, queued again
    assert study.trials[ran[0]].params == {"x": dead.params["x"]}
    run_trials(study, lambda trial: ran.append(trial.number) or 1.0, n_jobs=1, n_trials=None,
               max_total_trials=1)
    assert len(ran) == 1  # the budget is spent now, and that is said
    assert "already holds 1 complete, running or pruned trials of --max-total-trials 1: no " \
           "trial to run" in capsys.readouterr().out
