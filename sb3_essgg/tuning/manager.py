"""rl-zoo3's ExperimentManager with the thesis's tuning (6.4.4) in its ``-optimize`` path.

What changes against the zoo's own ``objective`` / ``hyperparameters_optimization``:

* the sampled env kwargs (ρ = ``step_penalty``) reach both the training and the evaluation env;
* each trial trains ``seeds_per_trial`` runs (seeds ``--seed + k``) one after another, scored
  by :class:`~sb3_essgg.tuning.callback.LengthCalibratedEvalCallback` (stochastic policy,
  blocks of ``--eval-episodes``); the trial's value is the mean run score, with user attrs
  ``node_recall``, ``mean_steps``, ``length_factor`` (run means) and per-seed lists;
* the storage is an RDB storage with heartbeats (:func:`~sb3_essgg.tuning.storage.make_storage`)
  and the study records its protocol: a worker with another protocol is refused;
* each worker seeds its Optuna sampler from ``--seed`` and its process id, so two workers
  started with the same ``--seed`` do not propose the same parameters.

Everything else (sampler / pruner choice, ``--n-trials`` per worker, ``--max-total-trials``
over the study, ``--n-jobs``, the trials CSV) is the zoo's.
"""

from __future__ import annotations

import copy
import json
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

import optuna
from optuna.study import MaxTrialsCallback
from optuna.trial import TrialState
from rl_zoo3.exp_manager import ExperimentManager
from rl_zoo3.hyperparams_opt import HYPERPARAMS_SAMPLER
from rl_zoo3.utils import ALGOS, get_callback_list

from sb3_essgg.tuning.callback import LengthCalibratedEvalCallback, MissingEpisodeMetrics
from sb3_essgg.tuning.objective import EvalBlock, RunScore, TrialScore, run_score
from sb3_essgg.tuning.options import TuningOptions
from sb3_essgg.tuning.storage import make_storage, redact
from sb3_essgg.zoo.samplers import ENV_KWARGS

#: Study user attributes written by this manager.
PROTOCOL_ATTR, DEFAULTS_ATTR = "essgg_protocol", "essgg_defaults"


class _TrialNumber(int):
    """A trial number that is always true: rl-zoo3 2.9 loads ``--trial-id`` only when
    ``self.trial_id`` is truthy, which skips trial 0."""

    def __bool__(self) -> bool:
        return True


