"""The zoo's ``TrialEvalCallback`` scoring evaluations by the length-calibrated objective."""

from __future__ import annotations

from typing import Any

import optuna
from rl_zoo3.callbacks import TrialEvalCallback
from stable_baselines3.common.callbacks import EvalCallback
from stable_baselines3.common.vec_env import VecEnv

from sb3_essgg.tuning.objective import EvalBlock, LengthObjective


class MissingEpisodeMetrics(LookupError):
    """The evaluation env does not report ``episode_metrics`` (not a tuning error to prune)."""


class LengthCalibratedEvalCallback(TrialEvalCallback):
    """Every ``eval_freq`` calls, run ``n_eval_episodes`` episodes with the *stochastic* policy
    (thesis 6.4.4), keep their mean Node Recall and length as an :class:`EvalBlock` and report
    ``node_recall × f(mean steps)`` to the trial, so Optuna's pruners work.

    :param eval_env: the evaluation env (ESSGG-v0, whose final ``info`` of every episode holds
        ``episode_metrics``).
    :param trial: the Optuna trial.
    :param objective: f and the score.
    :param step_offset: added to the evaluation index of the report: a trial that trains K
        seeds one after another reports its evaluations at steps 1, 2, … counted over all its
        runs, so no step is reported twice.
    """

    def __init__(self, eval_env: VecEnv, trial: optuna.Trial, objective: LengthObjective,
                 step_offset: int = 0, n_eval_episodes: int = 25, eval_freq: int = 10_000,
                 best_model_save_path: str | None = None, log_path: str | None = None) -> None:
        super().__init__(eval_env, trial, n_eval_episodes=n_eval_episodes, eval_freq=eval_freq,
                         deterministic=False, best_model_save_path=best_model_save_path,
                         log_path=log_path)
        self.objective = objective
        self.step_offset = step_offset
        self.blocks: list[EvalBlock] = []
        self._recall: list[float] = []
        self._steps: list[float] = []

    def _log_success_callback(self, locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
        # evaluate_policy calls this for every env step of the evaluation.
        super()._log_success_callback(locals_, globals_)
        if not locals_["done"]:
            return
        metrics = locals_["info"].get("episode_metrics")
        if metrics is None:
            raise MissingEpisodeMetrics(
                "the evaluation env's final info has no 'episode_metrics': the length-"
                "calibrated objective needs ESSGG-v0 (or an env that reports node_recall and "
                "steps per episode)")
        self._recall.append(float(metrics["node_recall"]))
        self._steps.append(float(metrics["steps"]))

    def _on_step(self) -> bool:
        if self.eval_freq <= 0 or self.n_calls % self.eval_freq != 0:
            return True
        self._recall, self._steps = [], []
        EvalCallback._on_step(self)  # the zoo's evaluation (evaluate_policy, logs, best model)
        block = EvalBlock.from_episodes(self._recall, self._steps)
        self.blocks.append(block)
        self.eval_idx += 1
        self.trial.report(self.objective.score(block.node_recall, block.mean_steps),
                          self.step_offset + self.eval_idx)
        if self.trial.should_prune():
            self.is_pruned = True
            return False
        return True
