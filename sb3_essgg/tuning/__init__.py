"""Optuna tuning of ρ, β_val, β_ent through the zoo's ``-optimize`` (thesis 6.4.4).

* :mod:`~sb3_essgg.tuning.objective`: the length factor f and the trial score;
* :mod:`~sb3_essgg.tuning.callback`: the zoo's trial evaluation callback scoring blocks of
  stochastic-policy episodes by mean Node Recall × f(mean steps);
* :mod:`~sb3_essgg.tuning.manager`: the zoo's ExperimentManager with seeds per trial, sampled
  env kwargs for both envs, heartbeat storage and a per-study protocol;
* :mod:`~sb3_essgg.tuning.options`: the flags ``train.py`` adds;
* :mod:`~sb3_essgg.tuning.storage`: sqlite / PostgreSQL / journal storage;
* :mod:`~sb3_essgg.tuning.report`: ``python -m sb3_essgg.tuning.report`` (plots, markdown).

The samplers themselves are in :mod:`sb3_essgg.zoo.samplers`.
"""

from sb3_essgg.tuning.objective import EvalBlock, LengthObjective, RunScore, TrialScore, run_score
from sb3_essgg.tuning.options import TuningOptions, split_tuning_argv

__all__ = ["EvalBlock", "LengthObjective", "RunScore", "TrialScore", "TuningOptions",
           "run_score", "split_tuning_argv"]