def run_trials(study: optuna.Study, objective: Any, n_jobs: int, n_trials: int | None,
               max_total_trials: int | None) -> None:
    """``study.optimize``: ``n_trials`` for this worker, or trials until the study holds
    ``max_total_trials`` complete, running or pruned ones (as the zoo: running trials count,
    or each worker would overshoot). Stale trials (a dead worker's, whose heartbeat stopped)
    are failed first, so they are not counted against the budget (and their params are queued
    again, :func:`~sb3_essgg.tuning.storage.make_storage`)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        optuna.storages.fail_stale_trials(study)
    if max_total_trials is None:
        study.optimize(objective, n_jobs=n_jobs, n_trials=n_trials, gc_after_trial=True)
        return
    counted = [TrialState.COMPLETE, TrialState.RUNNING, TrialState.PRUNED]
    have = len(study.get_trials(states=counted))
    if have >= max_total_trials:
        print(f"study {study.study_name!r} already holds {have} complete, running or pruned "
              f"trials of --max-total-trials {max_total_trials}: no trial to run")
        return
    study.optimize(objective, n_jobs=n_jobs, gc_after_trial=True,
                   callbacks=[MaxTrialsCallback(max_total_trials, states=counted)])


class TuningExperimentManager(ExperimentManager):
    """The zoo's manager; ``tuning`` holds the options train.py adds (module doc)."""

    def __init__(self, *args: Any, tuning: TuningOptions | None = None, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.tuning = tuning or TuningOptions()
        self._trial_env_kwargs: dict[str, Any] = {}
        if self.trial_id is not None:
            self.trial_id = _TrialNumber(self.trial_id)

    # --trial-id N: a stored trial's ρ goes into the env kwargs, not the model.
    def load_trial(self, storage: str, study_name: str, trial_id: int | None = None,
                   convert: bool = True) -> dict[str, Any]:
        params = super().load_trial(storage, study_name, trial_id, convert)
        if convert:
            self._trial_env_kwargs = params.pop(ENV_KWARGS, {})
        return params

    def read_hyperparameters(self) -> tuple[dict[str, Any], dict[str, Any]]:
        hyperparams, saved = super().read_hyperparameters()
        if self._trial_env_kwargs:
            merged = {**hyperparams.get("env_kwargs", {}), **self._trial_env_kwargs}
            hyperparams["env_kwargs"] = saved["env_kwargs"] = merged
            self.eval_env_kwargs = {**self.eval_env_kwargs, **self._trial_env_kwargs}
            print(f"env kwargs from trial {self.trial_id}: {self._trial_env_kwargs}")
        return hyperparams, saved

    # ----------------------------------------------------------------- one trial
    def objective(self, trial: optuna.Trial) -> float:
        opts = self.tuning
        kwargs = self._hyperparams.copy()
        additional_args = {"using_her_replay_buffer": False, "her_kwargs": {},
                           "essgg_search": opts.search}
        sampled = HYPERPARAMS_SAMPLER[self.algo](trial, self.n_actions, self.n_envs,
                                                 additional_args)
        env_update = sampled.pop(ENV_KWARGS, {})
        kwargs.update(sampled)
        seeds = [self.seed + k for k in range(opts.seeds_per_trial)]
        trial.set_user_attr("seeds", seeds)
        start, runs, reported = time.perf_counter(), [], 0
        for seed in seeds:
            blocks, pruned = self._train_run(trial, kwargs, env_update, seed, reported)
            reported += len(blocks)
            if blocks:
                runs.append(run_score(blocks, opts.objective, opts.last_evals))
            if pruned:
                self._record(trial, runs, start, pruned_at_seed=seed)
                raise optuna.TrialPruned()
        self._record(trial, runs, start)
        return TrialScore.mean_of(runs).value

    def _train_run(self, trial: optuna.Trial, kwargs: dict[str, Any],
                   env_update: dict[str, Any], seed: int, step_offset: int
                   ) -> tuple[list[EvalBlock], bool]:
        """Train and evaluate one seeded run; (its evaluation blocks, whether it was pruned)."""
        run = copy.copy(self)  # per-run seed and env kwargs, without touching self (n_jobs>1)
        run.seed = seed
        run.env_kwargs = {**self.env_kwargs, **env_update}
        run.eval_env_kwargs = {**self.eval_env_kwargs, **env_update}
        env = run.create_envs(self.n_envs, no_log=True)
        model = ALGOS[self.algo](env=env, tensorboard_log=None, seed=seed,
                                 verbose=self.verbose if self.verbose >= 2 else 0,
                                 device=self.device, **kwargs)
        eval_env = run.create_envs(n_envs=self.n_eval_envs, eval_env=True)
        path = None
        if self.optimization_log_path is not None:
            path = os.path.join(self.optimization_log_path, f"trial_{trial.number}",
                                f"seed_{seed}")
        callback = LengthCalibratedEvalCallback(
            eval_env, trial, self.tuning.objective, step_offset=step_offset,
            n_eval_episodes=self.n_eval_episodes,
            eval_freq=max(int(self.n_timesteps / self.n_evaluations) // self.n_envs, 1),
            best_model_save_path=path, log_path=path)
        callbacks = [*get_callback_list({"callback": self.specified_callbacks}), callback]
        try:
            model.learn(self.n_timesteps, callback=callbacks)
        except MissingEpisodeMetrics:
            raise
        except (AssertionError, ValueError) as e:
            # As the zoo: parameters that make the losses NaN prune the trial.
            print(f"trial {trial.number}, seed {seed}: {e!r}; sampled {trial.params}")
            trial.set_user_attr("pruned_because", repr(e)[:500])
            raise optuna.TrialPruned() from e
        finally:
            env.close()
            eval_env.close()
        return callback.blocks, callback.is_pruned

    @staticmethod
    def _record(trial: optuna.Trial, runs: list[RunScore], start: float,
                pruned_at_seed: int | None = None) -> None:
        trial.set_user_attr("wall_s", round(time.perf_counter() - start, 2))
        if pruned_at_seed is not None:
            trial.set_user_attr("pruned_at_seed", pruned_at_seed)
        if not runs:
            return
        score = TrialScore.mean_of(runs)
        for key in ("node_recall", "mean_steps", "length_factor"):
            trial.set_user_attr(key, getattr(score, key))
        trial.set_user_attr("seed_values", [r.value for r in runs])
        trial.set_user_attr("seed_node_recall", [r.node_recall for r in runs])
        trial.set_user_attr("seed_mean_steps", [r.mean_steps for r in runs])

    # ----------------------------------------------------------------- the study
    def protocol(self) -> dict[str, Any]:
        """What every worker of one study must share (stored as a study user attribute)."""
        env_kwargs = {k: repr(v) for k, v in sorted(self.env_kwargs.items())
                      if k != "step_penalty"}
        return {"algo": self.algo, "env": self.env_name.gym_id, "config": Path(self.config).name,
                "n_timesteps": self.n_timesteps, "n_envs": self.n_envs,
                "n_evaluations": self.n_evaluations, "n_eval_episodes": self.n_eval_episodes,
                "env_kwargs": env_kwargs, **self.tuning.protocol()}

    def defaults(self) -> dict[str, Any]:
        """The config's values of the searched parameters (JSON-able)."""
        out: dict[str, Any] = {"step_penalty": self.env_kwargs.get("step_penalty")}
        for key in ("vf_coef", "ent_coef", "learning_rate"):
            value = self._hyperparams.get(key)
            out[key] = value(1.0) if callable(value) else value
        policy_kwargs = self._hyperparams.get("policy_kwargs") or {}
        out["sequence_model"] = policy_kwargs.get("sequence_model")
        return out

    def _check_protocol(self, study: optuna.Study) -> None:
        mine = json.loads(json.dumps(self.protocol()))
        stored = study.user_attrs.get(PROTOCOL_ATTR)
        if stored is None:
            study.set_user_attr(PROTOCOL_ATTR, mine)
            study.set_user_attr(DEFAULTS_ATTR, self.defaults())
            study.set_user_attr("command", " ".join(sys.orig_argv))
            if self.tuning.enqueue_defaults:
                self._enqueue_defaults(study)
            return
        diff = {k: (stored.get(k), mine.get(k)) for k in sorted(set(stored) | set(mine))
                if stored.get(k) != mine.get(k)}
        if diff:
            lines = "; ".join(f"{k}: study {a!r}, this run {b!r}" for k, (a, b) in diff.items())
            raise ValueError(f"study {study.study_name!r} was run with another protocol "
                             f"({lines}): use another --study-name or the same settings")

    def searched_params(self) -> list[str]:
        """Names of the params this algorithm's sampler suggests (probed on a scratch trial)."""
        probe = optuna.create_study().ask()
        HYPERPARAMS_SAMPLER[self.algo](probe, self.n_actions, self.n_envs,
                                       {"essgg_search": self.tuning.search})
        return list(probe.params)

    def _enqueue_defaults(self, study: optuna.Study) -> None:
        defaults = self.defaults()
        params = {k: defaults[k] for k in self.searched_params() if defaults.get(k) is not None}
        study.enqueue_trial(params, user_attrs={"config_defaults": True}, skip_if_exists=True)
        print(f"enqueued the config's values as the first trial: {params}")

    def _worker_sampler(self) -> optuna.samplers.BaseSampler:
        worker = copy.copy(self)
        worker.seed = (self.seed * 1_000_003 + os.getpid()) % 2**32
        print(f"sampler seed of this worker: {worker.seed}")
        return worker._create_sampler(self.sampler)

    def hyperparameters_optimization(self) -> None:
        opts = self.tuning
        storage = None
        if self.storage is not None:
            storage = make_storage(self.storage, opts.heartbeat_interval, opts.grace_period,
                                   opts.max_retry)
        print(f"Optimizing {self.algo}: study {self.study_name!r} in "
              f"{redact(self.storage) if self.storage else 'memory'}; sampler {self.sampler}, "
              f"pruner {self.pruner}")
        study = optuna.create_study(sampler=self._worker_sampler(),
                                    pruner=self._create_pruner(self.pruner), storage=storage,
                                    study_name=self.study_name, load_if_exists=True,
                                    direction="maximize")
        self._check_protocol(study)
        try:
            run_trials(study, self.objective, self.n_jobs, self.n_trials, self.max_total_trials)
        except KeyboardInterrupt:
            pass
        self._write_trials_csv(study)

    def _write_trials_csv(self, study: optuna.Study) -> None:
        done = study.get_trials(states=[TrialState.COMPLETE])
        print(f"Trials in the study: {len(study.trials)} ({len(done)} complete)")
        if done:
            best = study.best_trial
            print(f"Best trial {best.number}: value {best.value:.4f}, params {best.params}, "
                  f"node_recall {best.user_attrs.get('node_recall')}, "
                  f"mean_steps {best.user_attrs.get('mean_steps')}")
        out = Path(self.log_folder) / self.algo / f"report_{self.env_name}_{study.study_name}.csv"
        out.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile("w", dir=out.parent, suffix=".tmp", delete=False) as f:
            study.trials_dataframe().to_csv(f)
        os.replace(f.name, out)
        print(f"Trials written to {out}; summary: python -m sb3_essgg.tuning.report "
              f"--storage {redact(self.storage or '')!r} --study-name {study.study_name!r}")
